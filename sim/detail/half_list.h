// SPDX-License-Identifier: MIT
// NeighborLists::fill_rows (and so fill_half_list): a CSR list's rows in one pass, a share of the rows per thread
// (sim/neighbor_list.h). Internal to the neighbour lists: included by neighbor_list.cpp and
// neighbor_sleep.cpp only.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <omp.h>

#include "sim/neighbor_list.h"

namespace cratersim::sim {

template <class Row>
void NeighborLists::fill_rows(std::size_t rows, bool parallel, int threads,
                              std::vector<std::vector<ParticleIndex>>& buffers, std::vector<std::uint32_t>& offsets,
                              std::vector<ParticleIndex>& cols, const Row& row)
{
    const int requested = parallel ? std::max(threads, 1) : 1;
    if (buffers.size() < static_cast<std::size_t>(requested)) buffers.resize(static_cast<std::size_t>(requested));
    int team = 1;
    offsets[0] = 0;
#pragma omp parallel if (parallel) num_threads(requested)
    {
        const auto t = static_cast<std::size_t>(omp_get_thread_num());
        const auto nt = static_cast<std::size_t>(omp_get_num_threads());
#pragma omp single nowait
        team = static_cast<int>(nt);
        std::vector<ParticleIndex>& out = buffers[t];
        out.clear();
        for (std::size_t i = rows * t / nt; i < rows * (t + 1) / nt; ++i) {
            const std::size_t before = out.size();
            row(i, out);
            offsets[i + 1] = static_cast<std::uint32_t>(out.size() - before);
        }
    }
    for (std::size_t i = 0; i < rows; ++i) offsets[i + 1] += offsets[i];
    cols.resize(offsets[rows]);
    const auto nt = static_cast<std::size_t>(team);
#pragma omp parallel for if (parallel) num_threads(team) schedule(static)
    for (std::int64_t tt = 0; tt < team; ++tt) {
        const auto t = static_cast<std::size_t>(tt);
        std::copy(buffers[t].begin(), buffers[t].end(),
                  cols.begin() + static_cast<std::ptrdiff_t>(offsets[rows * t / nt]));
    }
}

template <class F>
inline void NeighborLists::for_cells_around(std::uint32_t c, int reach, F&& f) const
{
    const int cx = static_cast<int>(c % static_cast<std::uint32_t>(dims_[0]));
    const int cy = static_cast<int>((c / static_cast<std::uint32_t>(dims_[0])) % static_cast<std::uint32_t>(dims_[1]));
    const int cz = static_cast<int>(c / static_cast<std::uint32_t>(dims_[0] * dims_[1]));
    for (int z = std::max(cz - reach, 0); z <= std::min(cz + reach, dims_[2] - 1); ++z)
        for (int y = std::max(cy - reach, 0); y <= std::min(cy + reach, dims_[1] - 1); ++y)
            for (int xx = std::max(cx - reach, 0); xx <= std::min(cx + reach, dims_[0] - 1); ++xx)
                f(static_cast<std::size_t>(xx + dims_[0] * (y + dims_[1] * z)));
}

inline void NeighborLists::append_half_row(const double* x, const double* rad, std::size_t i,
                                           std::vector<ParticleIndex>& out) const
{
    const double skin = settings_.skin_m;
    const double* xi = x + 3 * i;
    for_cells_around(cell_of_[i], 1, [&](std::size_t cc) {
        const std::uint32_t jb = std::max(cell_start_[cc], static_cast<std::uint32_t>(i + 1));
        for (std::uint32_t j = jb; j < cell_start_[cc + 1]; ++j) {
            const double* xj = x + 3 * static_cast<std::size_t>(j);
            const double d0 = xi[0] - xj[0], d1 = xi[1] - xj[1], d2 = xi[2] - xj[2];
            const double cut = rad[i] + rad[j] + skin;
            if (d0 * d0 + d1 * d1 + d2 * d2 < cut * cut) out.push_back(j);
        }
    });
}

}  // namespace cratersim::sim
