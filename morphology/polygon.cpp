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

double smoothed_perimeter(const Polygon& p, double window_m)
{
    const double raw = polygon_perimeter(p);
    const double window = std::min(window_m, raw / 8.0);
    if (p.size() < 3 || !(window > 0.0)) return raw;
    // Equal arc steps: 16 per window, at most 2^18 points (a planetary outline of many windows).
    const std::size_t n =
        std::clamp<std::size_t>(static_cast<std::size_t>(std::ceil(16.0 * raw / window)), 64, std::size_t{1} << 18);
    const double h = raw / static_cast<double>(n);
    std::vector<double> x(n), z(n);
    std::size_t edge = 0;
    double edge_start = 0.0;  // arc length at vertex `edge`
    for (std::size_t k = 0; k < n; ++k) {
        const double s = h * static_cast<double>(k);
        for (;;) {
            const PlanePoint& a = p[edge];
            const PlanePoint& b = p[(edge + 1) % p.size()];
            const double len = std::hypot(b.x_m - a.x_m, b.z_m - a.z_m);
            if (s <= edge_start + len || edge + 1 == p.size()) {
                const double f = len > 0 ? std::clamp((s - edge_start) / len, 0.0, 1.0) : 0.0;
                x[k] = a.x_m + f * (b.x_m - a.x_m);
                z[k] = a.z_m + f * (b.z_m - a.z_m);
                break;
            }
            edge_start += len;
            ++edge;
        }
    }
    // Moving average over 2 half + 1 samples (the window), twice, around the closed curve.
    const std::size_t half = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(0.5 * window / h)));
    const auto average = [&](std::vector<double>& v) {
        std::vector<double> out(n);
        double sum = 0.0;
        for (std::size_t j = n - half; j < n; ++j) sum += v[j];
        for (std::size_t j = 0; j <= half; ++j) sum += v[j % n];
        const double w = 1.0 / static_cast<double>(2 * half + 1);
        for (std::size_t k = 0; k < n; ++k) {
            out[k] = sum * w;
            sum += v[(k + half + 1) % n] - v[(k + n - half) % n];
        }
        v.swap(out);
    };
    for (int pass = 0; pass < 2; ++pass) {
        average(x);
        average(z);
    }
    double len = 0.0;
    for (std::size_t k = 0; k < n; ++k) len += std::hypot(x[(k + 1) % n] - x[k], z[(k + 1) % n] - z[k]);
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
