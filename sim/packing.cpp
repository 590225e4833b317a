// SPDX-License-Identifier: MIT
// Bed measurements: exact sphere-region volumes, packing fraction and its profile, top surface,
// overlaps, size histogram.
#include "sim/packing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>

namespace cratersim::sim {

namespace {

constexpr double kPi = std::numbers::pi;

/// Area of the intersection of a disc of radius a whose centre is at distance c from the centre of
/// a disc of radius R.
/// x - sin x without the cancellation of the two for small x (a segment's area, below).
double x_minus_sin(double x)
{
    if (std::abs(x) >= 0.5) return x - std::sin(x);
    // The series to x^15 / 15!: below 2e-17 of the sum for |x| < 0.5.
    const double x2 = x * x;
    double term = x * x2 / 6.0, sum = 0.0;
    for (int k = 2; k <= 7; ++k) {
        sum += term;
        term *= -x2 / ((2.0 * k) * (2.0 * k + 1.0));
    }
    return sum;
}

/// Area of the overlap of a disc of radius a whose centre is c from the origin with the disc of
/// radius R at the origin. The lens is two circular segments cut by the common chord; each is
/// rho^2 / 2 (2 phi - sin 2 phi) with phi half its central angle, taken by atan2 from the chord's
/// half-length and distance (no acos near 1) and x - sin x by its series for small angles: a
/// grain's slice against the bed's wide probe cylinder (R / a ~ 100) keeps full precision instead
/// of the difference of two terms of order R^2.
double disc_overlap_area(double a, double c, double R)
{
    if (a <= 0.0) return 0.0;
    if (c + a <= R) return kPi * a * a;
    if (c >= a + R) return 0.0;
    if (c + R <= a) return kPi * R * R;
    const double k = (-c + a + R) * (c + a - R) * (c - a + R) * (c + a + R);
    const double h = 0.5 * std::sqrt(std::max(k, 0.0)) / c;  // half the common chord
    const double da = ((c - R) * (c + R) + a * a) / (2.0 * c);  // chord's distance from the small disc's centre
    const double dR = c - da;  // ...and from the origin
    const double pa = std::atan2(h, da), pR = std::atan2(h, dR);
    return 0.5 * (a * a * x_minus_sin(2.0 * pa) + R * R * x_minus_sin(2.0 * pR));
}

// `noise`: the round-off floor of the integral. Without it a tolerance halved at every level falls
// below what doubles can resolve and the recursion runs to its depth limit (2^depth evaluations:
// minutes for one grain tangent to the probe's wall).
template <class F>
double simpson(const F& f, double a, double b, double fa, double fm, double fb, double whole, double tol, double noise,
               int depth)
{
    const double m = 0.5 * (a + b);
    const double lm = 0.5 * (a + m), rm = 0.5 * (m + b);
    const double flm = f(lm), frm = f(rm);
    const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    const double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    const double delta = left + right - whole;
    if (depth <= 0 || std::abs(delta) <= std::max(15.0 * tol, noise)) return left + right + delta / 15.0;
    return simpson(f, a, m, fa, flm, fm, left, 0.5 * tol, noise, depth - 1) +
           simpson(f, m, b, fm, frm, fb, right, 0.5 * tol, noise, depth - 1);
}

template <class F>
double integrate(const F& f, double a, double b, double tol)
{
    if (!(b > a)) return 0.0;
    const double fa = f(a), fb = f(b), fm = f(0.5 * (a + b));
    const double whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    const double noise = 64.0 * std::numeric_limits<double>::epsilon() * std::abs(whole);
    return simpson(f, a, b, fa, fm, fb, whole, tol, noise, 40);
}

}  // namespace

double ProbeRegion::volume_m3() const
{
    if (!(radius_m > 0.0) || !(y_max_m > y_min_m)) return 0.0;
    return kPi * radius_m * radius_m * (y_max_m - y_min_m);
}

double sphere_region_volume(const Eigen::Vector3d& x, double r, const ProbeRegion& g)
{
    // u: height above the sphere's centre along y; the slab keeps u in [u1, u2].
    const double u1 = std::max(g.y_min_m - x.y(), -r), u2 = std::min(g.y_max_m - x.y(), r);
    if (!(u2 > u1)) return 0.0;
    const double c = std::hypot(x.x(), x.z());
    const double R = g.radius_m;
    if (c - r >= R) return 0.0;
    if (c + r <= R) {  // every slice inside the cylinder: two spherical caps
        auto prim = [r](double u) { return r * r * u - u * u * u / 3.0; };
        return kPi * (prim(u2) - prim(u1));
    }
    // Over the slices' angle theta (u = r sin theta, slice radius r cos theta, du = r cos theta
    // dtheta), which takes away the square-root ends of the slice radius at the poles. Slice areas
    // change regime where the slice radius is |R - c|: split there so each piece is smooth inside.
    const auto angle = [r](double u) { return std::asin(std::clamp(u / r, -1.0, 1.0)); };
    std::vector<double> cuts{angle(u1), angle(u2)};
    const double t = std::abs(R - c);
    if (t < r) {
        const double tb = std::acos(t / r);  // the slice of radius t
        for (double q : {-tb, tb})
            if (q > cuts[0] && q < cuts[1]) cuts.push_back(q);
    }
    std::sort(cuts.begin(), cuts.end());
    const auto area = [&](double q) {
        const double s = r * std::cos(q);
        return disc_overlap_area(s, c, R) * s;
    };
    const double tol = 1e-11 * 4.0 / 3.0 * kPi * r * r * r;
    double v = 0.0;
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) v += integrate(area, cuts[k], cuts[k + 1], tol);
    return v;
}

double packing_fraction(const Eigen::Matrix3Xd& x, const std::vector<double>& r, const ProbeRegion& g)
{
    const double vol = g.volume_m3();
    if (!(vol > 0.0)) return 0.0;
    // Each grain's volume in parallel (grains crossing the curved wall integrate: seconds for a
    // 10^6-grain bed), summed in grain order: the same bits for any thread count.
    std::vector<double> v(static_cast<std::size_t>(x.cols()));
#pragma omp parallel for schedule(dynamic, 512)
    for (Eigen::Index i = 0; i < x.cols(); ++i)
        v[static_cast<std::size_t>(i)] = sphere_region_volume(x.col(i), r[static_cast<std::size_t>(i)], g);
    double solid = 0.0;
    for (const double vi : v) solid += vi;
    return solid / vol;
}

std::vector<PhiSlab> packing_profile(const Eigen::Matrix3Xd& x, const std::vector<double>& r, double radius_m,
                                     double y_top_m, double y_bottom_m, double slab_m)
{
    std::vector<PhiSlab> out;
    if (!(slab_m > 0.0) || !(y_bottom_m > y_top_m) || !(radius_m > 0.0)) return out;
    const auto n = static_cast<std::size_t>(std::ceil((y_bottom_m - y_top_m) / slab_m - 1e-9));
    // A grain spans at most `span` slabs: its volume in each, per grain in parallel, then summed in
    // grain order (the same bits for any thread count).
    double r_max = 0.0;
    for (const double ri : r) r_max = std::max(r_max, ri);
    const auto span = static_cast<std::size_t>(std::ceil(2.0 * r_max / slab_m)) + 1;
    const auto grains = static_cast<std::size_t>(x.cols());
    std::vector<double> part(grains * span, 0.0);
    const auto first_slab = [&](std::size_t i) {
        return static_cast<std::ptrdiff_t>(std::floor((x(1, static_cast<Eigen::Index>(i)) - r[i] - y_top_m) / slab_m));
    };
#pragma omp parallel for schedule(dynamic, 512)
    for (std::size_t i = 0; i < grains; ++i) {
        const double ri = r[i];
        const double y = x(1, static_cast<Eigen::Index>(i));
        const std::ptrdiff_t k0 = first_slab(i);
        const auto k1 = static_cast<std::ptrdiff_t>(std::floor((y + ri - y_top_m) / slab_m));
        for (std::ptrdiff_t k = std::max<std::ptrdiff_t>(k0, 0); k <= k1 && k < static_cast<std::ptrdiff_t>(n); ++k) {
            const ProbeRegion g{radius_m, y_top_m + static_cast<double>(k) * slab_m,
                                std::min(y_bottom_m, y_top_m + static_cast<double>(k + 1) * slab_m)};
            part[i * span + static_cast<std::size_t>(k - k0)] =
                sphere_region_volume(x.col(static_cast<Eigen::Index>(i)), ri, g);
        }
    }
    std::vector<double> solid(n, 0.0);
    for (std::size_t i = 0; i < grains; ++i) {
        const std::ptrdiff_t k0 = first_slab(i);
        for (std::size_t q = 0; q < span; ++q) {
            const std::ptrdiff_t k = k0 + static_cast<std::ptrdiff_t>(q);
            if (k >= 0 && k < static_cast<std::ptrdiff_t>(n) && part[i * span + q] != 0.0)
                solid[static_cast<std::size_t>(k)] += part[i * span + q];
        }
    }
    for (std::size_t k = 0; k < n; ++k) {
        const ProbeRegion g{radius_m, y_top_m + static_cast<double>(k) * slab_m,
                            std::min(y_bottom_m, y_top_m + static_cast<double>(k + 1) * slab_m)};
        out.push_back({g.y_min_m, g.y_max_m, solid[k] / g.volume_m3()});
    }
    return out;
}

SurfaceStats top_surface(const Eigen::Matrix3Xd& x, const std::vector<double>& r, double radius_m, double cell_m)
{
    cell_m = std::min(cell_m, radius_m / std::sqrt(2.0));  // the four cells around the axis fit
    std::unordered_map<std::int64_t, double> top;  // cell -> smallest y - r
    if (!(radius_m > 0.0) || !(cell_m > 0.0)) return {};
    const auto half = static_cast<std::int64_t>(std::ceil(radius_m / cell_m)) + 1;
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
        const double fx = std::floor(x(0, i) / cell_m), fz = std::floor(x(2, i) / cell_m);
        // Whole cells only: a cell cut by the disc's edge holds few grains and would look deep.
        const double far_x = std::max(std::abs(fx), std::abs(fx + 1.0)) * cell_m;
        const double far_z = std::max(std::abs(fz), std::abs(fz + 1.0)) * cell_m;
        if (std::hypot(far_x, far_z) > radius_m) continue;
        const auto ix = static_cast<std::int64_t>(fx) + half;
        const auto iz = static_cast<std::int64_t>(fz) + half;
        const std::int64_t key = ix * (4 * half + 1) + iz;
        const double t = x(1, i) - r[static_cast<std::size_t>(i)];
        auto [it, inserted] = top.emplace(key, t);
        if (!inserted) it->second = std::min(it->second, t);
    }
    SurfaceStats s;
    s.cells = top.size();
    if (top.empty()) return s;
    // Sum in key order: the result must not depend on the hash table's iteration order.
    std::vector<std::pair<std::int64_t, double>> v(top.begin(), top.end());
    std::sort(v.begin(), v.end());
    double sum = 0.0;
    for (const auto& [k, t] : v) sum += t;
    s.mean_y_m = sum / static_cast<double>(v.size());
    double ss = 0.0;
    for (const auto& [k, t] : v) ss += (t - s.mean_y_m) * (t - s.mean_y_m);
    s.std_m = std::sqrt(ss / static_cast<double>(v.size()));
    return s;
}

double max_overlap_over_diameter(const Eigen::Matrix3Xd& x, const std::vector<double>& r)
{
    if (x.cols() < 2) return 0.0;
    const double cell = 2.0 * *std::max_element(r.begin(), r.end());
    std::unordered_map<std::int64_t, std::vector<Eigen::Index>> grid;
    const auto key = [](std::int64_t a, std::int64_t b, std::int64_t c) {
        return (a & 0x1FFFFF) | ((b & 0x1FFFFF) << 21) | ((c & 0x1FFFFF) << 42);
    };
    const auto cell_of = [&](Eigen::Index i, int d) { return static_cast<std::int64_t>(std::floor(x(d, i) / cell)); };
    for (Eigen::Index i = 0; i < x.cols(); ++i) grid[key(cell_of(i, 0), cell_of(i, 1), cell_of(i, 2))].push_back(i);
    double worst = 0.0;
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
        const std::int64_t cx = cell_of(i, 0), cy = cell_of(i, 1), cz = cell_of(i, 2);
        for (std::int64_t a = -1; a <= 1; ++a)
            for (std::int64_t b = -1; b <= 1; ++b)
                for (std::int64_t c = -1; c <= 1; ++c) {
                    const auto it = grid.find(key(cx + a, cy + b, cz + c));
                    if (it == grid.end()) continue;
                    for (const Eigen::Index j : it->second) {
                        if (j <= i) continue;
                        const double ri = r[static_cast<std::size_t>(i)], rj = r[static_cast<std::size_t>(j)];
                        const double ov = ri + rj - (x.col(i) - x.col(j)).norm();
                        if (ov > 0.0) worst = std::max(worst, ov / (2.0 * std::min(ri, rj)));
                    }
                }
    }
    return worst;
}

std::vector<std::size_t> size_histogram(const std::vector<double>& r, const std::vector<double>& d)
{
    std::vector<std::size_t> h(d.size(), 0);
    for (const double ri : r) {
        std::size_t best = 0;
        for (std::size_t k = 1; k < d.size(); ++k)
            if (std::abs(2.0 * ri - d[k]) < std::abs(2.0 * ri - d[best])) best = k;
        if (!d.empty()) ++h[best];
    }
    return h;
}

}  // namespace cratersim::sim
