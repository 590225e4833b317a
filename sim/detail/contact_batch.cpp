// SPDX-License-Identifier: MIT
// The batch contact law: detail::contact_law applied lane by lane in a loop the compiler
// vectorises. No intrinsics: the loop body is the scalar law itself (the reference path), and the
// instruction set is only a compiler target. Compiled with -ffp-contract=off (sim/CMakeLists.txt):
// an FMA would round differently from the scalar multiply and add; and with -fno-trapping-math, so
// that the sides of the law's selects are computed for every lane (no value changes: the flags are
// never read).
#include "sim/detail/contact_batch.h"

#include <cmath>

#include "sim/detail/contact_law.h"

namespace cratersim::sim::detail {

namespace {

template <class Law, bool kUpdate>
[[gnu::always_inline]] inline void batch_loop(ContactBatch& b, int n, double dt)
{
    constexpr int kWidth = Law::kHistory;
    for (int l = 0; l < n; ++l) {
        // The solver's scalar contact setup (pair_input), then the law.
        const double dx[3] = {b.d[0][l], b.d[1][l], b.d[2][l]};
        const double vr[3] = {b.vr[0][l], b.vr[1][l], b.vr[2][l]};
        const double wi[3] = {b.wi[0][l], b.wi[1][l], b.wi[2][l]};
        const double wj[3] = {b.wj[0][l], b.wj[1][l], b.wj[2][l]};
        const ContactInput c =
            pair_input(dx, b.r2[l], b.ri[l], b.rj[l], vr, wi, wj, reduced(b.ri[l], b.rj[l]), reduced(b.mi[l], b.mj[l]));
        const PairParams p = lane_params(b, l);
        double hist[kWidth];
        for (int k = 0; k < kWidth; ++k) hist[k] = b.hist[k][l];
        ContactOutput o;
        contact_law<Law, false, kUpdate>(p, c, hist, dt, o);
        for (int d = 0; d < 3; ++d) {
            b.f[d][l] = o.f[d];
            b.ti[d][l] = o.ti[d];
            b.tj[d][l] = o.tj[d];
        }
        if constexpr (kUpdate)
            for (int k = 0; k < kWidth; ++k) b.hist[k][l] = hist[k];
    }
}

template <class Law, bool kUpdate>
[[gnu::always_inline]] inline void wall_loop(WallBatch& b, int n, double dt)
{
    constexpr int kWidth = Law::kHistory;
    for (int l = 0; l < n; ++l) {
        // The wall contact setup (wall_input), then the law.
        const double en[3] = {b.en[0][l], b.en[1][l], b.en[2][l]};
        const double v[3] = {b.v[0][l], b.v[1][l], b.v[2][l]};
        const double w[3] = {b.w[0][l], b.w[1][l], b.w[2][l]};
        const ContactInput c = wall_input(en, b.r[l], b.deltan[l], v, w, b.ri[l], b.mi[l]);
        const PairParams p = lane_params(b, l);
        double hist[kWidth];
        for (int k = 0; k < kWidth; ++k) hist[k] = b.hist[k][l];
        ContactOutput o;
        contact_law<Law, true, kUpdate>(p, c, hist, dt, o);
        for (int d = 0; d < 3; ++d) {
            b.f[d][l] = o.f[d];
            b.ti[d][l] = o.ti[d];
        }
        if constexpr (kUpdate)
            for (int k = 0; k < kWidth; ++k) b.hist[k][l] = hist[k];
    }
}

// One entry point per (update, wall) pair, each cloned for AVX-512, AVX2 and the x86-64 baseline
// (resolved once, at load time); each dispatches on the law once per call (with_contact_model, inlined
// so that every law's loop is compiled for the clone's target). avx512f and avx2 do not enable FMA in
// GCC, and contraction is off anyway. Not on other architectures: the plain build there.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CRATERSIM_BATCH_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define CRATERSIM_BATCH_CLONES
#endif

template <bool kUpdate>
[[gnu::always_inline]] inline void batch_any(const ContactModel& m, ContactBatch& b, int n, double dt)
{
    with_contact_model(
        m, [&](auto law) __attribute__((always_inline)) { batch_loop<decltype(law), kUpdate>(b, n, dt); });
}

template <bool kUpdate>
[[gnu::always_inline]] inline void wall_any(const ContactModel& m, WallBatch& b, int n, double dt)
{
    with_contact_model(
        m, [&](auto law) __attribute__((always_inline)) { wall_loop<decltype(law), kUpdate>(b, n, dt); });
}

CRATERSIM_BATCH_CLONES void batch_step(ContactModel m, ContactBatch& b, int n, double dt)
{
    batch_any<true>(m, b, n, dt);
}
CRATERSIM_BATCH_CLONES void batch_fixed(ContactModel m, ContactBatch& b, int n, double dt)
{
    batch_any<false>(m, b, n, dt);
}
CRATERSIM_BATCH_CLONES void wall_step(ContactModel m, WallBatch& b, int n, double dt) { wall_any<true>(m, b, n, dt); }
CRATERSIM_BATCH_CLONES void wall_fixed(ContactModel m, WallBatch& b, int n, double dt) { wall_any<false>(m, b, n, dt); }

#undef CRATERSIM_BATCH_CLONES

}  // namespace

void evaluate_contact_batch(const ContactModel& model, bool update, ContactBatch& b, int n, double dt)
{
    update ? batch_step(model, b, n, dt) : batch_fixed(model, b, n, dt);
}

void evaluate_wall_batch(const ContactModel& model, bool update, WallBatch& b, int n, double dt)
{
    update ? wall_step(model, b, n, dt) : wall_fixed(model, b, n, dt);
}

}  // namespace cratersim::sim::detail
