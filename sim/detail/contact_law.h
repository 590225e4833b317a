// SPDX-License-Identifier: MIT
// The contact law for one contact, composed of one entry per sub-model slot (core/contact_models.h;
// docs/contact-model.md, sections 2-10): the normal spring (Hertz or Hooke), the dashpots from the
// restitution coefficient, the tangential history spring with its Coulomb cap, and the rolling
// resistance (none, CDT or EPSD2). Inlined into the solver's loops; the law is a template
// parameter (ContactLaw<...>, chosen once per step by with_contact_model), so there is no
// per-contact dispatch.
#pragma once

#include <cmath>

#include "core/contact_models.h"
#include "sim/contact_model.h"

namespace cratersim::sim::detail {

/// One contact's geometry and kinematics. Particle i is the first body; j is a particle or a wall.
struct ContactInput {
    double en[3];  ///< unit normal from j (or the wall) to i
    double r;  ///< centre distance (wall: centre to wall surface), in m
    double deltan;  ///< overlap, > 0, in m
    double vr[3];  ///< v_i - v_j (wall: v_i), in m/s
    double wi[3];  ///< omega_i
    double wj[3];  ///< omega_j (wall: unused)
    double ri, rj;  ///< radii (wall: rj unused)
    double reff;  ///< R* = R_i R_j / (R_i + R_j), computed so (wall: unused, R* = R_i)
    double meff;  ///< m* = m_i m_j / (m_i + m_j) (wall: m_i)
};

/// Force on i and torques on i and j of one contact.
struct ContactOutput {
    double f[3];
    double ti[3];
    double tj[3];
};

inline double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// The reduced value a b / (a + b) of two radii (R*) or masses (m*), in this one order of operations
/// wherever a contact's R* or m* is formed (batch lanes, scalar pairs, frozen sums), so that all
/// give the same bits.
[[gnu::always_inline]] inline double reduced(double a, double b) { return a * b / (a + b); }

/// The input of a touching pair: the one setup of the solver's scalar path and of the batch lanes,
/// so that a contact gives the same bits in either. d = x_i - x_j, r2 = |d|^2 < (R_i + R_j)^2,
/// vr = v_i - v_j; R* and m* of the pair, computed as R_i R_j / (R_i + R_j) and m_i m_j / (m_i + m_j).
[[gnu::always_inline]] inline ContactInput pair_input(const double* d, double r2, double ri, double rj,
                                                      const double* vr, const double* wi, const double* wj, double reff,
                                                      double meff)
{
    ContactInput c;
    const double r = std::sqrt(r2);
    const double inv_r = 1.0 / r;
    for (int k = 0; k < 3; ++k) {
        c.en[k] = d[k] * inv_r;
        c.vr[k] = vr[k];
        c.wi[k] = wi[k];
        c.wj[k] = wj[k];
    }
    c.r = r;
    c.deltan = (ri + rj) - r;
    c.ri = ri;
    c.rj = rj;
    c.reff = reff;
    c.meff = meff;
    return c;
}

/// The input of a sphere-wall contact: the one setup of the wall batch and the frozen sums. en:
/// unit normal from the wall, dist: centre to wall, deltan = R_i - dist > 0.
[[gnu::always_inline]] inline ContactInput wall_input(const double* en, double dist, double deltan, const double* v,
                                                      const double* w, double ri, double mi)
{
    ContactInput c;
    for (int k = 0; k < 3; ++k) {
        c.en[k] = en[k];
        c.vr[k] = v[k];
        c.wi[k] = w[k];
        c.wj[k] = 0.0;
    }
    c.r = dist;
    c.deltan = deltan;
    c.ri = ri;
    c.rj = 0.0;
    c.reff = ri;
    c.meff = mi;
    return c;
}

/// The normal slot's stiffnesses at overlap deltan: kn (normal spring, F = kn deltan), kt
/// (tangential spring) and kd (the stiffness the dashpots are set from: gamma = factor sqrt(kd m*)).
struct Stiffness {
    double kn, kt, kd;
};

template <NormalModel kNormal>
[[gnu::always_inline]] inline Stiffness normal_stiffness(const PairParams& p, double reff, double meff, double deltan)
{
    if constexpr (kNormal == NormalModel::Hertz) {
        // S_n = 2 E* sqrt(R* deltan), S_t = 8 G* sqrt(R* deltan), kn = 4/3 E* sqrt(R* deltan) (section 5).
        const double sqrtval = std::sqrt(reff * deltan);
        const double sn = p.sn_factor * sqrtval;
        const double st = p.st_factor * sqrtval;
        const double kn = p.kn_factor * sqrtval;
        return {kn, st, sn};
    } else {  // Hooke: kn from the characteristic velocity, independent of the overlap; kt = kn.
        const double kn = p.hooke_stiffness * std::pow(reff * reff * meff, 0.2);
        return {kn, kn, kn};
    }
}

/// Evaluates the contact law `Law` (a ContactLaw<...>) and updates `hist` (Law::kHistory values:
/// 3 shear values, then 3 rolling-torque values for EPSD2) when `kUpdate`. `kWall`: j is a wall
/// (R* = R_i, rolling velocity from wr). Always inlined into the solver's loops, so that the input
/// and output stay in registers.
template <class Law, bool kWall, bool kUpdate>
[[gnu::always_inline]] inline void contact_law(const PairParams& p, const ContactInput& c, double* hist, double dt,
                                               ContactOutput& out)
{
    static_assert(Law::kDamping == DampingModel::Restitution && Law::kTangential == TangentialModel::History,
                  "a new damping or tangential entry needs its law here");
    constexpr RollingModel kRolling = Law::kRolling;
    const double* en = c.en;
    const double vn = dot3(c.vr, en);
    const double vt[3] = {c.vr[0] - vn * en[0], c.vr[1] - vn * en[1], c.vr[2] - vn * en[2]};
    const double cri = c.ri - 0.5 * c.deltan;
    const double crj = kWall ? 0.0 : c.rj - 0.5 * c.deltan;
    // w = cri w_i + crj w_j; tangential velocity at the contact vtr = vt - w x en.
    double w[3];
    if constexpr (kWall) {
        w[0] = cri * c.wi[0];
        w[1] = cri * c.wi[1];
        w[2] = cri * c.wi[2];
    } else {
        w[0] = cri * c.wi[0] + crj * c.wj[0];
        w[1] = cri * c.wi[1] + crj * c.wj[1];
        w[2] = cri * c.wi[2] + crj * c.wj[2];
    }
    const double vtr[3] = {vt[0] - (w[1] * en[2] - w[2] * en[1]), vt[1] - (w[2] * en[0] - w[0] * en[2]),
                           vt[2] - (w[0] * en[1] - w[1] * en[0])};

    // Normal slot: the spring (section 5 'Normal force').
    const double reff = kWall ? c.ri : c.reff;
    const Stiffness k = normal_stiffness<Law::kNormal>(p, reff, c.meff, c.deltan);
    const double kn = k.kn;
    const double kt = k.kt;
    // Damping slot (restitution): gamma = factor sqrt(k_d m*) for both dashpots; the tangential
    // factor is a constant of the pair, so gamma_t comes from the same square root (the law is bound
    // by its divisions and roots).
    const double root_kd_m = std::sqrt(k.kd * c.meff);
    const double gamman = p.damping_factor * root_kd_m;
    const double gammat = p.tangential_damping_factor * root_kd_m;
    const double fn = kn * c.deltan - gamman * vn;

    // Tangential slot (history): spring, projected on the contact plane, Coulomb cap (section 6).
    // The history is read into registers and written back at the end.
    double shear[3] = {hist[0], hist[1], hist[2]};
    if constexpr (kUpdate) {
        shear[0] += vtr[0] * dt;
        shear[1] += vtr[1] * dt;
        shear[2] += vtr[2] * dt;
        const double rsht = dot3(shear, en);
        shear[0] -= rsht * en[0];
        shear[1] -= rsht * en[1];
        shear[2] -= rsht * en[2];
    }
    const double shrmag = std::sqrt(dot3(shear, shear));
    // Sliding (ft_shear above the cap): the spring force scaled to the cap and the history to match,
    // shear x ratio (LIGGGHTS writes -Ft/kt: the same to round-off, without three divisions; none
    // when shrmag is 0); sticking: the spring plus the dashpot. Written as selects, without
    // branches, so that the batch loop (contact_batch.cpp) vectorises; the values are those of the
    // branches (the unused side may be inf or NaN, and is discarded).
    const double ft_shear = kt * shrmag;
    const double ft_friction = p.friction * std::fabs(fn);
    const bool sliding = ft_shear > ft_friction;
    const bool rescale = sliding && shrmag != 0.0;
    const double ratio = ft_friction / ft_shear;
    double ft[3];
    for (int d = 0; d < 3; ++d) {
        const double spring = -kt * shear[d];
        const double capped = spring * ratio;
        ft[d] = sliding ? (shrmag != 0.0 ? capped : 0.0) : spring - gammat * vtr[d];
        if constexpr (kUpdate) shear[d] = rescale ? shear[d] * ratio : shear[d];
    }

    if constexpr (kUpdate) {
        hist[0] = shear[0];
        hist[1] = shear[1];
        hist[2] = shear[2];
    }

    out.f[0] = fn * en[0] + ft[0];
    out.f[1] = fn * en[1] + ft[1];
    out.f[2] = fn * en[2] + ft[2];
    const double tor[3] = {en[1] * ft[2] - en[2] * ft[1], en[2] * ft[0] - en[0] * ft[2], en[0] * ft[1] - en[1] * ft[0]};
    for (int d = 0; d < 3; ++d) {
        out.ti[d] = -cri * tor[d];
        out.tj[d] = -crj * tor[d];
    }

    // Rolling slot (section 8): torque_i -= M_r, torque_j += M_r.
    if constexpr (kRolling != RollingModel::None) {
        double wrel[3];
        if constexpr (kWall) {
            const double inv_r = 1.0 / c.r;
            wrel[0] = w[0] * inv_r;
            wrel[1] = w[1] * inv_r;
            wrel[2] = w[2] * inv_r;
        } else {
            wrel[0] = c.wi[0] - c.wj[0];
            wrel[1] = c.wi[1] - c.wj[1];
            wrel[2] = c.wi[2] - c.wj[2];
        }
        double mr[3] = {0.0, 0.0, 0.0};
        if constexpr (kRolling == RollingModel::Cdt) {
            // Pair: mu_r kn deltan R*; wall: mu_r kn (R_i - r) cr_i (LIGGGHTS's lever). Zero when
            // wmag is 0 (a select: s is then inf and the products NaN, discarded).
            const double wmag = std::sqrt(dot3(wrel, wrel));
            const double lever = kWall ? cri : reff;
            const double s = p.rolling_friction * kn * c.deltan * lever / wmag;
            double m[3];
            for (int d = 0; d < 3; ++d) m[d] = s * wrel[d];
            const double mn = dot3(m, en);
            for (int d = 0; d < 3; ++d) mr[d] = wmag > 0.0 ? m[d] - mn * en[d] : 0.0;
        } else {  // Epsd2: incremental spring kr = kt R*^2, capped at mu_r R* |Fn|, no dashpot.
            static_assert(kRolling == RollingModel::Epsd2, "a new rolling entry needs its law here");
            const double wn = dot3(wrel, en);
            const double kr_dt = kt * reff * reff * dt;
            const double mr_old[3] = {hist[3], hist[4], hist[5]};
            for (int d = 0; d < 3; ++d) mr[d] = kUpdate ? mr_old[d] + kr_dt * (wrel[d] - wn * en[d]) : mr_old[d];
            const double mag = std::sqrt(dot3(mr, mr));
            const double cap = std::fabs(fn) * reff * p.rolling_friction;
            const double factor = cap / mag;  // used only when mag > cap (a select, as above)
            for (int d = 0; d < 3; ++d) mr[d] = mag > cap ? mr[d] * factor : mr[d];
            if constexpr (kUpdate)
                for (int d = 0; d < 3; ++d) hist[3 + d] = mr[d];
        }
        for (int d = 0; d < 3; ++d) {
            out.ti[d] -= mr[d];
            out.tj[d] += mr[d];
        }
    }
}

/// Elastic energy stored in one contact of law `m`, in J: the normal spring (Hertz 2/5 kn deltan^2,
/// Hooke 1/2 kn deltan^2) plus the tangential spring 1/2 kt |shear|^2, plus the EPSD2 rolling
/// spring 1/2 |M_r|^2 / kr. `meff`: m* (wall: m_i).
template <bool kWall>
inline double contact_elastic_energy(const ContactModel& m, const PairParams& p, double ri, double rj, double meff,
                                     double deltan, const double* hist)
{
    const double reff = kWall ? ri : reduced(ri, rj);
    // The law's own stiffnesses (normal_stiffness), and the integral of its normal spring force.
    const bool hertz = m.normal == NormalModel::Hertz;
    const Stiffness k = hertz ? normal_stiffness<NormalModel::Hertz>(p, reff, meff, deltan)
                              : normal_stiffness<NormalModel::Hooke>(p, reff, meff, deltan);
    const double kt = k.kt;
    double e = (hertz ? 0.4 : 0.5) * k.kn * deltan * deltan;
    e += 0.5 * kt * dot3(hist, hist);
    if (m.rolling == RollingModel::Epsd2 && kt > 0.0) e += 0.5 * dot3(hist + 3, hist + 3) / (kt * reff * reff);
    return e;
}

}  // namespace cratersim::sim::detail
