// SPDX-License-Identifier: MIT
// Grain size from an elevation map (see grain_scale.h).
#include "morphology/grain_scale.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "morphology/detail/text.h"

namespace cratersim::morphology {
namespace {

constexpr double kMinRadiusCells = 0.5, kMaxRadiusCells = 8.0;
constexpr double kLossTolerance = 0.005;  ///< of r: the cap's top may sink by this under the opening
constexpr int kMaxCaps = 256, kMinCaps = 16;
/// Below this (bare) cap radius, in cells, the caps are at the grid's limit: beds at cells of
/// d/1.5 and d measure 1.1-1.2 cells whatever their d; at d/2, 1.33-1.42 (grain_scale_test).
constexpr double kMinResolvedCells = 1.25;

/// A ball of radius r sampled at cell offsets: the height of its upper half above its centre.
struct Ball {
    std::vector<int> di, dj;
    std::vector<float> h;
};

Ball make_ball(double r_cells)
{
    Ball b;
    const int k = static_cast<int>(std::floor(r_cells));
    for (int a = -k; a <= k; ++a)
        for (int c = -k; c <= k; ++c) {
            const double q = a * a + c * c;
            if (q > r_cells * r_cells) continue;
            b.di.push_back(a);
            b.dj.push_back(c);
            b.h.push_back(static_cast<float>(std::sqrt(r_cells * r_cells - q)));
        }
    return b;
}

/// True when the opening of `z` (heights in cells) by the ball keeps (i, j) within tol of its value:
/// some ball placement inside the hypograph reaches that high. Every cell the ball can touch is
/// inside `z` (the caller's margin); no-data is -inf.
bool ball_fits(const std::vector<float>& z, int cols, int i, int j, const Ball& b, float tol)
{
    const float top = z[static_cast<std::size_t>(i) * cols + j], need = top - tol;
    const std::size_t n = b.h.size();
    for (std::size_t t = 0; t < n; ++t) {  // the ball centred at (i, j) - y, its surface at y
        const int pi = i - b.di[t], pj = j - b.dj[t];
        float lowest = std::numeric_limits<float>::infinity();  // erosion at the ball's centre
        for (std::size_t u = 0; u < n && lowest + b.h[t] >= need; ++u)
            lowest = std::min(lowest, z[static_cast<std::size_t>(pi + b.di[u]) * cols + pj + b.dj[u]] - b.h[u]);
        if (lowest + b.h[t] >= need) return true;
    }
    return false;
}

}  // namespace

GrainScale estimate_grain_scale(const ElevationMap& map, const ReferenceLevel& reference)
{
    GrainScale g;
    const int rows = map.rows, cols = map.cols;
    const double cell = map.cell_size_m;
    if (!reference.valid || rows < 3 || cols < 3 || !(cell > 0)) {
        g.message = "no far field to read the grain size from";
        return g;
    }
    // Heights in cells, so that the ball is round in the map's units; a margin of the test's
    // widest reach (two ball radii) around the map, and no-data, at -inf: no ball stands there.
    const int reach = 2 * static_cast<int>(kMaxRadiusCells) + 1, pc = cols + 2 * reach;
    std::vector<float> z(static_cast<std::size_t>(rows + 2 * reach) * pc, -std::numeric_limits<float>::infinity());
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j) {
            const float v = map.at(i, j);
            if (std::isfinite(v))  // about the level, so that floats keep the grain scale of any datum
                z[static_cast<std::size_t>(i + reach) * pc + j + reach] =
                    static_cast<float>((v - reference.level_m) / cell);
        }

    // The caps: strict maxima of their 8 neighbours in the annulus.
    const double r0 = reference.inner_radius_m, r1 = reference.outer_radius_m;
    std::vector<int> caps;  // padded indices
    for (int i = 0; i < rows; ++i)
        for (int j = 0; j < cols; ++j) {
            const PlanePoint p = cell_centre(map, i, j);
            const double rr = std::hypot(p.x_m - reference.centre_x_m, p.z_m - reference.centre_z_m);
            const int k = (i + reach) * pc + j + reach;
            const float v = z[static_cast<std::size_t>(k)];
            if (rr < r0 || rr > r1 || !std::isfinite(v)) continue;
            bool top = true;
            for (int a = -1; a <= 1 && top; ++a)
                for (int c = -1; c <= 1 && top; ++c)
                    if ((a || c) && !(z[static_cast<std::size_t>(k + a * pc + c)] < v)) top = false;
            if (top) caps.push_back(k);
        }
    if (caps.size() > static_cast<std::size_t>(kMaxCaps)) {  // evenly through the annulus
        std::vector<int> kept;
        for (std::size_t t = 0; t < static_cast<std::size_t>(kMaxCaps); ++t)
            kept.push_back(caps[t * caps.size() / kMaxCaps]);
        caps.swap(kept);
    }
    g.caps = static_cast<int>(caps.size());
    if (g.caps < kMinCaps) {
        g.message =
            detail::sformat("%d caps in the far field (at least %d needed): not a grain field", g.caps, kMinCaps);
        return g;
    }

    // Each cap's radius by bisection in log r; the balls are shared by all caps (a fixed ladder).
    constexpr int kSteps = 128;
    std::vector<Ball> balls(kSteps + 1);
    std::vector<double> radius(kSteps + 1);
    for (int s = 0; s <= kSteps; ++s) {
        radius[s] = kMinRadiusCells * std::pow(kMaxRadiusCells / kMinRadiusCells, static_cast<double>(s) / kSteps);
        balls[s] = make_ball(radius[s]);
    }
    std::vector<double> cap_r;
    for (const int k : caps) {
        const int i = k / pc, j = k % pc;
        auto fits = [&](int s) {
            return ball_fits(z, pc, i, j, balls[s], static_cast<float>(kLossTolerance * radius[s]));
        };
        if (!fits(0)) {
            cap_r.push_back(radius[0]);
            continue;
        }
        if (fits(kSteps)) {
            cap_r.push_back(radius[kSteps]);
            continue;
        }
        int lo = 0, hi = kSteps;  // fits(lo), !fits(hi)
        while (hi - lo > 1) {
            const int mid = (lo + hi) / 2;
            (fits(mid) ? lo : hi) = mid;
        }
        cap_r.push_back(radius[lo]);
    }
    std::sort(cap_r.begin(), cap_r.end());
    auto quantile = [&](double f) {
        return cap_r[static_cast<std::size_t>(std::lround(f * static_cast<double>(cap_r.size() - 1)))] * cell;
    };
    // The interquartile mean: robust to the odd spike or smooth patch, and finer than the ladder.
    const std::size_t q1 = cap_r.size() / 4, q3 = cap_r.size() - cap_r.size() / 4;
    double sum = 0.0;
    for (std::size_t t = q1; t < q3; ++t) sum += cap_r[t];
    g.cap_radius_m = sum / static_cast<double>(q3 - q1) * cell;
    g.cap_radius_q25_m = quantile(0.25);
    g.cap_radius_q75_m = quantile(0.75);
    g.relief_ratio = reference.roughness_m / g.cap_radius_m;
    const double r_cells = g.cap_radius_m / cell;
    if (r_cells >= kMaxRadiusCells) {
        g.message = detail::sformat(
            "the far field's %d caps admit balls of %g cells: smoother than grains, not a grain field (or grains finer "
            "than d/%g: give --grain-diameter)",
            g.caps, kMaxRadiusCells, 2 * kMaxRadiusCells);
    } else if (r_cells < kMinResolvedCells) {
        g.message = detail::sformat(
            "the far field's caps have a radius of %.2f cells, the resolution limit (grains of under "
            "two cells, or noise at the cell scale): not taken as a grain field (give --grain-diameter)",
            r_cells);
    } else if (g.relief_ratio < kMinReliefRatio) {
        g.message = detail::sformat(
            "the far field's caps (radius %.3g m) stand out by a roughness of only %.2f of it (grain beds: 0.5 "
            "and more): a terrain, not a grain field",
            g.cap_radius_m, g.relief_ratio);
    } else {
        g.grain_field = true;
        g.diameter_m = 2.0 * (g.cap_radius_m - kCapFlatteningCells * cell);
        g.message = detail::sformat(
            "grain field: %d caps of radius %.3g m (interquartile mean; quartiles %.3g-%.3g m), roughness %.2f of it: "
            "d = %.3g m",
            g.caps, g.cap_radius_m, g.cap_radius_q25_m, g.cap_radius_q75_m, g.relief_ratio, g.diameter_m);
    }
    return g;
}

}  // namespace cratersim::morphology
