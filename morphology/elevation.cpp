// SPDX-License-Identifier: MIT
// Top-surface rasterisation of sphere packings and the far-field reference level.
#include "morphology/elevation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "morphology/detail/cv_adapters.h"
#include "morphology/detail/stats.h"
#include "morphology/detail/text.h"

namespace cratersim::morphology {

double mean_grain_diameter(const GrainField& grains) { return grains.size() == 0 ? 0.0 : 2.0 * grains.radius_m.mean(); }

ElevationMap rasterize_top_surface(const GrainField& grains, const RasterOptions& options)
{
    const std::size_t n = grains.size();
    if (n == 0) throw InputError("the grain field is empty: no surface to map");
    if (!(grains.radius_m.minCoeff() > 0.0) || !std::isfinite(grains.radius_m.maxCoeff()))
        throw InputError(detail::sformat("grain radii must be positive and finite (they span %g to %g m)",
                                         grains.radius_m.minCoeff(), grains.radius_m.maxCoeff()));
    if (!grains.position_m.allFinite()) throw InputError("a grain position is not a finite number");
    const double cell = options.cell_size_m > 0.0 ? options.cell_size_m : mean_grain_diameter(grains) / 4.0;
    if (!(cell > 0.0) || !std::isfinite(cell))
        throw InputError(detail::sformat("elevation map cell of %g m: must be positive and finite", cell));

    const auto& p = grains.position_m;
    const auto& r = grains.radius_m;
    const double x0 = options.x_min_m.value_or((p.row(0).transpose() - r).minCoeff());
    const double x1 = options.x_max_m.value_or((p.row(0).transpose() + r).maxCoeff());
    const double z0 = options.z_min_m.value_or((p.row(2).transpose() - r).minCoeff());
    const double z1 = options.z_max_m.value_or((p.row(2).transpose() + r).maxCoeff());
    if (!(x1 > x0) || !(z1 > z0) || !std::isfinite(x1 - x0) || !std::isfinite(z1 - z0))
        throw InputError(detail::sformat("the elevation map's window [%g, %g] x [%g, %g] m is empty", x0, x1, z0, z1));
    const double cols_d = std::ceil((x1 - x0) / cell), rows_d = std::ceil((z1 - z0) / cell);
    if (!(cols_d * rows_d <= 2e8))
        throw InputError(
            detail::sformat("the grains spread over %.3g x %.3g m: an elevation map of %g m cells "
                            "(a quarter grain) would need %.3g cells, more than the 2e8 allowed",
                            x1 - x0, z1 - z0, cell, cols_d * rows_d));

    ElevationMap map;
    map.cols = static_cast<int>(cols_d);
    map.rows = static_cast<int>(rows_d);
    map.cell_size_m = cell;
    map.origin_x_m = x0;
    map.origin_z_m = z0;
    map.reference_level_m = 0.0;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    map.elevation_m.assign(static_cast<std::size_t>(map.rows) * map.cols, nan);

    for (std::size_t g = 0; g < n; ++g) {
        const auto gi = static_cast<Eigen::Index>(g);
        const double gx = p(0, gi), top_centre = -p(1, gi), gz = p(2, gi), rad = r(gi);
        // Clamped as doubles first: a grain far outside the window must not overflow the cast.
        const auto index = [cell](double d, int hi) {
            return static_cast<int>(std::clamp(std::floor(d / cell), -1.0, double(hi) + 1.0));
        };
        const int c_lo = std::max(0, index(gx - rad - x0, map.cols));
        const int c_hi = std::min(map.cols - 1, index(gx + rad - x0, map.cols));
        const int r_lo = std::max(0, index(gz - rad - z0, map.rows));
        const int r_hi = std::min(map.rows - 1, index(gz + rad - z0, map.rows));
        for (int row = r_lo; row <= r_hi; ++row) {
            // Closest point of the cell's footprint to the sphere's axis: the cap is highest there.
            const double cz0 = z0 + row * cell;
            const double dz = gz - std::clamp(gz, cz0, cz0 + cell);
            for (int col = c_lo; col <= c_hi; ++col) {
                const double cx0 = x0 + col * cell;
                const double dx = gx - std::clamp(gx, cx0, cx0 + cell);
                const double d2 = dx * dx + dz * dz;
                if (d2 > rad * rad) continue;
                const auto h = static_cast<float>(top_centre + std::sqrt(rad * rad - d2));
                float& v = map.elevation_m[static_cast<std::size_t>(row) * map.cols + col];
                if (std::isnan(v) || h > v) v = h;
            }
        }
    }
    return map;
}

ReferenceLevel measure_reference_level(const ElevationMap& input, const ReferenceOptions& options)
{
    ReferenceLevel out;
    // Narrow data gaps (a missing column every few) are no walls: filled, they keep the annulus.
    const ElevationMap map = detail::fill_small_gaps(input);
    if (map.rows <= 0 || map.cols <= 0 || map.elevation_m.empty()) {
        out.message = "empty elevation map";
        return out;
    }
    const double cell = map.cell_size_m;
    const PlanePoint c = options.centre.value_or(
        PlanePoint{map.origin_x_m + 0.5 * map.cols * cell, map.origin_z_m + 0.5 * map.rows * cell});
    const double r_avail = std::min({c.x_m - map.origin_x_m, map.origin_x_m + map.cols * cell - c.x_m,
                                     c.z_m - map.origin_z_m, map.origin_z_m + map.rows * cell - c.z_m});
    if (!(r_avail > 0.0)) {
        out.message = "the annulus centre lies outside the map";
        return out;
    }
    // Distance of every cell to the nearest no-data cell or map edge (walls show as no-data).
    const cv::Mat dist = detail::distance_to_invalid(map);
    const double margin = options.wall_margin_m > 0.0 ? options.wall_margin_m : std::max(3.0 * cell, 0.05 * r_avail);

    std::vector<double> values, xs, zs;
    for (double shrink = 1.0; shrink >= 0.25 && values.empty(); shrink *= 0.5) {
        const double r_in = options.inner_fraction * r_avail * shrink;
        const double r_out = options.outer_fraction * r_avail * shrink;
        for (int row = 0; row < map.rows; ++row) {
            for (int col = 0; col < map.cols; ++col) {
                const float v = map.at(row, col);
                if (std::isnan(v) || dist.at<float>(row, col) * cell < margin) continue;
                const PlanePoint q = cell_centre(map, row, col);
                const double rr = std::hypot(q.x_m - c.x_m, q.z_m - c.z_m);
                if (rr >= r_in && rr <= r_out)
                    values.push_back(v), xs.push_back(q.x_m - c.x_m), zs.push_back(q.z_m - c.z_m);
            }
        }
        out.inner_radius_m = r_in;
        out.outer_radius_m = r_out;
    }
    if (values.empty()) {
        out.message = "no data in the far-field annulus (all no-data, or too close to walls)";
        return out;
    }
    out.cells = static_cast<long>(values.size());
    out.level_m = detail::median(values);
    out.centre_x_m = c.x_m;
    out.centre_z_m = c.z_m;
    if (options.fit_plane && values.size() >= 10) {
        // Robust plane: least squares over the inliers, which are the cells within 3 robust
        // deviations (1.4826 MAD) of the last fit; from the level, until the inliers settle.
        double a = out.level_m, bx = 0.0, bz = 0.0;
        std::vector<char> in(values.size(), 1);
        for (int round = 0; round < 8; ++round) {
            std::vector<double> dev(values.size());
            for (std::size_t k = 0; k < values.size(); ++k)
                dev[k] = std::abs(values[k] - (a + bx * xs[k] + bz * zs[k]));
            std::vector<double> sorted = dev;
            const double s = 1.4826 * detail::median(std::move(sorted));
            const double cut = std::max(3.0 * s, 1e-9 * (1.0 + std::abs(a)));
            bool changed = false;
            Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
            Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
            long used = 0;
            for (std::size_t k = 0; k < values.size(); ++k) {
                const char keep = dev[k] <= cut;
                changed |= keep != in[k];
                in[k] = keep;
                if (!keep) continue;
                const Eigen::Vector3d p(1.0, xs[k], zs[k]);
                n += p * p.transpose();
                rhs += p * values[k];
                ++used;
            }
            if (used < 10 || std::abs(n.determinant()) < 1e-30 * std::pow(n.norm(), 3)) break;
            const Eigen::Vector3d sol = n.ldlt().solve(rhs);
            a = sol[0], bx = sol[1], bz = sol[2];
            out.plane_inliers = used;
            if (!changed && round > 0) break;
        }
        out.plane = true;
        out.level_m = a;
        out.slope_x = bx;
        out.slope_z = bz;
        for (std::size_t k = 0; k < values.size(); ++k) values[k] -= a + bx * xs[k] + bz * zs[k];
        const double mid = detail::median(values);
        for (double& v : values) v = std::abs(v - mid);
    } else {
        for (double& v : values) v = std::abs(v - out.level_m);
    }
    out.roughness_m = 1.4826 * detail::median(std::move(values));
    out.valid = true;
    return out;
}

void level_map(ElevationMap& map, const ReferenceLevel& level)
{
    if (!level.valid) return;
    if (level.plane && (level.slope_x != 0.0 || level.slope_z != 0.0)) {
        for (int row = 0; row < map.rows; ++row)
            for (int col = 0; col < map.cols; ++col) {
                const PlanePoint q = cell_centre(map, row, col);
                float& v = map.elevation_m[static_cast<std::size_t>(row) * map.cols + col];
                v -= static_cast<float>(level.level_m + level.slope_x * (q.x_m - level.centre_x_m) +
                                        level.slope_z * (q.z_m - level.centre_z_m));
            }
    } else {
        const auto shift = static_cast<float>(level.level_m);
        for (float& v : map.elevation_m) v -= shift;  // NaN stays NaN
    }
    map.reference_level_m += level.level_m;
}

ElevationMap crop_map(const ElevationMap& map, PlanePoint centre, double radius_m)
{
    const double cell = map.cell_size_m;
    const auto first = [&](double lo, double origin) {
        return static_cast<int>(std::ceil((lo - origin) / cell - 0.5));
    };
    const auto last = [&](double hi, double origin) {
        return static_cast<int>(std::floor((hi - origin) / cell - 0.5));
    };
    const int c0 = std::max(0, first(centre.x_m - radius_m, map.origin_x_m));
    const int c1 = std::min(map.cols - 1, last(centre.x_m + radius_m, map.origin_x_m));
    const int r0 = std::max(0, first(centre.z_m - radius_m, map.origin_z_m));
    const int r1 = std::min(map.rows - 1, last(centre.z_m + radius_m, map.origin_z_m));
    if (!(radius_m > 0) || !std::isfinite(centre.x_m) || !std::isfinite(centre.z_m) || c1 - c0 + 1 < 16 ||
        r1 - r0 + 1 < 16)
        throw InputError(detail::sformat(
            "window of radius %g m about (%g, %g) m holds %d x %d cells of the map (x %g..%g m, z %g..%g m, cell "
            "%g m): it needs at least 16 x 16 (a centre on the map, a radius of at least 8 cells)",
            radius_m, centre.x_m, centre.z_m, std::max(0, c1 - c0 + 1), std::max(0, r1 - r0 + 1), map.origin_x_m,
            map.origin_x_m + map.cols * cell, map.origin_z_m, map.origin_z_m + map.rows * cell, cell));
    ElevationMap out;
    out.rows = r1 - r0 + 1;
    out.cols = c1 - c0 + 1;
    out.cell_size_m = cell;
    out.origin_x_m = map.origin_x_m + c0 * cell;
    out.origin_z_m = map.origin_z_m + r0 * cell;
    out.reference_level_m = map.reference_level_m;
    out.elevation_m.reserve(static_cast<std::size_t>(out.rows) * static_cast<std::size_t>(out.cols));
    std::size_t valid = 0;
    for (int r = r0; r <= r1; ++r)
        for (int c = c0; c <= c1; ++c) {
            out.elevation_m.push_back(map.at(r, c));
            valid += !std::isnan(map.at(r, c));
        }
    if (valid == 0)
        throw InputError(detail::sformat("window of radius %g m about (%g, %g) m holds no data (every cell no-data)",
                                         radius_m, centre.x_m, centre.z_m));
    return out;
}

std::string to_string(const ElevationMap& map)
{
    long valid = 0;
    for (float v : map.elevation_m) valid += std::isnan(v) ? 0 : 1;
    const auto [lo, hi] = detail::finite_range(map);
    const double total = std::max<double>(1.0, static_cast<double>(map.elevation_m.size()));
    return detail::sformat(
        "ElevationMap %d x %d cells of %g m at (%g, %g) m, %.1f %% valid, elevation %g..%g m, "
        "reference level %g m",
        map.rows, map.cols, map.cell_size_m, map.origin_x_m, map.origin_z_m, 100.0 * static_cast<double>(valid) / total,
        valid ? lo : 0.0f, valid ? hi : 0.0f, map.reference_level_m);
}

}  // namespace cratersim::morphology
