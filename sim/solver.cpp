// SPDX-License-Identifier: MIT
// Time stepping, force evaluation (per-contact slots + per-particle gather), stability monitor.
#include "sim/solver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <omp.h>

#include "core/errors.h"
#include "core/log.h"
#include "core/material.h"
#include "sim/detail/contact_kernel.h"

namespace cratersim::sim {

namespace {

constexpr int kOut = 9;  // doubles per contact slot
constexpr std::uint32_t kWallId = std::numeric_limits<std::uint32_t>::max();

std::string fmt(const char* f, double v)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

/// Fixed-block sum: the same result for any thread count.
double block_sum(const std::vector<double>& v, std::size_t n)
{
    constexpr std::size_t kBlock = 4096;
    double total = 0.0;
    for (std::size_t b = 0; b < n; b += kBlock) {
        double s = 0.0;
        for (std::size_t i = b; i < std::min(n, b + kBlock); ++i) s += v[i];
        total += s;
    }
    return total;
}

}  // namespace

Solver::Solver(SolverConfig config, Particles particles) : config_(std::move(config)), particles_(std::move(particles))
{
    const ContactTable& t = config_.contacts;
    if (!(config_.dt_s > 0.0)) throw InputError("solver: dt must be positive");
    if (t.type_count() == 0) throw InputError("solver: the contact table is empty");
    if (config_.stability.check_interval_steps < 1) throw InputError("solver: check interval must be >= 1");
    threads_ = config_.threads > 0 ? config_.threads : omp_get_max_threads();
    const std::size_t n = particles_.size();
    // Types present, and a check that every pair that can meet has coefficients.
    std::vector<char> present(t.type_count(), 0);
    std::vector<double> r_min(t.type_count(), HUGE_VAL), r_sum(t.type_count(), 0.0), m_sum(t.type_count(), 0.0);
    std::vector<std::size_t> count(t.type_count(), 0);
    for (std::size_t i = 0; i < n; ++i) {
        const TypeId ty = particles_.type[i];
        if (ty >= t.type_count()) throw InputError("solver: particle type " + std::to_string(ty) + " not in the table");
        present[ty] = 1;
        r_min[ty] = std::min(r_min[ty], particles_.radius_m[i]);
        r_sum[ty] += particles_.radius_m[i];
        m_sum[ty] += particles_.mass_kg[i];
        ++count[ty];
    }
    double vmax = 0.0;
    for (Eigen::Index i = 0; i < particles_.velocity_m_s.cols(); ++i)
        vmax = std::max(vmax, particles_.velocity_m_s.col(i).norm());
    const double vref = config_.reference_speed_m_s > 0.0 ? config_.reference_speed_m_s : std::max(1.0, 2.0 * vmax);
    min_rayleigh_s_ = HUGE_VAL;
    auto add_scales = [&](TypeId a, TypeId b, bool wall) {
        if (!t.params(a, b).defined)
            throw InputError("solver: no contact coefficients for " + t.name(a) + "-" + t.name(b));
        PairTimeScales s;
        s.pair = t.name(a) + "-" + t.name(b);
        const double ra = r_sum[a] / static_cast<double>(count[a]), ma = m_sum[a] / static_cast<double>(count[a]);
        s.rayleigh_time_s = rayleigh_time(t.material(a), r_min[a]);
        double reff = ra, meff = ma;
        if (!wall) {
            s.rayleigh_time_s = std::min(s.rayleigh_time_s, rayleigh_time(t.material(b), r_min[b]));
            const double rb = r_sum[b] / static_cast<double>(count[b]), mb = m_sum[b] / static_cast<double>(count[b]);
            reff = ra * rb / (ra + rb);
            meff = ma * mb / (ma + mb);
        }
        s.reference_speed_m_s = vref;
        s.hertz_time_s = hertz_contact_time(meff, reff, t.params(a, b).youngs_eff_pa, vref);
        if (s.rayleigh_time_s < min_rayleigh_s_) {
            min_rayleigh_s_ = s.rayleigh_time_s;
            min_rayleigh_pair_ = s.pair;
        }
        time_scales_.push_back(s);
    };
    for (TypeId a = 0; a < t.type_count(); ++a)
        for (TypeId b = a; b < t.type_count(); ++b)
            if (present[a] && present[b] && (a != b || count[a] > 1)) add_scales(a, b, false);
    for (const Wall& w : config_.walls) {
        if (w.type >= t.type_count()) throw InputError("solver: wall type not in the table");
        for (TypeId a = 0; a < t.type_count(); ++a)
            if (present[a] &&
                std::none_of(time_scales_.begin(), time_scales_.end(),
                             [&](const PairTimeScales& s) { return s.pair == t.name(a) + "-" + t.name(w.type); }))
                add_scales(a, w.type, true);
    }
    for (const PairTimeScales& s : time_scales_)
        log_info("sim: " + s.pair + ": Rayleigh time " + fmt("%.3e", s.rayleigh_time_s) + " s, Hertz contact time " +
                 fmt("%.3e", s.hertz_time_s) + " s at " + fmt("%.3g", s.reference_speed_m_s) + " m/s; dt/T_R = " +
                 fmt("%.3f", config_.dt_s / s.rayleigh_time_s));
    if (n > 0 && !std::isfinite(min_rayleigh_s_)) min_rayleigh_s_ = 0.0;
    setup();
}

Particles& Solver::modify_particles()
{
    dirty_ = true;
    return particles_;
}

void Solver::on_step(Callback callback, std::uint64_t every)
{
    callback_ = std::move(callback);
    callback_every_ = std::max<std::uint64_t>(every, 1);
}

void Solver::setup()
{
    double r_min = HUGE_VAL;
    for (double r : particles_.radius_m) r_min = std::min(r_min, r);
    NeighborSettings ns;
    ns.skin_m = config_.skin_m > 0.0 ? config_.skin_m : (particles_.size() > 0 ? 0.2 * r_min : 1e-3);
    ns.large_radius_factor = config_.large_radius_factor;
    ns.parallel_min_particles = config_.parallel_min_particles;
    // Keep the lists (and so the contact history) when only values changed; re-initialise when
    // particles were added or removed.
    if (lists_.pair_offsets.size() != particles_.size() + 1 || lists_initialized_for_ != particles_.size())
        lists_.init(particles_, ns, config_.walls.size(), history_width(config_.rolling_model));
    lists_initialized_for_ = particles_.size();
    lists_.rebuild(particles_, config_.walls, threads_);
    compute_forces(false);
    have_reference_ = false;
    dirty_ = false;
}

namespace {

/// Half kick of nve/sphere for particle i: v += dt/2 (f/m + g), omega += dt/2 torque/I.
inline void half_kick(std::int64_t i, const Particles& p, double dtf, const Eigen::Vector3d& g, double* v, double* w)
{
    const auto u = static_cast<std::size_t>(i);
    const double im = dtf * p.inv_mass_1_kg[u];
    const double ii = dtf * p.inv_inertia_1_kg_m2[u];
    const double gk = p.inv_mass_1_kg[u] > 0.0 ? dtf : 0.0;  // a fixed particle feels no gravity
    const double* f = p.force_n.data() + 3 * i;
    const double* t = p.torque_n_m.data() + 3 * i;
    for (int d = 0; d < 3; ++d) {
        v[3 * i + d] += im * f[d] + gk * g[d];
        w[3 * i + d] += ii * t[d];
    }
}

}  // namespace

void Solver::initial_integrate()
{
    Particles& p = particles_;
    const auto n = static_cast<std::int64_t>(p.size());
    const double dt = config_.dt_s;
    double* x = p.position_m.data();
    double* v = p.velocity_m_s.data();
    double* w = p.angular_velocity_rad_s.data();
#pragma omp parallel for if (particles_.size() >= config_.parallel_min_particles) num_threads(threads_) schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
        half_kick(i, p, 0.5 * dt, config_.gravity_m_s2, v, w);
        for (int d = 0; d < 3; ++d) x[3 * i + d] += dt * v[3 * i + d];
    }
}

void Solver::final_integrate()
{
    Particles& p = particles_;
    const auto n = static_cast<std::int64_t>(p.size());
    double* v = p.velocity_m_s.data();
    double* w = p.angular_velocity_rad_s.data();
#pragma omp parallel for if (particles_.size() >= config_.parallel_min_particles) num_threads(threads_) schedule(static)
    for (std::int64_t i = 0; i < n; ++i) half_kick(i, p, 0.5 * config_.dt_s, config_.gravity_m_s2, v, w);
}

void Solver::step(std::uint64_t n)
{
    if (dirty_) setup();
    const double half_skin2 = 0.25 * lists_.skin_m() * lists_.skin_m();
    for (std::uint64_t s = 0; s < n; ++s) {
        initial_integrate();
        const NeighborLists::Displacement d = lists_.max_displacement(particles_, threads_);
        if (!d.finite) fail("non-finite position (NaN or inf)");
        // Lists are rebuilt at skin/2, so more than 10 skins since the last rebuild means one step
        // moved a particle by over 9.5 skins: no physical DEM state does that.
        const double jump2 = 100.0 * lists_.skin_m() * lists_.skin_m();
        if (d.small_m2 > jump2 || d.large_m2 > jump2)
            fail("a particle moved " + fmt("%.3g", std::sqrt(std::max(d.small_m2, d.large_m2))) +
                 " m in one step (speed above " + fmt("%.3g", 9.5 * lists_.skin_m() / config_.dt_s) + " m/s)");
        if (d.small_m2 > half_skin2)
            lists_.rebuild(particles_, config_.walls, threads_);
        else if (d.large_m2 > half_skin2)
            lists_.rebuild_large(particles_);
        compute_forces(true);
        final_integrate();
        ++step_;
        time_s_ += config_.dt_s;
        if (step_ % static_cast<std::uint64_t>(config_.stability.check_interval_steps) == 0) check_stability();
        if (callback_ && step_ % callback_every_ == 0) {
            callback_(*this);
            if (dirty_) setup();
        }
    }
}

void Solver::compute_forces(bool update_history)
{
    pair_out_.resize(kOut * lists_.pair_j.size());
    large_out_.resize(kOut * lists_.large_j.size());
    switch (config_.rolling_model) {
        case RollingModel::None: compute_forces_t<RollingModel::None>(update_history); break;
        case RollingModel::Cdt: compute_forces_t<RollingModel::Cdt>(update_history); break;
        case RollingModel::Epsd2: compute_forces_t<RollingModel::Epsd2>(update_history); break;
    }
}

template <RollingModel kRolling>
void Solver::compute_forces_t(bool update_history)
{
    Particles& p = particles_;
    NeighborLists& L = lists_;
    const ContactTable& table = config_.contacts;
    const int width = L.history_width();
    const double dt = config_.dt_s;
    const double* x = p.position_m.data();
    const double* v = p.velocity_m_s.data();
    const double* w = p.angular_velocity_rad_s.data();
    const double* rad = p.radius_m.data();
    const double* mass = p.mass_kg.data();
    const TypeId* type = p.type.data();
    const auto n = static_cast<std::int64_t>(p.size());
    const auto ns = static_cast<std::int64_t>(L.small_count());

    // One pair -> its own slot of `out`; the history is updated in place.
    auto pair = [&](std::size_t i, std::size_t j, double* hist, double* out) {
        const double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1], d2 = x[3 * i + 2] - x[3 * j + 2];
        const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
        const double rsum = rad[i] + rad[j];
        if (r2 >= rsum * rsum) {  // not touching: LIGGGHTS resets the history
            for (int k = 0; k < width; ++k) hist[k] = 0.0;
            for (int k = 0; k < kOut; ++k) out[k] = 0.0;
            return;
        }
        const double r = std::sqrt(r2);
        const double inv_r = 1.0 / r;
        detail::ContactInput c;
        c.en[0] = d0 * inv_r;
        c.en[1] = d1 * inv_r;
        c.en[2] = d2 * inv_r;
        c.r = r;
        c.deltan = rsum - r;
        for (int k = 0; k < 3; ++k) c.vr[k] = v[3 * i + k] - v[3 * j + k];
        c.wi = w + 3 * i;
        c.wj = w + 3 * j;
        c.ri = rad[i];
        c.rj = rad[j];
        c.meff = mass[i] * mass[j] / (mass[i] + mass[j]);
        detail::ContactOutput o;
        detail::hertz_mindlin<kRolling, false>(table.params(type[i], type[j]), c, hist, dt, update_history, o);
        for (int k = 0; k < 3; ++k) {
            out[k] = o.f[k];
            out[3 + k] = o.ti[k];
            out[6 + k] = o.tj[k];
        }
    };

#pragma omp parallel if (particles_.size() >= config_.parallel_min_particles) num_threads(threads_)
    {
#pragma omp for schedule(dynamic, 256)
        for (std::int64_t i = 0; i < ns; ++i)
            for (std::uint32_t k = L.pair_offsets[static_cast<std::size_t>(i)]; k < L.pair_offsets[static_cast<std::size_t>(i) + 1]; ++k)
                pair(static_cast<std::size_t>(i), L.pair_j[k], L.pair_history.data() + static_cast<std::size_t>(width) * k,
                     pair_out_.data() + kOut * static_cast<std::size_t>(k));
        const auto n_large_pairs = static_cast<std::int64_t>(L.large_j.size());
#pragma omp for schedule(static)
        for (std::int64_t k = 0; k < n_large_pairs; ++k) {
            // Row of entry k: the slot l with large_offsets[l] <= k < large_offsets[l + 1].
            const auto it = std::upper_bound(L.large_offsets.begin(), L.large_offsets.end(), static_cast<std::uint32_t>(k));
            const std::size_t l = static_cast<std::size_t>(it - L.large_offsets.begin()) - 1;
            pair(L.small_count() + l, L.large_j[static_cast<std::size_t>(k)],
                 L.large_history.data() + static_cast<std::size_t>(width) * static_cast<std::size_t>(k),
                 large_out_.data() + kOut * static_cast<std::size_t>(k));
        }
        // Gather: each particle sums its slots in a fixed order, then its wall contacts.
        double* f = p.force_n.data();
        double* t = p.torque_n_m.data();
#pragma omp for schedule(static)
        for (std::int64_t ii = 0; ii < n; ++ii) {
            const auto i = static_cast<std::size_t>(ii);
            double fi[3] = {0.0, 0.0, 0.0}, ti[3] = {0.0, 0.0, 0.0};
            for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k) {
                const double* o = pair_out_.data() + kOut * static_cast<std::size_t>(k);
                for (int d = 0; d < 3; ++d) {
                    fi[d] += o[d];
                    ti[d] += o[3 + d];
                }
            }
            for (std::uint32_t q = L.rev_offsets[i]; q < L.rev_offsets[i + 1]; ++q) {
                const double* o = pair_out_.data() + kOut * static_cast<std::size_t>(L.rev_pair[q]);
                for (int d = 0; d < 3; ++d) {
                    fi[d] -= o[d];
                    ti[d] += o[6 + d];
                }
            }
            for (std::uint32_t k = L.wall_offsets[i]; k < L.wall_offsets[i + 1]; ++k) {
                const Wall& wall = config_.walls[L.wall_index[k]];
                double* hist = L.wall_history.data() + static_cast<std::size_t>(width) * k;
                detail::ContactInput c;
                const double dist = wall.distance(x + 3 * i, c.en);
                const double deltan = rad[i] - dist;
                if (!(deltan > 0.0)) {
                    for (int q = 0; q < width; ++q) hist[q] = 0.0;
                    continue;
                }
                c.r = dist;
                c.deltan = deltan;
                for (int d = 0; d < 3; ++d) c.vr[d] = v[3 * i + d];
                c.wi = w + 3 * i;
                c.wj = nullptr;
                c.ri = rad[i];
                c.rj = 0.0;
                c.meff = mass[i];
                detail::ContactOutput o;
                detail::hertz_mindlin<kRolling, true>(table.params(type[i], wall.type), c, hist, dt, update_history, o);
                for (int d = 0; d < 3; ++d) {
                    fi[d] += o.f[d];
                    ti[d] += o.ti[d];
                }
            }
            for (int d = 0; d < 3; ++d) {
                f[3 * i + d] = fi[d];
                t[3 * i + d] = ti[d];
            }
        }
    }
    // Large particles' contacts, in list order (few hundred: sequential keeps the sum order fixed).
    double* f = p.force_n.data();
    double* t = p.torque_n_m.data();
    for (std::size_t l = 0; l < L.large_count(); ++l) {
        const std::size_t b = L.small_count() + l;
        for (std::uint32_t k = L.large_offsets[l]; k < L.large_offsets[l + 1]; ++k) {
            const double* o = large_out_.data() + kOut * static_cast<std::size_t>(k);
            const std::size_t j = L.large_j[k];
            for (int d = 0; d < 3; ++d) {
                f[3 * b + d] += o[d];
                t[3 * b + d] += o[3 + d];
                f[3 * j + d] -= o[d];
                t[3 * j + d] += o[6 + d];
            }
        }
    }
}

Solver::Measure Solver::measure() const
{
    const Particles& p = particles_;
    const NeighborLists& L = lists_;
    const ContactTable& table = config_.contacts;
    const int width = L.history_width();
    const bool epsd2 = config_.rolling_model == RollingModel::Epsd2;
    const std::size_t n = p.size();
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    row_energy_.assign(n, 0.0);
    row_ratio_.assign(n, 0.0);
    // Per pair: elastic energy and overlap / smaller radius.
    auto pair = [&](std::size_t i, std::size_t j, const double* hist, double& e, double& ratio) {
        const double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1], d2 = x[3 * i + 2] - x[3 * j + 2];
        const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
        const double rsum = rad[i] + rad[j];
        if (r2 >= rsum * rsum) return;
        const double deltan = rsum - std::sqrt(r2);
        e += detail::contact_elastic_energy<false>(table.params(p.type[i], p.type[j]), rad[i], rad[j], deltan, hist,
                                                   epsd2);
        ratio = std::max(ratio, deltan / std::min(rad[i], rad[j]));
    };
    const auto ni = static_cast<std::int64_t>(n);
#pragma omp parallel for if (particles_.size() >= config_.parallel_min_particles) num_threads(threads_) schedule(static)
    for (std::int64_t ii = 0; ii < ni; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        double e = 0.0, ratio = 0.0;
        for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k)
            pair(i, L.pair_j[k], L.pair_history.data() + static_cast<std::size_t>(width) * k, e, ratio);
        for (std::uint32_t k = L.wall_offsets[i]; k < L.wall_offsets[i + 1]; ++k) {
            double en[3];
            const Wall& wall = config_.walls[L.wall_index[k]];
            const double deltan = rad[i] - wall.distance(x + 3 * i, en);
            if (!(deltan > 0.0)) continue;
            e += detail::contact_elastic_energy<true>(table.params(p.type[i], wall.type), rad[i], 0.0, deltan,
                                                      L.wall_history.data() + static_cast<std::size_t>(width) * k, epsd2);
            ratio = std::max(ratio, deltan / rad[i]);
        }
        row_energy_[i] = e;
        row_ratio_[i] = ratio;
    }
    for (std::size_t l = 0; l < L.large_count(); ++l)
        for (std::uint32_t k = L.large_offsets[l]; k < L.large_offsets[l + 1]; ++k)
            pair(L.small_count() + l, L.large_j[k], L.large_history.data() + static_cast<std::size_t>(width) * k,
                 row_energy_[L.small_count() + l], row_ratio_[L.small_count() + l]);
    Measure m;
    m.energy.elastic_j = block_sum(row_energy_, n);
    m.energy.kinetic_j = p.kinetic_energy_j();
    for (std::size_t i = 0; i < n; ++i) row_energy_[i] = -p.mass_kg[i] * config_.gravity_m_s2.dot(p.position_m.col(static_cast<Eigen::Index>(i)));
    m.energy.potential_j = block_sum(row_energy_, n);
    // Worst overlap, located only when asked for (sequential scan of the per-row maxima).
    std::size_t worst = 0;
    for (std::size_t i = 0; i < n; ++i)
        if (row_ratio_[i] > row_ratio_[worst]) worst = i;
    if (n > 0) {
        m.max_overlap_fraction = row_ratio_[worst];
        m.id_a = p.id[worst];
        m.id_b = kWallId;
        double best = -1.0;
        auto consider = [&](std::size_t j) {
            const double deltan = rad[worst] + rad[j] - (p.position_m.col(static_cast<Eigen::Index>(worst)) -
                                                         p.position_m.col(static_cast<Eigen::Index>(j))).norm();
            const double ratio = deltan / std::min(rad[worst], rad[j]);
            if (ratio > best) {
                best = ratio;
                m.id_b = p.id[j];
            }
        };
        for (std::uint32_t k = L.pair_offsets[worst]; k < L.pair_offsets[worst + 1]; ++k) consider(L.pair_j[k]);
        if (worst >= L.small_count())
            for (std::uint32_t k = L.large_offsets[worst - L.small_count()]; k < L.large_offsets[worst - L.small_count() + 1]; ++k)
                consider(L.large_j[k]);
        if (best < m.max_overlap_fraction * (1.0 - 1e-12)) m.id_b = kWallId;
    }
    return m;
}

Energy Solver::energy() const
{
    return measure().energy;
}

void Solver::check_stability()
{
    const Measure m = measure();
    max_overlap_seen_ = std::max(max_overlap_seen_, m.max_overlap_fraction);
    const double total = m.energy.total_j();
    if (!std::isfinite(total) || !std::isfinite(m.max_overlap_fraction)) fail("non-finite state (NaN or inf)");
    if (m.max_overlap_fraction > config_.stability.max_overlap_fraction) {
        const std::string other = m.id_b == kWallId ? "a wall" : "particle " + std::to_string(m.id_b);
        fail("overlap of " + fmt("%.3g", m.max_overlap_fraction) + " of the smaller radius between particle " +
             std::to_string(m.id_a) + " and " + other + " (limit " +
             fmt("%.3g", config_.stability.max_overlap_fraction) + ")");
    }
    const double internal = m.energy.kinetic_j + m.energy.elastic_j;
    if (!have_reference_ || total < energy_min_j_) {
        have_reference_ = true;
        energy_min_j_ = total;
        energy_scale_j_ = internal;
    } else {
        const double allowance = config_.stability.energy_growth_fraction * energy_scale_j_ +
                                 config_.stability.energy_floor_j * static_cast<double>(particles_.size());
        if (total - energy_min_j_ > allowance)
            fail("mechanical energy grew by " + fmt("%.3g", total - energy_min_j_) + " J without a source (from " +
                 fmt("%.6g", energy_min_j_) + " J; kinetic + elastic was " + fmt("%.3g", energy_scale_j_) + " J)");
    }
    double vmax2 = 0.0;
    for (Eigen::Index i = 0; i < particles_.velocity_m_s.cols(); ++i)
        vmax2 = std::max(vmax2, particles_.velocity_m_s.col(i).squaredNorm());
    last_max_speed_m_s_ = std::sqrt(vmax2);
}

void Solver::fail(const std::string& cause) const
{
    const double dt = config_.dt_s;
    const double tr = min_rayleigh_s_;
    std::string msg = "numerical blow-up at step " + std::to_string(step_) + " (t = " + fmt("%.6g", time_s_) +
                      " s): " + cause + ". dt = " + fmt("%.3g", dt) + " s";
    if (tr > 0.0) {
        msg += " = " + fmt("%.3g", dt / tr) + " T_R (smallest Rayleigh time " + fmt("%.3g", tr) + " s, " +
               min_rayleigh_pair_ + ")";
        const double stable = dt > 0.2 * tr ? 0.2 * tr : 0.5 * dt;
        msg += "; a stable dt would be <= " + fmt("%.3g", stable) + " s (" + fmt("%.3g", stable / tr) + " T_R)";
    }
    throw NumericalError(msg);
}

Report Solver::time_scales_report() const
{
    Report r;
    r.add("dt_s", config_.dt_s);
    r.add("min_rayleigh_time_s", min_rayleigh_s_);
    r.add("dt_over_rayleigh", min_rayleigh_s_ > 0.0 ? config_.dt_s / min_rayleigh_s_ : 0.0);
    for (const PairTimeScales& s : time_scales_) {
        Report& c = r.child(s.pair);
        c.add("rayleigh_time_s", s.rayleigh_time_s);
        c.add("hertz_time_s", s.hertz_time_s);
        c.add("reference_speed_m_s", s.reference_speed_m_s);
    }
    return r;
}

SolverStats Solver::stats() const
{
    return {step_, lists_.stats().full_rebuilds, lists_.stats().large_rebuilds, max_overlap_seen_};
}

std::size_t Solver::memory_bytes() const
{
    const Particles& p = particles_;
    const std::size_t n = p.size();
    const std::size_t particle_bytes = n * (15 * sizeof(double) + 4 * sizeof(double) + sizeof(TypeId) + sizeof(std::uint32_t));
    return particle_bytes + lists_.memory_bytes() + (pair_out_.capacity() + large_out_.capacity()) * sizeof(double) +
           (row_energy_.capacity() + row_ratio_.capacity()) * sizeof(double);
}

}  // namespace cratersim::sim
