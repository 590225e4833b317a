// SPDX-License-Identifier: MIT
// The distance pass of the force loop: walks rows of the half neighbour list, appends every
// touching pair to a ContactBatch in pair order, and resets the history of pairs that have just
// separated. Two builds of the same pass: a scalar one (any x86-64 or other CPU) and an AVX-512 one
// (eight pairs per step in pair order across rows: gathered positions, a mask, compressed stores),
// picked once from cpuid. Both give the same batch contents, the same flags and the same history
// bit for bit (the test is a comparison of doubles computed by the same operations in the same
// order; the file is compiled without FMA contraction).
#pragma once

#include <cstddef>
#include <cstdint>

#include "sim/detail/contact_batch.h"
#include "sim/pair_history.h"

namespace cratersim::sim::detail {

/// Per pair: Zero guarantees a zero history (the pass then skips the reset of a pair that stays
/// apart); Maybe: the pair touched at its last evaluation; Frozen: both bodies are sleeping grains
/// (the pass skips the pair: not in the batch, its flag and history left alone).
enum class PairLive : std::uint8_t { Zero, Maybe, Frozen };

/// What the pass reads and writes, for one range of rows.
struct DistanceRows {
    const std::uint32_t* offsets = nullptr;  ///< CSR row offsets of the half list
    const std::uint32_t* cols = nullptr;  ///< second bodies (j > i)
    const std::uint32_t* rows = nullptr;  ///< first body of every pair (the row it lies in)
    const double* x = nullptr;  ///< positions, 3 per particle
    std::size_t count = 0;  ///< particles in x and radius
    const double* radius = nullptr;
    const double* v = nullptr;  ///< velocities and angular velocities: only prefetched
    const double* w = nullptr;
    PairHistory* history = nullptr;  ///< `width` values per pair
    PairLive* live = nullptr;  ///< one flag per pair
    int width = 0;
    /// Pairs whose second body is at or after this index are another range's ("cross" pairs): they
    /// are skipped, their flags and history left alone.
    std::uint32_t range_end = 0;
    std::uint32_t last_pair = 0;  ///< the last pair of the range (prefetches stop there)
};

/// Where the pass stands: row i, next pair k (rows before i are complete; k is the first pair of
/// row i or one within it).
struct DistanceCursor {
    std::size_t i = 0;
    std::uint32_t k = 0;
};

/// Appends the touching pairs (not Frozen) of rows [cursor.i, row_end) from pair cursor.k on to `b`, starting
/// at count n, and returns the new count. Stops early, with the cursor on the next pair to test,
/// when the batch has no room left for another step of the pass (the count is then at most
/// ContactBatch::kCapacity).
using DistancePassFn = int (*)(const DistanceRows& rows, DistanceCursor& cursor, std::size_t row_end, ContactBatch& b,
                               int n);

/// The scalar pass (the reference).
int distance_pass_scalar(const DistanceRows& rows, DistanceCursor& cursor, std::size_t row_end, ContactBatch& b, int n);
/// The AVX-512 pass, or nullptr when this build or this CPU has none.
DistancePassFn distance_pass_avx512();
/// The pass the solver uses: AVX-512 when the CPU has it, unless the environment variable
/// CRATERSIM_SIMD is "scalar" (read once).
DistancePassFn distance_pass();

}  // namespace cratersim::sim::detail
