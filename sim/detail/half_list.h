// SPDX-License-Identifier: MIT
// NeighborLists::fill_half_list: the half list's rows in one pass, a share of the rows per thread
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
void NeighborLists::fill_half_list(std::size_t rows, bool parallel, int threads, const Row& row)
{
    const int requested = parallel ? std::max(threads, 1) : 1;
    if (thread_pairs_.size() < static_cast<std::size_t>(requested))
        thread_pairs_.resize(static_cast<std::size_t>(requested));
    int team = 1;
    pair_offsets[0] = 0;
#pragma omp parallel if (parallel) num_threads(requested)
    {
        const auto t = static_cast<std::size_t>(omp_get_thread_num());
        const auto nt = static_cast<std::size_t>(omp_get_num_threads());
#pragma omp single nowait
        team = static_cast<int>(nt);
        std::vector<ParticleIndex>& out = thread_pairs_[t];
        out.clear();
        for (std::size_t i = rows * t / nt; i < rows * (t + 1) / nt; ++i) {
            const std::size_t before = out.size();
            row(i, out);
            pair_offsets[i + 1] = static_cast<std::uint32_t>(out.size() - before);
        }
    }
    for (std::size_t i = 0; i < rows; ++i) pair_offsets[i + 1] += pair_offsets[i];
    pair_j.resize(pair_offsets[rows]);
    const auto nt = static_cast<std::size_t>(team);
#pragma omp parallel for if (parallel) num_threads(team) schedule(static)
    for (std::int64_t tt = 0; tt < team; ++tt) {
        const auto t = static_cast<std::size_t>(tt);
        std::copy(thread_pairs_[t].begin(), thread_pairs_[t].end(),
                  pair_j.begin() + static_cast<std::ptrdiff_t>(pair_offsets[rows * t / nt]));
    }
}

}  // namespace cratersim::sim
