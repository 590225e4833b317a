// SPDX-License-Identifier: MIT
// The solver's force schedule: how the force pass splits the contacts over threads, and the
// per-pair values derived at every partition (sim/README.md, "Determinism"). Internal to the
// solver: sim/solver.h only forward-declares it, so that users of the solver see none of sim/detail.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sim/detail/distance_pass.h"

namespace cratersim::sim::detail {

/// Doubles per evaluated contact slot: force on i, torque on i, torque on j, touching flag.
inline constexpr std::size_t kSlot = 10;
/// Ranges of rows per thread: one, statically assigned, so that each core keeps its particles.
inline constexpr std::size_t kRangesPerThread = 1;

/// Redone at every full rebuild (partition_rows): the small particles are split into ranges of
/// rows [row_begin[r], row_begin[r + 1]), one per task; a range writes only its own particles.
/// Pairs whose second body lies in a later range ("cross" pairs) are evaluated first into slots.
struct ForceSchedule {
    struct CrossPair {
        std::uint32_t i, k;  ///< row and pair index
    };
    std::vector<std::size_t> row_begin;
    std::vector<CrossPair> cross;  ///< in pair order
    std::vector<std::uint32_t> cross_in_offsets;  ///< per range: [off[r], off[r + 1]) of cross_in
    std::vector<std::uint32_t> cross_in;  ///< cross indices whose j is in range r, in pair order
    std::vector<std::uint32_t> cross_fill;  ///< scratch
    std::vector<double> cross_out;  ///< kSlot per cross pair
    std::vector<double> large_out;  ///< kSlot per large-list entry
    /// Per pair: Zero guarantees a zero history, so that the force pass resets only the history of
    /// pairs that have just separated. Derived from the history at every partition (nothing to
    /// save). An enum rather than a char type: its stores do not alias every other object.
    std::vector<PairLive> pair_live;
    /// Per small pair, derived at every partition as pair_live: its first body (the AVX-512
    /// distance pass walks pairs across rows).
    std::vector<std::uint32_t> pair_row;
    DistancePassFn distance_pass = nullptr;  ///< scalar or AVX-512 (the same bits)
};

}  // namespace cratersim::sim::detail
