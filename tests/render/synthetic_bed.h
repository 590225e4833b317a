// SPDX-License-Identifier: MIT
// Synthetic inputs for render tests: a bed of jittered layers of grains in a cylinder with a
// paraboloid crater cut out of the top, and straight projectile paths.
#pragma once

#include <cmath>
#include <random>

#include "core/fields.h"

namespace cratersim::testing {

/// Grains of radius ~r (+-10 %) in `layers` jittered square layers inside a cylinder of
/// `bed_radius`; top surface at elevation 0; a bowl of `crater_radius` and `crater_depth` removed.
inline GrainField synthetic_bed(double bed_radius, double r, int layers, double crater_radius, double crater_depth,
                                unsigned seed = 12111)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.15, 0.15), size(0.9, 1.1);
    GrainField g;
    std::vector<double> xs, ys, zs, rs;
    const double step = 2.0 * r;
    const int n = static_cast<int>(bed_radius / step);
    for (int layer = 0; layer < layers; ++layer) {
        for (int i = -n; i <= n; ++i)
            for (int k = -n; k <= n; ++k) {
                const double rad = r * size(rng);
                const double x = (i + 0.5 * (layer % 2) + jitter(rng)) * step;
                const double z = (k + 0.5 * (layer % 2) + jitter(rng)) * step;
                if (std::hypot(x, z) + rad > bed_radius) continue;
                const double y = (layer + 0.5) * step;  // y down: layer 0 is at the top
                const double rr = std::hypot(x, z);
                if (rr < crater_radius) {
                    const double floor = crater_depth * (1.0 - (rr / crater_radius) * (rr / crater_radius));
                    if (y - rad < floor) continue;
                }
                xs.push_back(x), ys.push_back(y - r), zs.push_back(z), rs.push_back(rad);
            }
    }
    g.resize(xs.size());
    for (std::size_t i = 0; i < xs.size(); ++i) {
        g.position_m.col(static_cast<Eigen::Index>(i)) << xs[i], ys[i], zs[i];
        g.radius_m[static_cast<Eigen::Index>(i)] = rs[i];
    }
    g.material_names = {"sand"};
    return g;
}

/// A straight path of `n` samples from `from` to `to` (m) over `duration_s`, velocities zero.
inline Trajectory straight_trajectory(int n, const Eigen::Vector3d& from, const Eigen::Vector3d& to, double duration_s)
{
    Trajectory t;
    t.time_s.resize(static_cast<std::size_t>(n));
    t.position_m.resize(3, n);
    t.velocity_m_s.setZero(3, n);
    t.angular_velocity_rad_s.setZero(3, n);
    for (int k = 0; k < n; ++k) {
        const double s = n > 1 ? k / double(n - 1) : 0.0;
        t.time_s[static_cast<std::size_t>(k)] = duration_s * s;
        t.position_m.col(k) = from + s * (to - from);
    }
    return t;
}

}  // namespace cratersim::testing
