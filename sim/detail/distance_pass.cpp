// SPDX-License-Identifier: MIT
// The distance pass, scalar and AVX-512 (see distance_pass.h). Compiled with -ffp-contract=off
// (sim/CMakeLists.txt): the AVX-512 build has FMA, and a fused multiply-add would round the squared
// distance differently from the scalar multiply and add.
#include "sim/detail/distance_pass.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
#define CRATERSIM_HAVE_AVX512_PASS 1
#endif

namespace cratersim::sim::detail {

namespace {

// Pairs fetched ahead: their second body (x, v, omega) and their history. The cells around a
// particle lie far apart in the cell order, and these loads were the step's largest stalls.
constexpr std::uint32_t kPrefetchPairs = 16;

[[gnu::always_inline]] inline void prefetch_pair(const DistanceRows& q, std::uint32_t ahead)
{
    const std::size_t ja = q.cols[ahead];
    __builtin_prefetch(q.x + 3 * ja);
    __builtin_prefetch(q.v + 3 * ja);
    __builtin_prefetch(q.w + 3 * ja);
    __builtin_prefetch(q.history + static_cast<std::size_t>(q.width) * ahead);
}

[[gnu::always_inline]] inline void reset_history(const DistanceRows& q, std::uint32_t k)
{
    PairHistory* h = q.history + static_cast<std::size_t>(q.width) * k;
    for (int c = 0; c < q.width; ++c) h[c] = 0;
}

}  // namespace

int distance_pass_scalar(const DistanceRows& q, DistanceCursor& cursor, std::size_t row_end, ContactBatch& b, int n)
{
    const std::uint32_t* const offsets = q.offsets;
    const std::uint32_t* const cols = q.cols;
    const double* const x = q.x;
    const double* const radius = q.radius;
    PairLive* const live = q.live;
    std::size_t i = cursor.i;
    std::uint32_t k = cursor.k;
    for (; i < row_end; ++i) {
        const std::uint32_t end = offsets[i + 1];
        const double xi[3] = {x[3 * i], x[3 * i + 1], x[3 * i + 2]};
        const double ri = radius[i];
        for (; k < end; ++k) {
            if (n == ContactBatch::kCapacity) {
                cursor = {i, k};
                return n;
            }
            prefetch_pair(q, std::min(k + kPrefetchPairs, q.last_pair));
            const std::size_t j = cols[k];
            const double d0 = xi[0] - x[3 * j], d1 = xi[1] - x[3 * j + 1], d2 = xi[2] - x[3 * j + 2];
            const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
            const double rsum = ri + radius[j];
            const bool local = j < q.range_end;
            const bool touching = !(r2 >= rsum * rsum);
            // Written whether touching or not (no branch); kept by advancing n.
            b.row[n] = static_cast<std::uint32_t>(i);
            b.col[n] = static_cast<std::uint32_t>(j);
            b.pair[n] = k;
            b.d[0][n] = d0;
            b.d[1][n] = d1;
            b.d[2][n] = d2;
            b.r2[n] = r2;
            // A pair that has just separated (rare: the only branch here, so that a far pair costs
            // no misprediction): its history is reset, as LIGGGHTS does. Cross pairs are left to
            // the range that evaluates them (their flag is kept, their lane not kept).
            // A frozen pair (two sleepers) is left as it is, as a cross pair is.
            const auto was = static_cast<std::uint8_t>(live[k]);
            const auto keep = static_cast<std::uint8_t>(local & (was != static_cast<std::uint8_t>(PairLive::Frozen)));
            const auto now = static_cast<std::uint8_t>(touching);
            live[k] = static_cast<PairLive>(keep ? now : was);
            if ((was & ~now & keep) != 0) [[unlikely]]
                reset_history(q, k);
            n += static_cast<int>(touching & keep);
        }
    }
    cursor = {i, k};
    return n;
}

#ifdef CRATERSIM_HAVE_AVX512_PASS

// GCC 12's _mm512_i32gather_pd passes an undefined merge source to the builtin, and warns about
// its own header where it is inlined (a false positive: no lane is masked off).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace {

// Eight pairs per step, in pair order across rows (the rows are short: about four pairs each).
// No prefetches: the gathers already keep many loads in flight (prefetching the second bodies and
// the history as the scalar pass does measured no faster, 100k-grain bench bed). Both bodies'
// positions and radii are gathered, the squared distance computed with the scalar
// pass's operations in its order (multiplies and adds, no FMA), and the touching lanes compressed
// to the front and stored at the batch's end (the stores write eight lanes: the batch has
// ContactBatch::kSlack lanes of room beyond its capacity).
__attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"))) int distance_pass_avx512_impl(const DistanceRows& q,
                                                                                            DistanceCursor& cursor,
                                                                                            std::size_t row_end,
                                                                                            ContactBatch& b, int n)
{
    static_assert(ContactBatch::kSlack >= 8);
    const std::uint32_t* const cols = q.cols;
    const std::uint32_t* const rows = q.rows;
    const double* const x = q.x;
    const double* const radius = q.radius;
    PairLive* const live = q.live;
    const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256i bound = _mm256_set1_epi32(static_cast<int>(q.range_end));
    const __m128i maybe = _mm_set1_epi8(static_cast<char>(PairLive::Maybe));
    const __m128i frozen = _mm_set1_epi8(static_cast<char>(PairLive::Frozen));
    const std::uint32_t end = q.offsets[row_end];
    std::uint32_t k = cursor.k;
    while (k < end) {
        if (n > ContactBatch::kCapacity - 8) {
            cursor = {rows[k], k};
            return n;
        }
        const std::uint32_t left = end - k;
        const __mmask8 in = left >= 8 ? static_cast<__mmask8>(0xff) : static_cast<__mmask8>((1u << left) - 1u);
        const __m256i j = _mm256_maskz_loadu_epi32(in, cols + k);
        const __m256i i = _mm256_maskz_loadu_epi32(in, rows + k);
        __mmask8 local = _mm256_mask_cmplt_epu32_mask(in, j, bound);
        // Frozen pairs (two sleepers) are left as cross pairs are: not kept, flag and history alone.
        const __m128i was = _mm_maskz_loadu_epi8(local, live + k);
        local = static_cast<__mmask8>(local & ~_mm_mask_cmpeq_epi8_mask(local, was, frozen));
        // Eight pairs none of which is kept (all frozen or cross: the deep halo of a sleeping bed,
        // rows of two sleepers side by side) cost no gathers. Never taken with every grain awake
        // at one thread; nothing below is stored for them either way.
        if (local == 0) {
            k += 8;
            continue;
        }
        const __m256i j3 = _mm256_add_epi32(j, _mm256_add_epi32(j, j));
        // Unmasked gathers (no mask register to copy, no merge source): every lane's index is a
        // particle (0 past the range's end), and the lanes not kept are masked off below.
        const __m512d xj0 = _mm512_i32gather_pd(j3, x, 8);
        const __m512d xj1 = _mm512_i32gather_pd(j3, x + 1, 8);
        const __m512d xj2 = _mm512_i32gather_pd(j3, x + 2, 8);
        const __m512d rj = _mm512_i32gather_pd(j, radius, 8);
        // The first bodies: the eight pairs lie in a few consecutive rows, usually at most five,
        // whose positions are 15 consecutive doubles: two loads and permutes instead of gathers.
        __m512d xi0, xi1, xi2, ri;
        const std::uint32_t i_first = rows[k], i_last = rows[k + (left < 8 ? left : 8) - 1];
        if (i_last - i_first <= 4 && i_first + 8 <= q.count) [[likely]] {
            const __m512i rel =
                _mm512_cvtepu32_epi64(_mm256_sub_epi32(i, _mm256_set1_epi32(static_cast<int>(i_first))));
            const __m512i rel3 = _mm512_add_epi64(rel, _mm512_add_epi64(rel, rel));
            const __m512d lo = _mm512_loadu_pd(x + 3 * static_cast<std::size_t>(i_first));
            const __m512d hi = _mm512_loadu_pd(x + 3 * static_cast<std::size_t>(i_first) + 8);
            xi0 = _mm512_permutex2var_pd(lo, rel3, hi);
            xi1 = _mm512_permutex2var_pd(lo, _mm512_add_epi64(rel3, _mm512_set1_epi64(1)), hi);
            xi2 = _mm512_permutex2var_pd(lo, _mm512_add_epi64(rel3, _mm512_set1_epi64(2)), hi);
            ri = _mm512_permutexvar_pd(rel, _mm512_loadu_pd(radius + i_first));
        } else {
            const __m256i i3 = _mm256_add_epi32(i, _mm256_add_epi32(i, i));
            xi0 = _mm512_i32gather_pd(i3, x, 8);
            xi1 = _mm512_i32gather_pd(i3, x + 1, 8);
            xi2 = _mm512_i32gather_pd(i3, x + 2, 8);
            ri = _mm512_i32gather_pd(i, radius, 8);
        }
        const __m512d d0 = _mm512_sub_pd(xi0, xj0), d1 = _mm512_sub_pd(xi1, xj1), d2 = _mm512_sub_pd(xi2, xj2);
        const __m512d r2 =
            _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(d0, d0), _mm512_mul_pd(d1, d1)), _mm512_mul_pd(d2, d2));
        const __m512d rsum = _mm512_add_pd(ri, rj);
        // touching = !(r2 >= rsum^2), NaN included, as the scalar pass.
        const __mmask8 touch = _mm512_mask_cmp_pd_mask(local, r2, _mm512_mul_pd(rsum, rsum), _CMP_NGE_UQ);
        const auto was_live = static_cast<__mmask8>(_mm_mask_test_epi8_mask(local, was, was));
        _mm_mask_storeu_epi8(live + k, local, _mm_maskz_mov_epi8(touch, maybe));
        const unsigned separated = static_cast<unsigned>(was_live) & ~static_cast<unsigned>(touch);
        if (separated != 0) [[unlikely]]
            for (unsigned l = 0; l < 8; ++l)
                if (separated & (1u << l)) reset_history(q, k + l);
        _mm512_storeu_pd(b.d[0] + n, _mm512_maskz_compress_pd(touch, d0));
        _mm512_storeu_pd(b.d[1] + n, _mm512_maskz_compress_pd(touch, d1));
        _mm512_storeu_pd(b.d[2] + n, _mm512_maskz_compress_pd(touch, d2));
        _mm512_storeu_pd(b.r2 + n, _mm512_maskz_compress_pd(touch, r2));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(b.col + n), _mm256_maskz_compress_epi32(touch, j));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(b.row + n), _mm256_maskz_compress_epi32(touch, i));
        const __m256i pair = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), iota);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(b.pair + n), _mm256_maskz_compress_epi32(touch, pair));
        n += __builtin_popcount(static_cast<unsigned>(touch));
        k += 8;
    }
    cursor = {row_end, end};
    return n;
}

}  // namespace

#pragma GCC diagnostic pop

DistancePassFn distance_pass_avx512()
{
    __builtin_cpu_init();
    const bool ok = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                    __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
    return ok ? &distance_pass_avx512_impl : nullptr;
}

#else

DistancePassFn distance_pass_avx512() { return nullptr; }

#endif

DistancePassFn distance_pass()
{
    static const DistancePassFn chosen = [] {
        const char* simd = std::getenv("CRATERSIM_SIMD");
        const bool scalar = simd != nullptr && std::strcmp(simd, "scalar") == 0;
        const DistancePassFn fast = scalar ? nullptr : distance_pass_avx512();
        return fast != nullptr ? fast : &distance_pass_scalar;
    }();
    return chosen;
}

}  // namespace cratersim::sim::detail
