// SPDX-License-Identifier: MIT
// Sizing of a uniform cell grid over a box: the cells of the neighbour lists and of the sleep grid.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace cratersim::sim::detail {

/// Cells of side `cell_m` (at least) over the box [lo, hi], at most `max_cells` of them: the side
/// grows by 1.25 until they fit (sparse, far-flung particles: coarser cells, still correct).
/// Sets `cell_m` to the side used and `dims` to the cells along x, y, z.
inline void fit_cell_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double max_cells, double& cell_m,
                          int dims[3])
{
    for (;;) {
        double total = 1.0, n[3];
        for (int d = 0; d < 3; ++d) {
            n[d] = std::floor((hi[d] - lo[d]) / cell_m) + 1.0;
            total *= n[d];
        }
        if (total <= max_cells) {
            for (int d = 0; d < 3; ++d) dims[d] = static_cast<int>(n[d]);
            return;
        }
        cell_m *= 1.25;
    }
}

}  // namespace cratersim::sim::detail
