// SPDX-License-Identifier: MIT
// The contact law over a batch of touching particle-particle contacts, stored as structure of
// arrays so that the compiler evaluates several contacts at once (SIMD lanes). Each lane runs the
// very same scalar code as detail::contact_law (contact_law.h): without FMA contraction
// (this file's translation unit is compiled with -ffp-contract=off) every lane gives the bits the
// scalar law gives, so results do not depend on the instruction set picked at run time, on the
// batch a contact falls in, or on the lane it takes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>

#include "core/contact_models.h"
#include "sim/contact_model.h"

namespace cratersim::sim::detail {

/// Touching pairs gathered for one evaluation, in pair order, as arrays per value (one lane per
/// contact). The solver fills the indices, geometry, bodies, coefficients and history;
/// evaluate_contact_batch writes the forces, the torques and the updated history.
struct ContactBatch {
    static constexpr int kCapacity = 32;
    /// Room beyond the capacity in the arrays the distance pass fills: its vector build stores
    /// eight lanes at a time (distance_pass.h).
    static constexpr int kSlack = 8;
    std::uint32_t row[kCapacity + kSlack];  ///< first body i
    std::uint32_t col[kCapacity + kSlack];  ///< second body j (> i)
    std::uint32_t pair[kCapacity + kSlack];  ///< index in the pair list (history slot)
    double d[3][kCapacity + kSlack];  ///< x_i - x_j, in m
    double r2[kCapacity + kSlack];  ///< |x_i - x_j|^2, below (R_i + R_j)^2
    double vr[3][kCapacity];  ///< v_i - v_j
    double wi[3][kCapacity];
    double wj[3][kCapacity];
    double ri[kCapacity], rj[kCapacity];
    /// The bodies' masses. R* = R_i R_j / (R_i + R_j) and m* = m_i m_j / (m_i + m_j) are computed
    /// per lane (two vector divisions a batch): stored per pair, they were 16 bytes of every listed
    /// pair streamed from memory at each step, and the force pass is bound by memory, not by the law.
    double mi[kCapacity], mj[kCapacity];
    /// The pair's coefficients: row k holds PairParams field kLaneCoefficients[k].
    double coef[kLaneCoefficientCount][kCapacity];
    double hist[6][kCapacity];  ///< history in, updated history out (the law's kHistory rows used)
    double f[3][kCapacity];  ///< force on i
    double ti[3][kCapacity];  ///< torque on i
    double tj[3][kCapacity];  ///< torque on j
};

/// Touching sphere-wall contacts gathered for one evaluation, as arrays per value (one lane per
/// contact): the same law with the wall as the second body (hertz_mindlin<rolling, true, update>).
struct WallBatch {
    static constexpr int kCapacity = 32;
    std::uint32_t row[kCapacity];  ///< the particle
    std::uint32_t contact[kCapacity];  ///< index in the wall list (history slot)
    double en[3][kCapacity];  ///< unit normal from the wall to the particle
    double r[kCapacity];  ///< centre to wall surface, in m
    double deltan[kCapacity];  ///< overlap, > 0
    double v[3][kCapacity], w[3][kCapacity];
    double ri[kCapacity], mi[kCapacity];
    double coef[kLaneCoefficientCount][kCapacity];  ///< as ContactBatch::coef
    double hist[6][kCapacity];  ///< history in, updated history out
    double f[3][kCapacity];  ///< force on the particle
    double ti[3][kCapacity];  ///< torque on the particle
};

/// Sets lane l's coefficients (the PairParams fields the law reads) in a ContactBatch or WallBatch.
template <class Batch>
[[gnu::always_inline]] inline void set_lane_params(Batch& b, int l, const PairParams& p)
{
    [&]<std::size_t... kK>(std::index_sequence<kK...>) __attribute__((always_inline))
    {
        ((b.coef[kK][l] = p.*kLaneCoefficients[kK]), ...);
    }
    (std::make_index_sequence<kLaneCoefficientCount>{});
}

/// Lane l's coefficients, as set by set_lane_params (the other fields zero).
template <class Batch>
[[gnu::always_inline]] inline PairParams lane_params(const Batch& b, int l)
{
    PairParams p;
    [&]<std::size_t... kK>(std::index_sequence<kK...>) __attribute__((always_inline))
    {
        ((p.*kLaneCoefficients[kK] = b.coef[kK][l]), ...);
    }
    (std::make_index_sequence<kLaneCoefficientCount>{});
    return p;
}

/// Evaluates lanes [0, n) of `b` (n <= kCapacity), every lane with the bits of the scalar wall law
/// (as evaluate_contact_batch).
void evaluate_wall_batch(const ContactModel& model, bool update, WallBatch& b, int n, double dt);

/// Evaluates lanes [0, n) of `b` (n <= kCapacity): the law of contact_law<Law, false, update>
/// (Law: the law of `model`) for each lane, with en, r and deltan derived from d, r2 and the radii as the solver's
/// scalar path derives them. Dispatches once per call to an AVX-512, AVX2 or baseline
/// build of the loop (GCC target_clones, chosen at load time from cpuid): the release binary stays
/// portable and every build gives identical bits.
void evaluate_contact_batch(const ContactModel& model, bool update, ContactBatch& b, int n, double dt);

}  // namespace cratersim::sim::detail
