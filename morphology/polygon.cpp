// SPDX-License-Identifier: MIT
// Polygon moments, perimeter and chords (see detail/polygon.h).
#include "morphology/detail/polygon.h"

#include <algorithm>
#include <cmath>

namespace cratersim::morphology::detail {

PolygonMoments polygon_moments(const Polygon& p)
{
    PolygonMoments out;
    const std::size_t n = p.size();
    if (n < 3) return out;
    // Shift to the first vertex to keep the sums well conditioned.
    const double ox = p[0].x_m, oz = p[0].z_m;
    double a = 0, sx = 0, sz = 0, sxx = 0, szz = 0, sxz = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double x0 = p[i].x_m - ox, z0 = p[i].z_m - oz;
        const double x1 = p[(i + 1) % n].x_m - ox, z1 = p[(i + 1) % n].z_m - oz;
        const double cr = x0 * z1 - x1 * z0;
        a += cr;
        sx += (x0 + x1) * cr;
        sz += (z0 + z1) * cr;
        sxx += (x0 * x0 + x0 * x1 + x1 * x1) * cr;
        szz += (z0 * z0 + z0 * z1 + z1 * z1) * cr;
        sxz += (x0 * z1 + 2 * x0 * z0 + 2 * x1 * z1 + x1 * z0) * cr;
    }
    a *= 0.5;
    if (a == 0.0) return out;
    const double cx = sx / (6 * a), cz = sz / (6 * a);
    out.area_m2 = std::abs(a);
    out.centroid_x_m = cx + ox;
    out.centroid_z_m = cz + oz;
    out.cxx_m2 = sxx / (12 * a) - cx * cx;
    out.czz_m2 = szz / (12 * a) - cz * cz;
    out.cxz_m2 = sxz / (24 * a) - cx * cz;
    return out;
}

double polygon_perimeter(const Polygon& p)
{
    double len = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const auto& a = p[i];
        const auto& b = p[(i + 1) % p.size()];
        len += std::hypot(b.x_m - a.x_m, b.z_m - a.z_m);
    }
    return len;
}

EquivalentEllipse equivalent_ellipse(const PolygonMoments& m)
{
    const double tr = m.cxx_m2 + m.czz_m2;
    const double disc =
        std::sqrt(std::max(0.0, 0.25 * (m.cxx_m2 - m.czz_m2) * (m.cxx_m2 - m.czz_m2) + m.cxz_m2 * m.cxz_m2));
    EquivalentEllipse e;
    e.semi_major_m = 2.0 * std::sqrt(std::max(0.0, 0.5 * tr + disc));
    e.semi_minor_m = 2.0 * std::sqrt(std::max(0.0, 0.5 * tr - disc));
    e.orientation_rad = 0.5 * std::atan2(2.0 * m.cxz_m2, m.cxx_m2 - m.czz_m2);
    if (e.orientation_rad <= -M_PI / 2) e.orientation_rad += M_PI;
    return e;
}

std::pair<double, double> projection_range(const Polygon& p, double ux, double uz)
{
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& q : p) {
        const double s = q.x_m * ux + q.z_m * uz;
        lo = std::min(lo, s);
        hi = std::max(hi, s);
    }
    return {lo, hi};
}

double chord_length(const Polygon& p, PlanePoint c, double ux, double uz, double s)
{
    // Crossings of the edges with the line, as abscissae t along v = (-uz, ux).
    std::vector<double> t;
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i) {
        const auto& a = p[i];
        const auto& b = p[(i + 1) % n];
        const double sa = (a.x_m - c.x_m) * ux + (a.z_m - c.z_m) * uz - s;
        const double sb = (b.x_m - c.x_m) * ux + (b.z_m - c.z_m) * uz - s;
        if ((sa < 0) == (sb < 0)) continue;
        const double f = sa / (sa - sb);
        const double qx = a.x_m + f * (b.x_m - a.x_m), qz = a.z_m + f * (b.z_m - a.z_m);
        t.push_back(-(qx - c.x_m) * uz + (qz - c.z_m) * ux);
    }
    std::sort(t.begin(), t.end());
    double len = 0;
    for (std::size_t i = 0; i + 1 < t.size(); i += 2) len += t[i + 1] - t[i];
    return len;
}

}  // namespace cratersim::morphology::detail
