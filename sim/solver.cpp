// SPDX-License-Identifier: MIT
// Time stepping, force evaluation (row ranges; touching pairs batched for the vectorised law,
// sim/detail/contact_batch.h), stability monitor.
#include "sim/solver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <type_traits>

#include <omp.h>

#include "core/check.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/material.h"
#include "sim/detail/contact_batch.h"
#include "sim/detail/contact_law.h"
#include "sim/detail/force_schedule.h"

namespace cratersim::sim {

using detail::PairLive;

namespace {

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

Solver::Solver(SolverConfig config, Particles particles)
    : config_(std::move(config)), particles_(std::move(particles)), sched_(std::make_unique<detail::ForceSchedule>())
{
    const ContactTable& t = config_.contacts;
    // The configuration is made by code from a validated scene: what is wrong here is a bug.
    CRATERSIM_CHECK(config_.dt_s > 0.0, "solver: dt must be positive");
    CRATERSIM_CHECK(t.type_count() > 0, "solver: the contact table is empty");
    CRATERSIM_CHECK(config_.stability.check_interval_steps >= 1, "solver: check interval must be >= 1");
    CRATERSIM_CHECK(config_.walls.size() <= static_cast<std::size_t>(detail::WallBatch::kCapacity),
                    "solver: at most " + std::to_string(detail::WallBatch::kCapacity) + " walls (got " +
                        std::to_string(config_.walls.size()) + ")");
    if (config_.sleep.enabled) {
        const SleepSettings& z = config_.sleep;
        CRATERSIM_CHECK(z.speed_m_s > 0.0 && z.wake_force_fraction > 0.0 && z.hold_s >= 0.0 &&
                            z.wake_speed_m_s >= 0.0 && z.wake_shell_m >= 0.0 && z.halo_m >= 0.0 && z.drift_m >= 0.0 &&
                            z.check_interval_steps >= 0,
                        "solver: sleeping needs a positive speed and wake force, and non-negative hold, drift, "
                        "wake speed, shell and halo");
        sleep_hold_steps_ = static_cast<std::uint32_t>(std::min(4.0e9, std::ceil(z.hold_s / config_.dt_s - 1e-9)));
        sleep_check_every_ = z.check_interval_steps > 0 ? static_cast<std::uint64_t>(z.check_interval_steps)
                                                        : std::max<std::uint64_t>(1, sleep_hold_steps_ / 8);
        sleep_speed2_ = z.speed_m_s * z.speed_m_s;
        sleep_drift2_ = z.drift_m * z.drift_m;
        wake_speed_m_s_ = z.wake_speed_m_s > 0.0 ? z.wake_speed_m_s : z.speed_m_s;
        // Memory of the wake impulse: a lasting force change of wake_force_fraction m g reaches
        // the wake impulse m v_wake (g: 9.81 m/s^2 where there is no gravity).
        const double g = config_.gravity_m_s2.norm() > 0.0 ? config_.gravity_m_s2.norm() : 9.81;
        wake_memory_s_ = wake_speed_m_s_ / (z.wake_force_fraction * g);
        wake_decay_ = std::exp(-config_.dt_s / wake_memory_s_);
    }
    threads_ = config_.threads > 0 ? config_.threads : omp_get_max_threads();
    sched_->distance_pass = config_.scalar_distance_pass ? &detail::distance_pass_scalar : detail::distance_pass();
    const std::size_t n = particles_.size();
    // Types present, and a check that every pair that can meet has coefficients.
    std::vector<char> present(t.type_count(), 0);
    std::vector<double> r_min(t.type_count(), HUGE_VAL), r_sum(t.type_count(), 0.0), m_sum(t.type_count(), 0.0);
    std::vector<std::size_t> count(t.type_count(), 0);
    for (std::size_t i = 0; i < n; ++i) {
        const TypeId ty = particles_.type[i];
        CRATERSIM_CHECK(ty < t.type_count(), "solver: particle type " + std::to_string(ty) + " not in the table");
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
        CRATERSIM_CHECK(t.params(a, b).defined, "solver: no contact coefficients for " + t.name(a) + "-" + t.name(b));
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
        CRATERSIM_CHECK(w.type < t.type_count(), "solver: wall type not in the table");
        for (TypeId a = 0; a < t.type_count(); ++a)
            if (present[a] && std::none_of(time_scales_.begin(), time_scales_.end(), [&](const PairTimeScales& s) {
                    return s.pair == t.name(a) + "-" + t.name(w.type);
                }))
                add_scales(a, w.type, true);
    }
    for (const PairTimeScales& s : time_scales_)
        log_info("sim: " + s.pair + ": Rayleigh time " + fmt("%.3e", s.rayleigh_time_s) + " s, Hertz contact time " +
                 fmt("%.3e", s.hertz_time_s) + " s at " + fmt("%.3g", s.reference_speed_m_s) +
                 " m/s; dt/T_R = " + fmt("%.3f", config_.dt_s / s.rayleigh_time_s));
    if (n > 0 && !std::isfinite(min_rayleigh_s_)) min_rayleigh_s_ = 0.0;
    setup();
}

Solver::Solver(Solver&&) noexcept = default;
Solver::~Solver() = default;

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

double Solver::skin_moved2(const NeighborLists::Displacement& d)
{
    // The isolated grains count: they are ordinary grains again once they come near the others, and
    // a skin set without them then had to grow over several rebuilds (and measured slower: the
    // fig3e checkpoint of sim/README.md, "Isolated grains").
    return std::max(d.small_m2, d.isolated_m * d.isolated_m);
}

bool Solver::isolated_grains() const
{
    static const bool off = [] {
        const char* e = std::getenv("CRATERSIM_ISOLATED_GRAINS");
        return e != nullptr && std::strcmp(e, "off") == 0;
    }();
    return config_.isolated_grains && !off;
}

void Solver::setup()
{
    have_reference_ = false;  // the energy reference restarts (no shift across a modification)
    if (!sleeping()) std::fill(particles_.asleep.begin(), particles_.asleep.end(), std::uint8_t{0});  // nothing sleeps
    double r_min = HUGE_VAL;
    for (double r : particles_.radius_m) r_min = std::min(r_min, r);
    NeighborSettings ns;
    ns.skin_m = config_.skin_m > 0.0 ? config_.skin_m : (particles_.size() > 0 ? 0.2 * r_min : 1e-3);
    // The adaptive skin's range (sim/README.md, "Thread scaling": the adaptive skin): from the
    // fixed skin up to 5x it.
    ns.skin_min_m = ns.skin_m;
    ns.skin_max_m = !config_.adaptive_skin     ? ns.skin_m
                    : config_.skin_max_m > 0.0 ? std::max(ns.skin_m, config_.skin_max_m)
                                               : 5.0 * ns.skin_m;
    ns.large_radius_factor = config_.large_radius_factor;
    ns.parallel_min_particles = config_.parallel_min_particles;
    ns.isolated_grains = isolated_grains();
    if (sleeping()) {
        // Halo width: by default one diameter of the largest grain (the small particles').
        std::vector<double> radii = particles_.radius_m;
        double r_max_small = 0.0;
        if (!radii.empty()) {
            std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2), radii.end());
            const double median = radii[radii.size() / 2];
            for (double r : particles_.radius_m)
                if (r <= config_.large_radius_factor * median) r_max_small = std::max(r_max_small, r);
        }
        ns.sleeping = true;
        ns.halo_m = config_.sleep.halo_m > 0.0 ? config_.sleep.halo_m : 2.0 * r_max_small;
        ns.large_halo_m = ns.halo_m;
        large_halo_m_ = ns.large_halo_m;
        lists_.rescan();  // particles may have been modified in any way: states re-derived
    }
    // Keep the lists (and so the contact history) when only values changed; re-initialise when
    // particles were added or removed.
    if (lists_.pair_offsets.size() != particles_.size() + 1 || lists_initialized_for_ != particles_.size())
        lists_.init(particles_, ns, config_.walls.size(), history_width(config_.contacts.model()));
    if (lists_initialized_for_ != particles_.size()) uniform_type_known_ = false;
    lists_initialized_for_ = particles_.size();
    rebuild_lists();
    compute_forces(false);
    have_reference_ = false;
    dirty_ = false;
}

namespace {

/// One half kick of nve/sphere: v += dt/2 (f/m + g), omega += dt/2 torque/I.
struct HalfKick {
    double dtf;  ///< dt / 2
    double dg[3];  ///< dt/2 g
    const double* inv_mass;
    const double* inv_inertia;
    const double* f;
    const double* t;
    double* v;
    double* w;

    HalfKick(Particles& p, double dt, const Eigen::Vector3d& g)
        : dtf(0.5 * dt),
          dg{dtf * g[0], dtf * g[1], dtf * g[2]},
          inv_mass(p.inv_mass_1_kg.data()),
          inv_inertia(p.inv_inertia_1_kg_m2.data()),
          f(p.force_n.data()),
          t(p.torque_n_m.data()),
          v(p.velocity_m_s.data()),
          w(p.angular_velocity_rad_s.data())
    {
    }
    void operator()(std::size_t i) const { (*this)(i, f + 3 * i, t + 3 * i); }
    /// The same, with particle i's force and torque given (values equal to f, t of i).
    void operator()(std::size_t i, const double* fi, const double* ti) const
    {
        const double im = dtf * inv_mass[i];
        const double ii = dtf * inv_inertia[i];
        const bool mobile = inv_mass[i] > 0.0;  // a fixed particle feels no gravity
        for (int d = 0; d < 3; ++d) {
            v[3 * i + d] += im * fi[d] + (mobile ? dg[d] : 0.0);
            w[3 * i + d] += ii * ti[d];
        }
    }
};

/// A particle's quiet-step count after its drift: speed and |omega| R below the sleep speed (after
/// the first half kick) and, with a drift limit, the position within it of where the quiet steps
/// began (re-anchored at every step that is not quiet).
struct QuietCount {
    const double* x;
    const double* v;
    const double* w;
    const double* rad;
    double* anchor;
    std::uint32_t* quiet;
    double s2, drift2;  ///< sleep speed and drift limit, squared

    QuietCount(Particles& p, double sleep_speed2, double drift_limit2)
        : x(p.position_m.data()),
          v(p.velocity_m_s.data()),
          w(p.angular_velocity_rad_s.data()),
          rad(p.radius_m.data()),
          anchor(p.quiet_anchor_m.data()),
          quiet(p.quiet_steps.data()),
          s2(sleep_speed2),
          drift2(drift_limit2)
    {
    }
    void operator()(std::size_t i) const
    {
        const double v2 = v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2];
        const double w2 =
            (w[3 * i] * w[3 * i] + w[3 * i + 1] * w[3 * i + 1] + w[3 * i + 2] * w[3 * i + 2]) * rad[i] * rad[i];
        bool q = v2 < s2 && w2 < s2;
        if (drift2 > 0.0) {
            const double a0 = x[3 * i] - anchor[3 * i], a1 = x[3 * i + 1] - anchor[3 * i + 1],
                         a2 = x[3 * i + 2] - anchor[3 * i + 2];
            q = q && a0 * a0 + a1 * a1 + a2 * a2 < drift2;
            if (!q)
                for (int d = 0; d < 3; ++d) anchor[3 * i + d] = x[3 * i + d];
        }
        quiet[i] = q ? (quiet[i] < UINT32_MAX ? quiet[i] + 1 : quiet[i]) : 0;
    }
};

}  // namespace

void Solver::rebuild_lists()
{
    // With sleeping, a rebuild moves grains into and out of the lists, so the energy the monitor
    // sums (listed contacts, active particles) changes without any physics: its reference is
    // shifted by that change, measured on both sides of the rebuild at the same state.
    const bool shift = sleeping() && have_reference_;
    const double before = shift ? measure().energy.total_j() : 0.0;
    lists_.rebuild(particles_, config_.walls, threads_);
    partition_rows();
    sleepers_since_rebuild_ = 0;
    last_rebuild_step_ = step_;
    need_rebuild_ = false;
    const std::size_t ns = lists_.small_count();
    large_full_ref_ = particles_.position_m.rightCols(static_cast<Eigen::Index>(particles_.size() - ns));
    if (sleeping()) {
        // Sleepers that joined the active block bring the force of their last evaluation; the
        // force pass sums into the active block's forces (zeroed by the drift pass before it), so
        // every listed sleeper starts from zero (it is held: its force is not used until then).
        for (std::size_t i = 0; i < lists_.active_count(); ++i)
            if (particles_.asleep[i]) {
                particles_.force_n.col(static_cast<Eigen::Index>(i)).setZero();
                particles_.torque_n_m.col(static_cast<Eigen::Index>(i)).setZero();
            }
        if (shift) energy_min_j_ += measure().energy.total_j() - before;
    }
}

void Solver::partition_rows()
{
    const NeighborLists& L = lists_;
    const std::size_t ns = L.active_count();  // rows: the active block (every small particle without sleeping)
    // A team only where there is work for it: a bed asleep but for a few grains stepped on two
    // threads spent most of its time in the team's barriers (a 3 000-grain tiled bed, its wall stage
    // stepping one grain awake: 53.5 s on two threads, 15 s on one; now 8.5 s). The results do not
    // depend on it.
    parallel_ = threads_ > 1 && ns + L.large_count() >= config_.parallel_min_particles;
    // Ranges of about equal work (a pair counts as much as two particles' integration), one per
    // thread, each thread always on its own range in the drift and force passes (sim/README.md,
    // "Thread scaling"): ranges handed out dynamically, 8 per thread, moved every particle's data
    // between the cores at every step and made 10 % of the pairs cross pairs; 2 threads ran at
    // 1.1x one thread on the 100k-grain bed, now 2.0x. The results do not depend on the number of
    // ranges.
    const std::size_t ranges = parallel() ? detail::kRangesPerThread * static_cast<std::size_t>(threads_) : 1;
    const auto cost = [&](std::size_t i) {
        return static_cast<double>(L.pair_offsets[i]) + 0.5 * static_cast<double>(i);
    };
    sched_->row_begin.assign(ranges + 1, ns);
    sched_->row_begin[0] = 0;
    for (std::size_t r = 1; r < ranges; ++r) {
        const double target = cost(ns) * static_cast<double>(r) / static_cast<double>(ranges);
        std::size_t lo = sched_->row_begin[r - 1], hi = ns;  // first row with cost >= target
        while (lo < hi) {
            const std::size_t mid = lo + (hi - lo) / 2;
            if (cost(mid) < target) lo = mid + 1;
            else hi = mid;
        }
        sched_->row_begin[r] = lo;
    }
    // Cross pairs: second body in a later range. Listed in pair order; each range's incoming ones
    // in pair order too (so that every particle sums its contacts in pair order, whatever the split).
    // Pairs into sleepers outside the active block (from the halo's rows) are cross pairs too, that
    // no range takes in: a sleeper there is not summed.
    sched_->cross.clear();
    sched_->cross_in_offsets.assign(ranges + 1, 0);
    if (ranges > 1 || ns < L.small_count()) {
        for (std::size_t r = 0; r < ranges; ++r)
            for (std::size_t i = sched_->row_begin[r]; i < sched_->row_begin[r + 1]; ++i)
                for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k)
                    if (L.pair_j[k] >= sched_->row_begin[r + 1]) {
                        sched_->cross.push_back({static_cast<std::uint32_t>(i), k});
                        if (L.pair_j[k] >= ns) continue;
                        const auto to =
                            std::upper_bound(sched_->row_begin.begin(), sched_->row_begin.end(), L.pair_j[k]) -
                            sched_->row_begin.begin() - 1;
                        ++sched_->cross_in_offsets[static_cast<std::size_t>(to) + 1];
                    }
        for (std::size_t r = 0; r < ranges; ++r) sched_->cross_in_offsets[r + 1] += sched_->cross_in_offsets[r];
        sched_->cross_in.resize(sched_->cross_in_offsets[ranges]);
        std::vector<std::uint32_t>& next = sched_->cross_fill;
        next.assign(sched_->cross_in_offsets.begin(), sched_->cross_in_offsets.end() - 1);
        for (std::size_t c = 0; c < sched_->cross.size(); ++c) {
            const ParticleIndex j = L.pair_j[sched_->cross[c].k];
            if (j >= ns) continue;
            const auto to =
                std::upper_bound(sched_->row_begin.begin(), sched_->row_begin.end(), j) - sched_->row_begin.begin() - 1;
            sched_->cross_in[next[static_cast<std::size_t>(to)]++] = static_cast<std::uint32_t>(c);
        }
    } else {
        sched_->cross_in.clear();
    }
    sched_->cross_out.resize(detail::kSlot * sched_->cross.size());
    // Every small particle of the same type (with sleeping: the whole store's small particles, once;
    // types never change).
    if (!sleeping() || !uniform_type_known_) {
        const std::size_t all = L.small_count();
        uniform_small_type_ =
            std::all_of(particles_.type.begin(), particles_.type.begin() + static_cast<std::ptrdiff_t>(all),
                        [&](TypeId t) { return t == *particles_.type.begin(); });
        uniform_type_known_ = sleeping();
    }
    // Pairs whose history may be non-zero (0 guarantees it is zero, so the force pass skips the
    // reset of a pair that stays apart). Derived from the history itself: nothing to save.
    const auto width = static_cast<std::size_t>(L.history_width());
    sched_->pair_live.resize(L.pair_j.size());
    sched_->pair_row.resize(L.pair_j.size());
    CRATERSIM_CHECK(L.pair_offsets[ns] == L.pair_j.size(), "solver: pairs outside the active block's rows");
    const auto rows = static_cast<std::int64_t>(ns);
#pragma omp parallel for if (parallel()) num_threads(threads_) schedule(static)
    for (std::int64_t ii = 0; ii < rows; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k) {
            sched_->pair_row[k] = static_cast<std::uint32_t>(i);
            const PairHistory* h = L.pair_history.data() + width * k;
            sched_->pair_live[k] =
                std::any_of(h, h + width, [](PairHistory v) { return v != 0; }) ? PairLive::Maybe : PairLive::Zero;
        }
    }
    halo_.clear();
    if (sleeping()) {
        // Pairs of two sleepers are frozen: left out of the force pass, summed once per sleeper.
        const std::uint8_t* asleep = particles_.asleep.data();
        for (std::size_t i = 0; i < ns; ++i)
            if (asleep[i]) halo_.push_back(static_cast<std::uint32_t>(i));
        // Each sleeper's row marks its own pairs, then each sum reads its row's and its reverse
        // pairs' marks (all set by then) and writes its own six values: any split, the same sums.
        const auto halo = static_cast<std::int64_t>(halo_.size());
#pragma omp parallel for if (parallel()) num_threads(threads_) schedule(static)
        for (std::int64_t q = 0; q < halo; ++q) {
            const std::size_t i = halo_[static_cast<std::size_t>(q)];
            for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k)
                if (asleep[L.pair_j[k]]) sched_->pair_live[k] = PairLive::Frozen;
        }
        frozen_ft_.assign(6 * ns, 0.0);
        frozen_sums(halo_);
    }
}

void Solver::drift_begin()
{
    CRATERSIM_CHECK(sched_->row_begin.back() == lists_.active_count(), "solver: ranges do not cover the active block");
    const auto team = static_cast<std::size_t>(std::max(threads_, 1));
    drift_by_thread_.assign(team, DriftRows{});
}

void Solver::drift_rows()
{
    Particles& p = particles_;
    const double dt = config_.dt_s;
    double* x = p.position_m.data();
    const double* v = p.velocity_m_s.data();
    const double* ref = lists_.reference_positions();
    const HalfKick kick(p, dt, config_.gravity_m_s2);
    double* f = p.force_n.data();
    double* t = p.torque_n_m.data();
    const std::uint8_t* asleep = p.asleep.data();
    const bool sleep = sleeping();
    const QuietCount count_quiet(p, sleep_speed2_, sleep_drift2_);
    // Kick, drift, and the displacement since the last rebuild, in one pass over the active block
    // (every small particle without sleeping; a sleeper is held: no kick, no drift). A small
    // particle's force and torque, used for the last time by the kick, are zeroed here for the
    // force pass that follows (it adds every contact to them): one pass over them fewer. Each
    // thread drifts the rows of its own force-pass range (both loops are static: thread r, range
    // r), so that a particle's data stays in the cache of the core that works on it.
    // Run by every thread of the enclosing team (orphaned worksharing); each keeps its largest
    // displacement apart (drift_large takes the largest: the same for any split).
    // An isolated grain (clearance > 0) keeps its displacement and clearance left apart.
    const std::vector<std::size_t>& row_begin = sched_->row_begin;
    const auto n_ranges = static_cast<std::int64_t>(row_begin.size() - 1);
    // Two builds of the loop: without isolated grains (the bed at rest) it reads no clearance.
    const float* clearance = lists_.clearance().data();
    double small = 0.0, isolated_max = 0.0, isolated_slack = HUGE_VAL;
    std::uint8_t bad = 0;
    const auto rows = [&](auto with_isolated) {
#pragma omp for schedule(static) nowait
        for (std::int64_t r = 0; r < n_ranges; ++r)
            for (std::size_t i = row_begin[static_cast<std::size_t>(r)]; i < row_begin[static_cast<std::size_t>(r) + 1];
                 ++i) {
                if (asleep[i]) {
                    for (int d = 0; d < 3; ++d) f[3 * i + d] = t[3 * i + d] = 0.0;
                    continue;
                }
                kick(i);
                for (int d = 0; d < 3; ++d) x[3 * i + d] += dt * v[3 * i + d];
                for (int d = 0; d < 3; ++d) f[3 * i + d] = t[3 * i + d] = 0.0;
                if (sleep) count_quiet(i);
                const double d0 = x[3 * i] - ref[3 * i], d1 = x[3 * i + 1] - ref[3 * i + 1],
                             d2 = x[3 * i + 2] - ref[3 * i + 2];
                const double d2sum = d0 * d0 + d1 * d1 + d2 * d2;
                if (!std::isfinite(d2sum)) bad = 1;
                if constexpr (decltype(with_isolated)::value) {
                    if (clearance[i] > 0.0f) [[unlikely]] {
                        const double moved = std::sqrt(d2sum);
                        isolated_max = std::max(isolated_max, moved);
                        isolated_slack = std::min(isolated_slack, static_cast<double>(clearance[i]) - moved);
                        continue;
                    }
                }
                small = std::max(small, d2sum);
            }
    };
    if (lists_.isolated_count() > 0) rows(std::true_type{});
    else rows(std::false_type{});
    const auto me = static_cast<std::size_t>(omp_get_thread_num());
    drift_by_thread_[me] = DriftRows{small, isolated_max, isolated_slack, bad != 0};
    // Every row drifted and every maximum written before any thread goes on.
#pragma omp barrier
}

NeighborLists::Displacement Solver::drift_large()
{
    Particles& p = particles_;
    const double dt = config_.dt_s;
    double* x = p.position_m.data();
    const double* v = p.velocity_m_s.data();
    const double* ref = lists_.reference_positions();
    const HalfKick kick(p, dt, config_.gravity_m_s2);
    const bool sleep = sleeping();
    const QuietCount count_quiet(p, sleep_speed2_, sleep_drift2_);
    NeighborLists::Displacement d{0.0, 0.0, true};
    for (const DriftRows& t : drift_by_thread_) {
        d.small_m2 = std::max(d.small_m2, t.small_m2);
        d.isolated_m = std::max(d.isolated_m, t.isolated_m);
        d.isolated_slack_m = std::min(d.isolated_slack_m, t.isolated_slack_m);
        if (t.bad) d.finite = false;
    }
    const std::size_t ns = lists_.small_count();
    for (std::size_t i = lists_.small_count(); i < p.size(); ++i) {
        kick(i);
        for (int k = 0; k < 3; ++k) x[3 * i + k] += dt * v[3 * i + k];
        if (sleep) count_quiet(i);
        double d2sum = 0.0;
        for (int k = 0; k < 3; ++k) d2sum += (x[3 * i + k] - ref[3 * i + k]) * (x[3 * i + k] - ref[3 * i + k]);
        if (!std::isfinite(d2sum)) d.finite = false;
        d.large_m2 = std::max(d.large_m2, d2sum);
        d.large_full_m2 = std::max(d.large_full_m2, (p.position_m.col(static_cast<Eigen::Index>(i)) -
                                                     large_full_ref_.col(static_cast<Eigen::Index>(i - ns)))
                                                        .squaredNorm());
    }
    return d;
}

Solver::ListAction Solver::list_action(const NeighborLists::Displacement& d, double skin) const
{
    const double half_skin2 = 0.25 * skin * skin;
    // Lists are rebuilt at skin/2, so more than 10 skins since the last rebuild means one step
    // moved a particle by over 9.5 skins: no physical DEM state does that.
    // An isolated grain's bound is its clearance (sim/README.md, "Isolated grains"): the lists miss
    // no contact while its displacement plus the largest of any body, itself included, stays below it.
    const double jump2 = 100.0 * skin * skin;
    if (!d.finite || d.small_m2 > jump2 || d.large_m2 > jump2 || d.isolated_slack_m < -10.0 * skin)
        return ListAction::Fail;
    const double moved_most = std::max({std::sqrt(d.small_m2), d.isolated_m, std::sqrt(d.large_full_m2)});
    if (d.small_m2 > half_skin2 || d.isolated_slack_m <= moved_most || (d.large_m2 > half_skin2 && large_left_halo(d)))
        return ListAction::Full;
    // The grains have slowed: a smaller skin lists fewer pairs (a rebuild now and then, at least
    // halving the skin each time, until it is back at its smallest).
    const NeighborSettings& ls = lists_.settings();
    const std::uint64_t moves = step_ - last_rebuild_step_;
    if (ls.skin_max_m > ls.skin_min_m && moves >= 2 * static_cast<std::uint64_t>(kSkinTargetSteps) &&
        adapted_skin(skin_moved2(d), moves) < 0.5 * skin)
        return ListAction::Shrink;
    return d.large_m2 > half_skin2 ? ListAction::Large : ListAction::None;
}

void Solver::step(std::uint64_t n)
{
    if (dirty_) setup();
    const std::function<void()> wake_scan_fn = [this] { wake_scan(); };  // fits in place: no allocation
    for (std::uint64_t s = 0; s < n; ++s) {
        const double skin = lists_.skin_m();
        const bool wake = sleeping() && config_.sleep.wake;
        const std::function<void()>* scan = wake ? &wake_scan_fn : nullptr;
        // The usual step: drift, force pass and wake scan on one team (one fork-join: with the
        // passive wait each costs kernel wake-ups). A step whose lists need work between the drift
        // and the forces (list_action), or that fails, goes on here, from the drift.
        NeighborLists::Displacement d;
        if (const ListAction action = step_on_one_team(skin, d, scan); action != ListAction::None) {
            const NeighborSettings& ls = lists_.settings();
            const bool adaptive = ls.skin_max_m > ls.skin_min_m;
            switch (action) {
                case ListAction::Fail:
                    if (!d.finite) fail("non-finite position (NaN or inf)");
                    fail("a particle moved " +
                         fmt("%.3g", std::max(std::sqrt(std::max(d.small_m2, d.large_m2)), d.isolated_m)) +
                         " m in one step (speed above " + fmt("%.3g", 9.5 * skin / config_.dt_s) + " m/s)");
                case ListAction::Full:
                case ListAction::Shrink:
                    if (adaptive) lists_.set_skin(adapted_skin(skin_moved2(d), step_ - last_rebuild_step_));
                    rebuild_lists();
                    break;
                case ListAction::Large: lists_.rebuild_large(particles_); break;
                case ListAction::None: break;
            }
            // And the second half kick; with sleeping grains, the wake pass's scans on its team.
            if (wake) wake_begin();
            compute_forces(true, scan);
        }
        ++step_;
        time_s_ += config_.dt_s;
        if (sleeping()) {
            if (wake) wake_end();
            if (step_ % sleep_check_every_ == 0) sleep_pass();
            // Grains changed state: the active block follows, at most every kTransitionRebuildSteps
            // (a woken grain's neighbours outside the lists act as fixed bodies until then: it
            // starts from rest and moves about a micrometre in that time).
            if (need_rebuild_ && step_ - last_rebuild_step_ >= kTransitionRebuildSteps) {
                rebuild_lists();
                need_rebuild_ = false;
            }
        }
        if (step_ % static_cast<std::uint64_t>(config_.stability.check_interval_steps) == 0) check_stability();
        if (callback_ && step_ % callback_every_ == 0) {
            callback_(*this);
            if (dirty_) setup();
        }
    }
}

double Solver::adapted_skin(double moved2, std::uint64_t steps) const
{
    const NeighborSettings& ls = lists_.settings();
    const double per_step = std::sqrt(moved2) / static_cast<double>(std::max<std::uint64_t>(steps, 1));
    // The fastest grain moved per_step on average: a skin of 2 kSkinTargetSteps per_step lasts
    // kSkinTargetSteps steps at that speed (the lists are rebuilt at half the skin).
    return std::clamp(2.0 * kSkinTargetSteps * per_step, ls.skin_min_m, ls.skin_max_m);
}

bool Solver::large_left_halo(const NeighborLists::Displacement& d) const
{
    // With sleeping, the sleepers listed around a large body reach large_halo_m_ beyond its list
    // cutoff as it was at the last full rebuild: past that, a full rebuild lists the ones ahead.
    return sleeping() && d.large_full_m2 > large_halo_m_ * large_halo_m_;
}

namespace {

// The force pass of one step for the law `Law`, as named passes over one context (the arrays and
// the schedule it reads and writes). Order of the sums, the same for any split into ranges (so for
// any thread count): a particle's force and torque start at zero, then take the large particles'
// contacts (list order), then its pairs as the second body (pair order: cross pairs from earlier
// ranges come first), then its own row (pair order), then its walls. Large particles: their list
// entries in order, then walls. `kStep`: also updates the contact history and gives the second
// half kick.
template <class Law, bool kStep>
struct ForcePass {
    static constexpr int kWidth = Law::kHistory;
    static constexpr ContactModel kModel = Law::kModel;
    using ForceSchedule = detail::ForceSchedule;

    const SolverConfig& config;
    NeighborLists& lists;
    ForceSchedule& s;
    const HalfKick kick;
    const PairParams* params;
    std::size_t n_types;
    double dt;
    std::size_t n_particles;
    const double* x;
    double* v;
    double* w;
    double* f;
    double* t;
    const double* rad;
    const double* mass;
    const TypeId* type;
    const std::uint8_t* asleep;
    const double* frozen_ft;  ///< per listed sleeper: force and torque of its frozen contacts
    std::size_t ns;  ///< small particles
    bool uniform_small_type;  ///< every small particle has the same type
    PairHistory* history;  ///< the pair list's history (stored in floats, evaluated in doubles)

    ForcePass(const SolverConfig& c, Particles& p, NeighborLists& lists_in, ForceSchedule& sched, const double* frozen,
              bool uniform)
        : config(c),
          lists(lists_in),
          s(sched),
          kick(p, c.dt_s, c.gravity_m_s2),
          params(c.contacts.params_data()),
          n_types(c.contacts.type_count()),
          dt(c.dt_s),
          n_particles(p.size()),
          x(p.position_m.data()),
          v(p.velocity_m_s.data()),
          w(p.angular_velocity_rad_s.data()),
          f(p.force_n.data()),
          t(p.torque_n_m.data()),
          rad(p.radius_m.data()),
          mass(p.mass_kg.data()),
          type(p.type.data()),
          asleep(p.asleep.data()),
          frozen_ft(frozen),
          ns(lists_in.small_count()),
          uniform_small_type(uniform),
          history(lists_in.pair_history.data())
    {
    }

    /// Every pass, on the threads of the calling parallel region's team (or alone).
    /// `in_team`, when given: called by every thread of the pass's team after its last barrier
    /// (orphaned worksharing inside it binds to this team).
    void run(bool parallel, int threads, const std::function<void()>* in_team = nullptr);
    /// run's body: orphaned worksharing, called by every thread of the enclosing team.
    void run_in_team(const std::function<void()>* in_team);

    // ---- Scalar pairs (the large particles' lists) ----

    /// The first body of a pair, read once per row.
    struct Body {
        double x[3], v[3], w[3], r, m;
        const PairParams* params;  // its row of the pair table
    };
    Body body(std::size_t i) const
    {
        Body b;
        for (int d = 0; d < 3; ++d) {
            b.x[d] = x[3 * i + d];
            b.v[d] = v[3 * i + d];
            b.w[d] = w[3 * i + d];
        }
        b.r = rad[i];
        b.m = mass[i];
        b.params = params + type[i] * n_types;
        return b;
    }
    /// The contact law for a touching pair, from its centre offset d = x_i - x_j and r2 = |d|^2.
    [[gnu::always_inline]] void contact(const Body& bi, std::size_t j, const double* dv, double r2, double* hist,
                                        detail::ContactOutput& o) const
    {
        const double rj = rad[j];
        const double vr[3] = {bi.v[0] - v[3 * j], bi.v[1] - v[3 * j + 1], bi.v[2] - v[3 * j + 2]};
        const double mj = mass[j];
        const detail::ContactInput c = detail::pair_input(dv, r2, bi.r, rj, vr, bi.w, w + 3 * j,
                                                          detail::reduced(bi.r, rj), detail::reduced(bi.m, mj));
        detail::contact_law<Law, false, kStep>(bi.params[type[j]], c, hist, dt, o);
    }
    /// One pair: false (and its history cleared) when not touching, as LIGGGHTS resets it.
    [[gnu::always_inline]] bool pair(const Body& bi, std::size_t j, double* hist, detail::ContactOutput& o) const
    {
        const double dv[3] = {bi.x[0] - x[3 * j], bi.x[1] - x[3 * j + 1], bi.x[2] - x[3 * j + 2]};
        const double r2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
        const double rsum = bi.r + rad[j];
        if (r2 >= rsum * rsum) {
            for (int k = 0; k < kWidth; ++k) hist[k] = 0.0;
            return false;
        }
        contact(bi, j, dv, r2, hist, o);
        return true;
    }
    /// A pair into a slot: force on i, torque on i, torque on j, touching flag.
    void pair_to_slot(std::size_t i, std::size_t j, double* hist, double* out) const
    {
        detail::ContactOutput o;
        const bool touching = pair(body(i), j, hist, o);
        for (int k = 0; k < 3; ++k) {
            out[k] = touching ? o.f[k] : 0.0;
            out[3 + k] = touching ? o.ti[k] : 0.0;
            out[6 + k] = touching ? o.tj[k] : 0.0;
        }
        out[9] = touching ? 1.0 : 0.0;
    }

    // ---- Walls ----
    // Wall contacts go through a wall batch (the vectorised wall law, the scalar law's bits).

    /// Particle i's touching wall contacts appended at lane nw, in wall-list order (the history of
    /// those apart reset, as LIGGGHTS does); at most one per wall, and there are at most
    /// WallBatch::kCapacity walls (the solver's constructor checks).
    void append_walls(std::size_t i, detail::WallBatch& wb, int& nw) const
    {
        for (std::uint32_t k = lists.wall_offsets[i]; k < lists.wall_offsets[i + 1]; ++k) {
            const Wall& wall = config.walls[lists.wall_index[k]];
            double* hist = lists.wall_history.data() + static_cast<std::size_t>(kWidth) * k;
            double en[3];
            const double dist = wall.distance(x + 3 * i, en);
            const double deltan = rad[i] - dist;
            if (!(deltan > 0.0)) {
                for (int q = 0; q < kWidth; ++q) hist[q] = 0.0;
                continue;
            }
            wb.row[nw] = static_cast<std::uint32_t>(i);
            wb.contact[nw] = k;
            for (int d = 0; d < 3; ++d) {
                wb.en[d][nw] = en[d];
                wb.v[d][nw] = v[3 * i + d];
                wb.w[d][nw] = w[3 * i + d];
            }
            wb.r[nw] = dist;
            wb.deltan[nw] = deltan;
            wb.ri[nw] = rad[i];
            wb.mi[nw] = mass[i];
            detail::set_lane_params(wb, nw, params[type[i] * n_types + wall.type]);
            for (int q = 0; q < kWidth; ++q) wb.hist[q][nw] = hist[q];
            ++nw;
        }
    }
    /// Lanes [0, nw) evaluated and their history written back.
    void evaluate_walls(detail::WallBatch& wb, int nw) const
    {
        if (nw == 0) return;
        detail::evaluate_wall_batch(kModel, kStep, wb, nw, dt);
        if constexpr (kStep)
            for (int l = 0; l < nw; ++l) {
                double* hist = lists.wall_history.data() + static_cast<std::size_t>(kWidth) * wb.contact[l];
                for (int q = 0; q < kWidth; ++q) hist[q] = wb.hist[q][l];
            }
    }

    // ---- Batches of touching pairs ----

    /// One type for every small particle (the usual bed): the lanes' coefficients are set once.
    void set_uniform_params(detail::ContactBatch& bt) const
    {
        if (!uniform_small_type || ns == 0) return;
        const PairParams& pp = params[type[0] * n_types + type[0]];
        for (int q = 0; q < detail::ContactBatch::kCapacity; ++q) detail::set_lane_params(bt, q, pp);
    }
    /// Bodies, per-pair values, coefficients and history of lanes [0, n), whose rows, columns and
    /// pairs are set.
    [[gnu::always_inline]] void fill_lanes(detail::ContactBatch& bt, int n) const
    {
        // All the batch's loads requested at once (the history and the second bodies are cache
        // misses, independent of one another).
        for (int q = 0; q < n; ++q) {
            __builtin_prefetch(history + static_cast<std::size_t>(kWidth) * bt.pair[q]);
            __builtin_prefetch(v + 3 * static_cast<std::size_t>(bt.col[q]));
            __builtin_prefetch(w + 3 * static_cast<std::size_t>(bt.col[q]));
        }
        for (int q = 0; q < n; ++q) {
            const std::size_t i = bt.row[q], j = bt.col[q];
            for (int d = 0; d < 3; ++d) {
                bt.vr[d][q] = v[3 * i + d] - v[3 * j + d];
                bt.wi[d][q] = w[3 * i + d];
                bt.wj[d][q] = w[3 * j + d];
            }
            bt.ri[q] = rad[i];
            bt.rj[q] = rad[j];
            bt.mi[q] = mass[i];
            bt.mj[q] = mass[j];
            if (!uniform_small_type) detail::set_lane_params(bt, q, params[type[i] * n_types + type[j]]);
            const PairHistory* h = history + static_cast<std::size_t>(kWidth) * bt.pair[q];
            for (int k = 0; k < kWidth; ++k) bt.hist[k][q] = h[k];
        }
    }

    // ---- Phase 1: cross pairs and the large particles' lists ----

    /// Cross pairs [c0, c1) into their slots, through the batch law as the ranges' own pairs (a slot
    /// holds the values the pair gives in place, bit for bit).
    void cross_chunk(std::size_t c0, std::size_t c1) const;
    /// Entry k of the large particles' lists into its slot.
    void large_entry(std::size_t k) const
    {
        // Row of entry k: the slot l with large_offsets[l] <= k < large_offsets[l + 1].
        const auto it =
            std::upper_bound(lists.large_offsets.begin(), lists.large_offsets.end(), static_cast<std::uint32_t>(k));
        const std::size_t l = static_cast<std::size_t>(it - lists.large_offsets.begin()) - 1;
        pair_to_slot(ns + l, lists.large_j[k], lists.large_history.data() + static_cast<std::size_t>(kWidth) * k,
                     s.large_out.data() + detail::kSlot * k);
    }

    // ---- Phase 2: each range of small particles, and the large particles ----

    /// A range's state while its rows are evaluated and finished.
    struct Range {
        std::size_t a = 0, b = 0;  ///< rows [a, b)
        std::size_t finish_cross = 0;  ///< next of the range's own cross slots to add
        std::size_t finished = 0;  ///< rows [a, finished) are done
        detail::ContactBatch batch;
        /// Wall contacts of the rows being finished, evaluated together (the vectorised wall law),
        /// then added row by row in wall-list order.
        detail::WallBatch wall_batch;
        int wall_lane = 0, wall_n = 0;  ///< next lane to add, lanes evaluated
    };
    /// Range r of small particles: everything but the cross and large pairs' evaluation. Its rows
    /// run in two passes over a batch of touching pairs: the distance pass appends every touching
    /// pair of the rows, in pair order, to the batch (and clears the history of pairs no longer
    /// touching); when the batch is full, and at the end, it is evaluated at once (the vectorised
    /// law) and added to both bodies in pair order, and the rows completed by then are finished
    /// (own cross slots, walls, second half kick). Every particle sums its contacts in the same
    /// order as a one-row-at-a-time loop would, so the batch's size and the split do not change
    /// any bit.
    void range(std::size_t r) const;
    /// Collects and evaluates the touching wall contacts of rows [from, ...) until the batch could
    /// not take another row's; returns the first row not collected.
    std::size_t collect_walls(Range& g, std::size_t from, std::size_t upto) const;
    /// A completed row: its cross slots (evaluated in phase 1), its walls (collected above), the
    /// second half kick (nothing reads particle i after its row).
    void finish_row(Range& g, std::size_t i) const;
    /// Evaluates the first n contacts of the batch, adds them to both bodies in pair order and
    /// finishes rows [finished, upto). Out of line, so that the distance loop keeps its values in
    /// registers.
    [[gnu::noinline]] void flush(Range& g, int n, std::size_t upto) const;
    /// Large particles: their entries in list order, then walls; then the second half kick.
    void large() const;
};

template <class Law, bool kStep>
void ForcePass<Law, kStep>::cross_chunk(std::size_t c0, std::size_t c1) const
{
    detail::ContactBatch cb;
    std::uint32_t slot[detail::ContactBatch::kCapacity];
    set_uniform_params(cb);
    int n = 0;
    auto evaluate = [&] {
        fill_lanes(cb, n);
        detail::evaluate_contact_batch(kModel, kStep, cb, n, dt);
        for (int q = 0; q < n; ++q) {
            if constexpr (kStep) {
                PairHistory* h = history + static_cast<std::size_t>(kWidth) * cb.pair[q];
                for (int k = 0; k < kWidth; ++k) h[k] = static_cast<PairHistory>(cb.hist[k][q]);
            }
            double* out = s.cross_out.data() + detail::kSlot * slot[q];
            for (int d = 0; d < 3; ++d) {
                out[d] = cb.f[d][q];
                out[3 + d] = cb.ti[d][q];
                out[6 + d] = cb.tj[d][q];
            }
            out[9] = 1.0;
            s.pair_live[cb.pair[q]] = PairLive::Maybe;
        }
        n = 0;
    };
    for (std::size_t c = c0; c < c1; ++c) {
        const std::size_t i = s.cross[c].i, k = s.cross[c].k, j = lists.pair_j[k];
        if (s.pair_live[k] == PairLive::Frozen) {  // two sleepers: in their frozen sums
            s.cross_out[detail::kSlot * c + 9] = 0.0;  // the slot's touching flag: nothing to add
            continue;
        }
        const double dv[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
        const double r2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
        const double rsum = rad[i] + rad[j];
        if (r2 >= rsum * rsum) {  // apart: a zero slot, the history reset as LIGGGHTS does
            double* out = s.cross_out.data() + detail::kSlot * c;
            std::fill(out, out + detail::kSlot, 0.0);
            std::fill(history + static_cast<std::size_t>(kWidth) * k,
                      history + static_cast<std::size_t>(kWidth) * (k + 1), PairHistory{0});
            s.pair_live[k] = PairLive::Zero;
            continue;
        }
        cb.row[n] = static_cast<std::uint32_t>(i);
        cb.col[n] = static_cast<std::uint32_t>(j);
        cb.pair[n] = static_cast<std::uint32_t>(k);
        for (int d = 0; d < 3; ++d) cb.d[d][n] = dv[d];
        cb.r2[n] = r2;
        slot[n] = static_cast<std::uint32_t>(c);
        if (++n == detail::ContactBatch::kCapacity) evaluate();
    }
    if (n > 0) evaluate();
}

template <class Law, bool kStep>
std::size_t ForcePass<Law, kStep>::collect_walls(Range& g, std::size_t from, std::size_t upto) const
{
    int nw = 0;
    std::size_t i = from;
    // A sleeper's wall contacts are in its frozen sum.
    const auto walls_of = [&](std::size_t row) {
        return asleep[row] ? 0 : static_cast<int>(lists.wall_offsets[row + 1] - lists.wall_offsets[row]);
    };
    for (; i < upto && nw + walls_of(i) <= detail::WallBatch::kCapacity; ++i)
        if (!asleep[i]) append_walls(i, g.wall_batch, nw);
    evaluate_walls(g.wall_batch, nw);
    g.wall_lane = 0;
    g.wall_n = nw;
    return i;
}

template <class Law, bool kStep>
void ForcePass<Law, kStep>::finish_row(Range& g, std::size_t i) const
{
    double fi[3] = {f[3 * i], f[3 * i + 1], f[3 * i + 2]};
    double ti[3] = {t[3 * i], t[3 * i + 1], t[3 * i + 2]};
    for (; g.finish_cross < s.cross.size() && s.cross[g.finish_cross].i == i; ++g.finish_cross) {
        const double* o = s.cross_out.data() + detail::kSlot * g.finish_cross;
        if (o[9] == 0.0) continue;
        for (int d = 0; d < 3; ++d) {
            fi[d] += o[d];
            ti[d] += o[3 + d];
        }
    }
    for (; g.wall_lane < g.wall_n && g.wall_batch.row[g.wall_lane] == i; ++g.wall_lane)
        for (int d = 0; d < 3; ++d) {
            fi[d] += g.wall_batch.f[d][g.wall_lane];
            ti[d] += g.wall_batch.ti[d][g.wall_lane];
        }
    if (asleep[i]) {
        // A sleeper: its contacts with other sleepers and walls, which do not change while they all
        // sleep, come as one sum; it is held (its force is its wake test).
        const double* z = frozen_ft + 6 * i;
        for (int d = 0; d < 3; ++d) {
            fi[d] += z[d];
            ti[d] += z[3 + d];
        }
    }
    for (int d = 0; d < 3; ++d) {
        f[3 * i + d] = fi[d];
        t[3 * i + d] = ti[d];
    }
    if constexpr (kStep)
        if (!asleep[i]) kick(i, fi, ti);
}

template <class Law, bool kStep>
void ForcePass<Law, kStep>::flush(Range& g, int n, std::size_t upto) const
{
    detail::ContactBatch& batch = g.batch;
    fill_lanes(batch, n);
    detail::evaluate_contact_batch(kModel, kStep, batch, n, dt);
    for (int q = 0; q < n; ++q) {
        const std::size_t i = batch.row[q], j = batch.col[q];
        if constexpr (kStep) {
            PairHistory* h = history + static_cast<std::size_t>(kWidth) * batch.pair[q];
            for (int k = 0; k < kWidth; ++k) h[k] = static_cast<PairHistory>(batch.hist[k][q]);
        }
        for (int d = 0; d < 3; ++d) {
            f[3 * i + d] += batch.f[d][q];
            t[3 * i + d] += batch.ti[d][q];
            f[3 * j + d] -= batch.f[d][q];
            t[3 * j + d] += batch.tj[d][q];
        }
    }
    while (g.finished < upto) {
        const std::size_t stop = collect_walls(g, g.finished, upto);
        for (; g.finished < stop; ++g.finished) finish_row(g, g.finished);
    }
}

template <class Law, bool kStep>
void ForcePass<Law, kStep>::range(std::size_t r) const
{
    Range g;
    g.a = s.row_begin[r];
    g.b = s.row_begin[r + 1];
    const std::size_t a = g.a, b = g.b;
    if constexpr (!kStep) {  // a step's drift pass zeroed them (drift_rows)
        std::fill(f + 3 * a, f + 3 * b, 0.0);
        std::fill(t + 3 * a, t + 3 * b, 0.0);
    }
    for (std::size_t k = 0; k < lists.large_j.size(); ++k) {
        const std::size_t j = lists.large_j[k];
        const double* o = s.large_out.data() + detail::kSlot * k;
        if (j < a || j >= b || o[9] == 0.0) continue;
        for (int d = 0; d < 3; ++d) {
            f[3 * j + d] -= o[d];
            t[3 * j + d] += o[6 + d];
        }
    }
    for (std::uint32_t q = s.cross_in_offsets[r]; q < s.cross_in_offsets[r + 1]; ++q) {
        const std::uint32_t c = s.cross_in[q];
        const double* o = s.cross_out.data() + detail::kSlot * c;
        if (o[9] == 0.0) continue;
        const std::size_t j = lists.pair_j[s.cross[c].k];
        for (int d = 0; d < 3; ++d) {
            f[3 * j + d] -= o[d];
            t[3 * j + d] += o[6 + d];
        }
    }
    // This range's cross pairs are a contiguous run of cross; they end their rows (j ascends).
    if (!s.cross.empty())
        g.finish_cross = static_cast<std::size_t>(
            std::lower_bound(s.cross.begin(), s.cross.end(), a,
                             [](const ForceSchedule::CrossPair& cp, std::size_t row) { return cp.i < row; }) -
            s.cross.begin());
    set_uniform_params(g.batch);
    g.finished = a;
    // The distance pass fills the batch; each time it stops (batch full, or the range's end), the
    // batch is flushed and the rows completed by then are finished.
    detail::DistanceRows rows;
    rows.offsets = lists.pair_offsets.data();
    rows.cols = lists.pair_j.data();
    rows.rows = s.pair_row.data();
    rows.x = x;
    rows.count = n_particles;
    rows.radius = rad;
    rows.v = v;
    rows.w = w;
    rows.history = history;
    rows.live = s.pair_live.data();
    rows.width = kWidth;
    rows.range_end = static_cast<std::uint32_t>(b);
    rows.last_pair = rows.offsets[b] > 0 ? rows.offsets[b] - 1 : 0;
    detail::DistanceCursor cursor{a, rows.offsets[a]};
    while (true) {
        const int n = s.distance_pass(rows, cursor, b, g.batch, 0);
        if (cursor.i >= b) {
            flush(g, n, b);
            break;
        }
        flush(g, n, cursor.i);
    }
}

template <class Law, bool kStep>
void ForcePass<Law, kStep>::large() const
{
    for (std::size_t b = ns; b < n_particles; ++b)
        for (int d = 0; d < 3; ++d) f[3 * b + d] = t[3 * b + d] = 0.0;
    for (std::size_t l = 0; l < lists.large_count(); ++l)
        for (std::uint32_t k = lists.large_offsets[l]; k < lists.large_offsets[l + 1]; ++k) {
            const double* o = s.large_out.data() + detail::kSlot * k;
            if (o[9] == 0.0) continue;
            const std::size_t b = ns + l, j = lists.large_j[k];
            for (int d = 0; d < 3; ++d) {
                f[3 * b + d] += o[d];
                t[3 * b + d] += o[3 + d];
            }
            if (j >= ns)
                for (int d = 0; d < 3; ++d) {
                    f[3 * j + d] -= o[d];
                    t[3 * j + d] += o[6 + d];
                }
        }
    detail::WallBatch wb;
    for (std::size_t b = ns; b < n_particles; ++b) {
        double fi[3] = {f[3 * b], f[3 * b + 1], f[3 * b + 2]};
        double ti[3] = {t[3 * b], t[3 * b + 1], t[3 * b + 2]};
        int nw = 0;
        append_walls(b, wb, nw);
        evaluate_walls(wb, nw);
        for (int l = 0; l < nw; ++l)
            for (int d = 0; d < 3; ++d) {
                fi[d] += wb.f[d][l];
                ti[d] += wb.ti[d][l];
            }
        for (int d = 0; d < 3; ++d) {
            f[3 * b + d] = fi[d];
            t[3 * b + d] = ti[d];
        }
        if constexpr (kStep) kick(b);
    }
}

template <class Law, bool kStep>
void ForcePass<Law, kStep>::run(bool parallel, int threads, const std::function<void()>* in_team)
{
#pragma omp parallel if (parallel) num_threads(threads)
    run_in_team(in_team);
}

template <class Law, bool kStep>
void ForcePass<Law, kStep>::run_in_team(const std::function<void()>* in_team)
{
    constexpr std::size_t kCrossChunk = 1024;
    const auto n_cross_chunks = static_cast<std::int64_t>((s.cross.size() + kCrossChunk - 1) / kCrossChunk);
    const auto n_large = static_cast<std::int64_t>(lists.large_j.size());
    const auto n_ranges = static_cast<std::int64_t>(s.row_begin.size() - 1);
    // Phase 1: pairs whose two bodies are in different ranges, and the large particles' lists.
#pragma omp for schedule(dynamic, 1) nowait
    for (std::int64_t c = 0; c < n_cross_chunks; ++c) {
        const auto c0 = static_cast<std::size_t>(c) * kCrossChunk;
        cross_chunk(c0, std::min(s.cross.size(), c0 + kCrossChunk));
    }
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < n_large; ++k) large_entry(static_cast<std::size_t>(k));
        // Phase 2: each range on its own (it writes only its own particles), the large ones aside;
        // static: thread r takes range r, the rows it drifted (drift_rows).
#pragma omp for schedule(static) nowait
    for (std::int64_t r = 0; r < n_ranges; ++r) range(static_cast<std::size_t>(r));
#pragma omp single nowait
    large();
    if (in_team != nullptr) {
#pragma omp barrier
        (*in_team)();
    }
}

}  // namespace

void Solver::compute_forces(bool step, const std::function<void()>* in_team)
{
    sched_->large_out.resize(detail::kSlot * lists_.large_j.size());
    with_contact_model(config_.contacts.model(), [&](auto law) {
        if (step)
            ForcePass<decltype(law), true>(config_, particles_, lists_, *sched_, frozen_ft_.data(), uniform_small_type_)
                .run(parallel(), threads_, in_team);
        else
            ForcePass<decltype(law), false>(config_, particles_, lists_, *sched_, frozen_ft_.data(),
                                            uniform_small_type_)
                .run(parallel(), threads_);
    });
}

Solver::ListAction Solver::step_on_one_team(double skin, NeighborLists::Displacement& d,
                                            const std::function<void()>* in_team)
{
    drift_begin();
    ListAction action = ListAction::None;  // set by one thread, read by all after its barrier
    with_contact_model(config_.contacts.model(), [&](auto law) {
        ForcePass<decltype(law), true> pass(config_, particles_, lists_, *sched_, frozen_ft_.data(),
                                            uniform_small_type_);
#pragma omp parallel if (parallel()) num_threads(threads_)
        {
            drift_rows();
#pragma omp single
            {
                d = drift_large();
                // Any list work (a large body's own rebuild too) goes the caller's way: nothing that
                // can throw runs on the team outside the passes themselves.
                action = list_action(d, skin);
                if (action == ListAction::None) {
                    sched_->large_out.resize(detail::kSlot * lists_.large_j.size());
                    if (in_team != nullptr) wake_begin();
                }
            }
            if (action == ListAction::None) pass.run_in_team(in_team);
        }
    });
    return action;
}

Solver::Measure Solver::measure() const
{
    const Particles& p = particles_;
    const NeighborLists& L = lists_;
    const ContactTable& table = config_.contacts;
    const int width = L.history_width();
    const ContactModel& model = table.model();
    // The particles measured: the active block and the large particles (every particle without
    // sleeping), as compact indices c: particle at(c).
    const std::size_t act = L.active_count(), ns = L.small_count();
    const std::size_t n = act + (p.size() - ns);
    const auto at = [&](std::size_t c) { return c < act ? c : ns + (c - act); };
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    row_energy_.assign(n, 0.0);
    row_ratio_.assign(n, 0.0);
    // Per pair: elastic energy and overlap / smaller radius.
    // (`stored`: a pair's PairHistory or a large particle's doubles, widened to the law's doubles.)
    auto pair = [&](std::size_t i, std::size_t j, const auto* stored, double& e, double& ratio) {
        double hist[6] = {};
        for (int c = 0; c < width; ++c) hist[c] = stored[c];
        const double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1], d2 = x[3 * i + 2] - x[3 * j + 2];
        const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
        const double rsum = rad[i] + rad[j];
        if (r2 >= rsum * rsum) return;
        const double deltan = rsum - std::sqrt(r2);
        const double meff = p.mass_kg[i] * p.mass_kg[j] / (p.mass_kg[i] + p.mass_kg[j]);
        e += detail::contact_elastic_energy<false>(model, table.params(p.type[i], p.type[j]), rad[i], rad[j], meff,
                                                   deltan, hist);
        ratio = std::max(ratio, deltan / std::min(rad[i], rad[j]));
    };
    const auto ni = static_cast<std::int64_t>(n);
#pragma omp parallel for if (n >= config_.parallel_min_particles) num_threads(threads_) schedule(static)
    for (std::int64_t ii = 0; ii < ni; ++ii) {
        const auto c = static_cast<std::size_t>(ii);
        const std::size_t i = at(c);
        double e = 0.0, ratio = 0.0;
        for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k)
            pair(i, L.pair_j[k], L.pair_history.data() + static_cast<std::size_t>(width) * k, e, ratio);
        for (std::uint32_t k = L.wall_offsets[i]; k < L.wall_offsets[i + 1]; ++k) {
            double en[3];
            const Wall& wall = config_.walls[L.wall_index[k]];
            const double deltan = rad[i] - wall.distance(x + 3 * i, en);
            if (!(deltan > 0.0)) continue;
            e += detail::contact_elastic_energy<true>(model, table.params(p.type[i], wall.type), rad[i], 0.0,
                                                      p.mass_kg[i], deltan,
                                                      L.wall_history.data() + static_cast<std::size_t>(width) * k);
            ratio = std::max(ratio, deltan / rad[i]);
        }
        row_energy_[c] = e;
        row_ratio_[c] = ratio;
    }
    for (std::size_t l = 0; l < L.large_count(); ++l)
        for (std::uint32_t k = L.large_offsets[l]; k < L.large_offsets[l + 1]; ++k)
            pair(ns + l, L.large_j[k], L.large_history.data() + static_cast<std::size_t>(width) * k,
                 row_energy_[act + l], row_ratio_[act + l]);
    Measure m;
    m.energy.elastic_j = block_sum(row_energy_, n);
    if (act == ns) {
        m.energy.kinetic_j = p.kinetic_energy_j();
    } else {
        for (std::size_t c = 0; c < n; ++c) {
            const std::size_t i = at(c);
            const auto ic = static_cast<Eigen::Index>(i);
            row_energy_[c] = p.fixed(i)
                                 ? 0.0
                                 : 0.5 * p.mass_kg[i] * p.velocity_m_s.col(ic).squaredNorm() +
                                       0.5 / p.inv_inertia_1_kg_m2[i] * p.angular_velocity_rad_s.col(ic).squaredNorm();
        }
        m.energy.kinetic_j = block_sum(row_energy_, n);
    }
    for (std::size_t c = 0; c < n; ++c)
        row_energy_[c] =
            -p.mass_kg[at(c)] * config_.gravity_m_s2.dot(p.position_m.col(static_cast<Eigen::Index>(at(c))));
    m.energy.potential_j = block_sum(row_energy_, n);
    // Worst overlap, located only when asked for (sequential scan of the per-row maxima).
    std::size_t worst_c = 0;
    for (std::size_t c = 0; c < n; ++c)
        if (row_ratio_[c] > row_ratio_[worst_c]) worst_c = c;
    if (n > 0) {
        const std::size_t worst = at(worst_c);
        m.max_overlap_fraction = row_ratio_[worst_c];
        m.id_a = p.id[worst];
        m.id_b = kWallId;
        double best = -1.0;
        auto consider = [&](std::size_t j) {
            const double deltan =
                rad[worst] + rad[j] -
                (p.position_m.col(static_cast<Eigen::Index>(worst)) - p.position_m.col(static_cast<Eigen::Index>(j)))
                    .norm();
            const double ratio = deltan / std::min(rad[worst], rad[j]);
            if (ratio > best) {
                best = ratio;
                m.id_b = p.id[j];
            }
        };
        for (std::uint32_t k = L.pair_offsets[worst]; k < L.pair_offsets[worst + 1]; ++k) consider(L.pair_j[k]);
        if (worst >= ns)
            for (std::uint32_t k = L.large_offsets[worst - ns]; k < L.large_offsets[worst - ns + 1]; ++k)
                consider(L.large_j[k]);
        if (best < m.max_overlap_fraction * (1.0 - 1e-12)) m.id_b = kWallId;
    }
    return m;
}

Energy Solver::energy() const { return measure().energy; }

void Solver::check_stability()
{
    const Measure m = measure();
    max_overlap_seen_ = std::max(max_overlap_seen_, m.max_overlap_fraction);
    const double total = m.energy.total_j();
    if (!std::isfinite(total) || !std::isfinite(m.max_overlap_fraction)) fail("non-finite state (NaN or inf)");
    const double allowance = config_.stability.energy_growth_fraction * energy_scale_j_ +
                             config_.stability.energy_floor_j * static_cast<double>(particles_.size());
    if (m.max_overlap_fraction > config_.stability.max_overlap_fraction) {
        const std::string other = m.id_b == kWallId ? "a wall" : "particle " + std::to_string(m.id_b);
        const std::string cause = "overlap of " + fmt("%.3g", m.max_overlap_fraction) +
                                  " of the smaller radius between particle " + std::to_string(m.id_a) + " and " +
                                  other + " (limit " + fmt("%.3g", config_.stability.max_overlap_fraction) + ")";
        // At a resolved dt that gained no energy the overlap is not the integrator's: a smaller dt
        // gives the same one (fig3d on its dense bed: 0.302 at 0.9 ms with dt 2e-6 and 1e-6 s). Say
        // so rather than ask for a dt that cannot help.
        const bool resolved = min_rayleigh_s_ > 0.0 && config_.dt_s <= kMaxDtOverRayleigh * min_rayleigh_s_;
        const bool no_gain = !have_reference_ || total - energy_min_j_ <= allowance;
        if (resolved && no_gain) fail_overlap(cause);
        fail(cause);
    }
    const double internal = m.energy.kinetic_j + m.energy.elastic_j;
    if (!have_reference_ || total < energy_min_j_) {
        have_reference_ = true;
        energy_min_j_ = total;
        energy_scale_j_ = internal;
    } else {
        if (total - energy_min_j_ > allowance)
            fail("mechanical energy grew by " + fmt("%.3g", total - energy_min_j_) + " J without a source (from " +
                 fmt("%.6g", energy_min_j_) + " J; kinetic + elastic was " + fmt("%.3g", energy_scale_j_) + " J)");
    }
    double vmax2 = 0.0;  // sleepers are at rest: the active block and the large particles
    for (std::size_t i = 0; i < particles_.size(); ++i) {
        if (i == lists_.active_count()) i = lists_.small_count();
        if (i >= particles_.size()) break;
        vmax2 = std::max(vmax2, particles_.velocity_m_s.col(static_cast<Eigen::Index>(i)).squaredNorm());
    }
    last_max_speed_m_s_ = std::sqrt(vmax2);
}

void Solver::fail_overlap(const std::string& cause) const
{
    throw NumericalError(
        "contact overlap beyond the limit at step " + std::to_string(step_) + " (t = " + fmt("%.6g", time_s_) +
        " s): " + cause + ", with dt = " + fmt("%.3g", config_.dt_s / min_rayleigh_s_) +
        " T_R resolved and no energy gained: not an integration failure, so a smaller dt will not remove it; "
        "a physical overlap, of grains too soft for this load or one the state already held. Stiffer grains (the "
        "grain material's youngs_modulus_pa), a slower impact, or a higher limit (run.max_overlap_fraction; "
        "Hertz's law is then far outside its small-strain range)");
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
        const double stable = dt > kMaxDtOverRayleigh * tr ? kMaxDtOverRayleigh * tr : 0.5 * dt;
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

template <class Archive>
void Solver::serialize_state(Archive& a)
{
    a.tag(0x534F4C56u);  // "SOLV"
    particles_.serialize(a);
    lists_.serialize(a);
    a.value(time_s_);
    a.value(step_);
    a.value(lists_initialized_for_);
    a.value(have_reference_);
    a.value(energy_min_j_);
    a.value(energy_scale_j_);
    a.value(max_overlap_seen_);
    a.value(last_max_speed_m_s_);
    a.value(need_rebuild_);
    a.matrix(large_full_ref_);
    a.value(wakes_);
    a.value(wakes_by_force_);
    a.value(wakes_by_touch_);
    a.value(sleeps_);
    a.value(sleepers_since_rebuild_);
    a.value(last_rebuild_step_);
    // The sleepers listed at the last partition: grains that fell asleep since join it at the next
    // one, so it is state, not derived from the particles (a resume derived it once: a different
    // wake test, and the resumed run left the uninterrupted one at the first step).
    a.vector(halo_);
    a.tag(0x454E4453u);  // "ENDS"
}

void Solver::save_state(StateWriter& out) const
{
    CRATERSIM_CHECK(!dirty_, "solver: state saved between modify_particles() and the next step");
    const_cast<Solver*>(this)->serialize_state(out);  // the writer only reads
}

void Solver::load_state(StateReader& in)
{
    serialize_state(in);
    // The isolated grains as this process has them (CRATERSIM_ISOLATED_GRAINS): a comparison from one state.
    lists_.set_isolated_grains(isolated_grains());
    // The force schedule follows from the lists (and the thread count, which results do not
    // depend on); the last forces came with the particles. The halo is the saved one.
    std::vector<std::uint32_t> halo;
    halo.swap(halo_);
    partition_rows();
    halo_.swap(halo);
    sched_->large_out.resize(detail::kSlot * lists_.large_j.size());
    dirty_ = false;
}

SolverStats Solver::stats() const
{
    SolverStats st{step_, lists_.stats().full_rebuilds, lists_.stats().large_rebuilds, max_overlap_seen_};
    st.awake_grains = awake_grains();
    st.listed_sleepers = 0;
    for (const std::uint32_t i : halo_) st.listed_sleepers += particles_.asleep[i] ? 1 : 0;
    st.wakes = wakes_;
    st.wakes_by_force = wakes_by_force_;
    st.wakes_by_touch = wakes_by_touch_;
    st.sleeps = sleeps_;
    return st;
}

std::size_t Solver::awake_grains() const
{
    if (!sleeping()) return lists_.small_count();
    std::size_t n = 0;
    for (std::size_t i = 0; i < lists_.active_count(); ++i) n += particles_.asleep[i] ? 0 : 1;
    return n;
}

namespace {

double gap_limit2(const double* x, const double* rad, std::size_t a, std::size_t b, double gap, double& d2)
{
    const double d0 = x[3 * a] - x[3 * b], d1 = x[3 * a + 1] - x[3 * b + 1], d2_ = x[3 * a + 2] - x[3 * b + 2];
    d2 = d0 * d0 + d1 * d1 + d2_ * d2_;
    const double lim = rad[a] + rad[b] + gap;
    return lim * lim;
}

/// Surface gap between spheres a and b below `gap` (0: touching, as the contact law's test).
bool within_gap(const double* x, const double* rad, std::size_t a, std::size_t b, double gap)
{
    double d2 = 0.0;
    const double lim2 = gap_limit2(x, rad, a, b, gap, d2);
    return d2 < lim2;
}

}  // namespace

template <class Law>
void Solver::frozen_sum_t(std::size_t i)
{
    // The contacts of sleeper i with other sleepers (frozen pairs) and with walls, in a fixed
    // order: its row, then the pairs where it is the second body, then its walls. The law without
    // history update, as nothing moves while they sleep (v = omega = 0).
    const Particles& p = particles_;
    const NeighborLists& L = lists_;
    const PairParams* params = config_.contacts.params_data();
    const std::size_t n_types = config_.contacts.type_count();
    const double* x = p.position_m.data();
    const double* v = p.velocity_m_s.data();
    const double* w = p.angular_velocity_rad_s.data();
    const double* rad = p.radius_m.data();
    const int width = L.history_width();
    double* z = frozen_ft_.data() + 6 * i;
    for (int d = 0; d < 6; ++d) z[d] = 0.0;
    auto pair = [&](std::size_t a, std::size_t b, std::uint32_t k, double sign) {
        const double dv[3] = {x[3 * a] - x[3 * b], x[3 * a + 1] - x[3 * b + 1], x[3 * a + 2] - x[3 * b + 2]};
        const double r2 = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
        const double rsum = rad[a] + rad[b];
        if (r2 >= rsum * rsum) return;
        // Not detail::pair_input: the normal is d / r here (d x (1 / r) there), which the frozen
        // sums have always used; the two differ in the last bit, and changing it would move the
        // results of every run with sleeping grains by round-off.
        const double r = std::sqrt(r2);
        detail::ContactInput c;
        for (int d = 0; d < 3; ++d) {
            c.en[d] = dv[d] / r;
            c.vr[d] = v[3 * a + d] - v[3 * b + d];
            c.wi[d] = w[3 * a + d];
            c.wj[d] = w[3 * b + d];
        }
        c.r = r;
        c.deltan = rsum - r;
        c.ri = rad[a];
        c.rj = rad[b];
        c.reff = detail::reduced(rad[a], rad[b]);
        c.meff = detail::reduced(p.mass_kg[a], p.mass_kg[b]);
        double h[6];
        std::copy(L.pair_history.data() + static_cast<std::size_t>(width) * k,
                  L.pair_history.data() + static_cast<std::size_t>(width) * (k + 1), h);
        detail::ContactOutput o;
        detail::contact_law<Law, false, false>(params[p.type[a] * n_types + p.type[b]], c, h, config_.dt_s, o);
        for (int d = 0; d < 3; ++d) {
            z[d] += sign * o.f[d];
            z[3 + d] += sign > 0.0 ? o.ti[d] : o.tj[d];
        }
    };
    for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k)
        if (sched_->pair_live[k] == PairLive::Frozen) pair(i, L.pair_j[k], k, 1.0);
    for (std::uint32_t q = L.rev_offsets[i]; q < L.rev_offsets[i + 1]; ++q) {
        const std::uint32_t k = L.rev_pair[q];
        if (sched_->pair_live[k] == PairLive::Frozen) pair(sched_->pair_row[k], i, k, -1.0);
    }
    for (std::uint32_t k = L.wall_offsets[i]; k < L.wall_offsets[i + 1]; ++k) {
        const Wall& wall = config_.walls[L.wall_index[k]];
        double en[3];
        const double dist = wall.distance(x + 3 * i, en);
        const double deltan = rad[i] - dist;
        if (!(deltan > 0.0)) continue;
        const detail::ContactInput c = detail::wall_input(en, dist, deltan, v + 3 * i, w + 3 * i, rad[i], p.mass_kg[i]);
        double h[6];
        std::copy(L.wall_history.data() + static_cast<std::size_t>(width) * k,
                  L.wall_history.data() + static_cast<std::size_t>(width) * (k + 1), h);
        detail::ContactOutput o;
        detail::contact_law<Law, true, false>(params[p.type[i] * n_types + wall.type], c, h, config_.dt_s, o);
        for (int d = 0; d < 3; ++d) {
            z[d] += o.f[d];
            z[3 + d] += o.ti[d];
        }
    }
}

void Solver::frozen_sums(const std::vector<std::uint32_t>& sleepers)
{
    // Each sum writes only its sleeper's six values: the team shares them when there are many.
    const auto n = static_cast<std::int64_t>(sleepers.size());
    with_contact_model(config_.contacts.model(), [&](auto law) {
#pragma omp parallel for if (parallel() && sleepers.size() >= config_.parallel_min_particles / 4) \
    num_threads(threads_) schedule(static)
        for (std::int64_t q = 0; q < n; ++q) frozen_sum_t<decltype(law)>(sleepers[static_cast<std::size_t>(q)]);
    });
}

void Solver::refreeze(const std::vector<std::uint32_t>& changed)
{
    // Grains in `changed` have just fallen asleep or woken: their pairs with sleepers are frozen
    // or thawed, and the frozen sums of every listed sleeper concerned are taken again (the same
    // sums a rebuild would make, so that a loaded state continues bit for bit).
    const NeighborLists& L = lists_;
    const std::uint8_t* asleep = particles_.asleep.data();
    const std::size_t act = L.active_count();
    affected_.clear();
    for (const std::uint32_t g : changed) {
        if (asleep[g]) affected_.push_back(g);
        for (std::uint32_t k = L.pair_offsets[g]; k < L.pair_offsets[g + 1]; ++k) {
            const std::size_t j = L.pair_j[k];
            const bool both = asleep[g] && asleep[j];
            if (both == (sched_->pair_live[k] == PairLive::Frozen)) continue;
            sched_->pair_live[k] = both ? PairLive::Frozen : PairLive::Maybe;
            if (j < act && asleep[j]) affected_.push_back(static_cast<std::uint32_t>(j));
        }
        for (std::uint32_t q = L.rev_offsets[g]; q < L.rev_offsets[g + 1]; ++q) {
            const std::uint32_t k = L.rev_pair[q];
            const std::size_t r = sched_->pair_row[k];
            const bool both = asleep[g] && asleep[r];
            if (both == (sched_->pair_live[k] == PairLive::Frozen)) continue;
            sched_->pair_live[k] = both ? PairLive::Frozen : PairLive::Maybe;
            if (asleep[r]) affected_.push_back(static_cast<std::uint32_t>(r));
        }
    }
    std::sort(affected_.begin(), affected_.end());
    affected_.erase(std::unique(affected_.begin(), affected_.end()), affected_.end());
    frozen_sums(affected_);
}

void Solver::wake_begin()
{
    const Particles& p = particles_;
    const NeighborLists& L = lists_;
    const std::size_t act = L.active_count(), ns = L.small_count();
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    const std::uint8_t* asleep = p.asleep.data();
    const std::uint32_t* quiet = p.quiet_steps.data();
    const auto moving = [&](std::size_t j) { return !asleep[j] && quiet[j] == 0; };
    const auto wakeable = [&](std::size_t j) { return asleep[j] != 0 && asleep[j] != Particles::kHeld; };
    woken_.clear();
    // A moving large body (the projectile) wakes the sleepers it touches (positions and states of
    // the drift pass: the force pass changes neither).
    for (std::size_t l = 0; l < L.large_count(); ++l) {
        if (!moving(ns + l)) continue;
        for (std::uint32_t k = L.large_offsets[l]; k < L.large_offsets[l + 1]; ++k) {
            const std::size_t j = L.large_j[k];
            if (j < act && wakeable(j) && within_gap(x, rad, ns + l, j, 0.0))
                woken_.push_back(static_cast<std::uint32_t>(j));
        }
    }
    // A buffer and two counters per thread of the team to come (every buffer is merged: the
    // union below does not depend on how many there were).
    const auto team = static_cast<std::size_t>(std::max(threads_, 1));
    if (woken_by_thread_.size() < team) woken_by_thread_.resize(team);
    for (std::vector<std::uint32_t>& out : woken_by_thread_) out.clear();
    wake_counts_.assign(2 * woken_by_thread_.size(), 0);
}

void Solver::wake_scan()
{
    // Run by every thread of the enclosing team: the loops below are orphaned worksharing.
    Particles& p = particles_;
    const NeighborLists& L = lists_;
    const std::size_t act = L.active_count();
    const double* f = p.force_n.data();
    std::uint8_t* asleep = p.asleep.data();
    const std::uint32_t* quiet = p.quiet_steps.data();
    const double dt = config_.dt_s;
    const auto moving = [&](std::size_t j) { return !asleep[j] && quiet[j] == 0; };
    // Asleep and free to wake (not held for good).
    const auto wakeable = [&](std::size_t j) { return asleep[j] != 0 && asleep[j] != Particles::kHeld; };
    // The listed sleepers' force test and the touch test, split over the threads: each thread
    // collects its candidates apart, and the sorted, unique union in wake_end does not depend on
    // the split (the counters are sums). The touch loop reads every active row's pairs: serial, it
    // was 9 % of a 2-thread step of a paper bed with 190 000 grains awake.
    const PairLive* live = sched_->pair_live.data();
    const auto n_halo = static_cast<std::int64_t>(halo_.size());
    const auto rows = static_cast<std::int64_t>(act);
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    std::vector<std::uint32_t>& out = woken_by_thread_[t];
    std::uint64_t by_force = 0, by_touch = 0;
#pragma omp for schedule(static) nowait
    for (std::int64_t h = 0; h < n_halo; ++h) {
        const std::uint32_t s = halo_[static_cast<std::size_t>(h)];
        if (!wakeable(s)) continue;  // woken since the lists were made, or held
        if (asleep[s] == 2) {
            // A neighbour (or itself) fell asleep at the last sleep pass: the damping of that
            // contact is gone, so the force it sleeps with is taken again now.
            p.sleep_force_n.col(s) = p.force_n.col(s);
            p.wake_impulse_n_s.col(s).setZero();
            asleep[s] = 1;
            continue;
        }
        // The impulse of the force change, forgotten over wake_memory_s_: awake, it would be
        // moving this fast by now (a short push), or it is pushed harder than the wake force (a
        // lasting one: the impulse then levels off at the force times the memory).
        const double* f0 = p.sleep_force_n.data() + 3 * static_cast<std::size_t>(s);
        double* j = p.wake_impulse_n_s.data() + 3 * static_cast<std::size_t>(s);
        for (int d = 0; d < 3; ++d) j[d] = j[d] * wake_decay_ + (f[3 * s + d] - f0[d]) * dt;
        const double limit = wake_speed_m_s_ * p.mass_kg[s];
        if (j[0] * j[0] + j[1] * j[1] + j[2] * j[2] > limit * limit) {
            out.push_back(s);
            ++by_force;
        }
    }
    // Touched by a moving body: the sleepers in contact (the pair's touching flag of this
    // step's force pass) with an awake grain moving faster than the sleep speed. (The force
    // test above changes a sleeper's state from 2 to 1 only: wakeable either way.)
#pragma omp for schedule(static) nowait
    for (std::int64_t ii = 0; ii < rows; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        if (!moving(i)) continue;
        for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k) {
            const std::size_t j = L.pair_j[k];
            if (j < act && wakeable(j) && live[k] == PairLive::Maybe) {
                out.push_back(static_cast<std::uint32_t>(j));
                ++by_touch;
            }
        }
        for (std::uint32_t q = L.rev_offsets[i]; q < L.rev_offsets[i + 1]; ++q) {
            const std::uint32_t k = L.rev_pair[q];
            const std::size_t r = sched_->pair_row[k];
            if (wakeable(r) && live[k] == PairLive::Maybe) {
                out.push_back(static_cast<std::uint32_t>(r));
                ++by_touch;
            }
        }
    }
    wake_counts_[2 * t] = by_force;
    wake_counts_[2 * t + 1] = by_touch;
}

void Solver::wake_end()
{
    Particles& p = particles_;
    const NeighborLists& L = lists_;
    const std::size_t act = L.active_count();
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    std::uint8_t* asleep = p.asleep.data();
    const auto wakeable = [&](std::size_t j) { return asleep[j] != 0 && asleep[j] != Particles::kHeld; };
    for (std::size_t t = 0; t < woken_by_thread_.size(); ++t) {
        wakes_by_force_ += wake_counts_[2 * t];
        wakes_by_touch_ += wake_counts_[2 * t + 1];
        woken_.insert(woken_.end(), woken_by_thread_[t].begin(), woken_by_thread_[t].end());
    }
    if (woken_.empty()) return;
    std::sort(woken_.begin(), woken_.end());
    woken_.erase(std::unique(woken_.begin(), woken_.end()), woken_.end());
    // The shell: sleepers within wake_shell_m of a waking grain's surface wake with it (none when
    // it is 0). A waking grain with neighbours outside the active block needs them listed: the
    // active block follows (rebuild_lists at the end of the step, at most every few steps).
    const double shell = config_.sleep.wake_shell_m;
    const std::size_t first = woken_.size();
    for (std::size_t q = 0; q < first; ++q) {
        const std::size_t s = woken_[q];
        for (std::uint32_t k = L.pair_offsets[s]; k < L.pair_offsets[s + 1]; ++k) {
            const std::size_t j = L.pair_j[k];
            if (j >= act) {
                need_rebuild_ = true;
                continue;
            }
            if (shell > 0.0 && wakeable(j) && within_gap(x, rad, s, j, shell))
                woken_.push_back(static_cast<std::uint32_t>(j));
        }
        if (shell > 0.0)
            for (std::uint32_t r = L.rev_offsets[s]; r < L.rev_offsets[s + 1]; ++r) {
                const std::size_t i = sched_->pair_row[L.rev_pair[r]];
                if (wakeable(i) && within_gap(x, rad, i, s, shell)) woken_.push_back(static_cast<std::uint32_t>(i));
            }
    }
    std::sort(woken_.begin(), woken_.end());
    woken_.erase(std::unique(woken_.begin(), woken_.end()), woken_.end());
    // Awake from rest, in this step: the second half kick of its (whole) force.
    const HalfKick kick(p, config_.dt_s, config_.gravity_m_s2);
    for (const std::uint32_t s : woken_) {
        if (!asleep[s]) continue;
        asleep[s] = 0;
        p.quiet_steps[s] = 0;
        p.quiet_anchor_m.col(s) = p.position_m.col(s);
        kick(s);
        ++wakes_;
    }
    refreeze(woken_);
}

std::size_t Solver::sleep_pass()
{
    Particles& p = particles_;
    const NeighborLists& L = lists_;
    const std::size_t act = L.active_count(), ns = L.small_count();
    const double* x = p.position_m.data();
    const double* rad = p.radius_m.data();
    const std::uint32_t hold = sleep_hold_steps_;
    const auto settled = [&](std::size_t j) { return p.asleep[j] != 0 || p.quiet_steps[j] >= hold; };
    blocked_.assign(act, 0);
    // A large body not settled keeps the grains it touches awake.
    for (std::size_t l = 0; l < L.large_count(); ++l) {
        if (settled(ns + l)) continue;
        for (std::uint32_t k = L.large_offsets[l]; k < L.large_offsets[l + 1]; ++k) {
            const std::size_t j = L.large_j[k];
            if (j < act && within_gap(x, rad, ns + l, j, 0.0)) blocked_[j] = 1;
        }
    }
    sleepers_.clear();
    for (std::size_t i = 0; i < act; ++i) {
        if (p.asleep[i] || p.quiet_steps[i] < hold || blocked_[i]) continue;
        bool ok = true;
        for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1] && ok; ++k) {
            const std::size_t j = L.pair_j[k];
            ok = settled(j) || !within_gap(x, rad, i, j, 0.0);
        }
        for (std::uint32_t q = L.rev_offsets[i]; q < L.rev_offsets[i + 1] && ok; ++q) {
            const std::size_t r = sched_->pair_row[L.rev_pair[q]];
            ok = settled(r) || !within_gap(x, rad, r, i, 0.0);
        }
        if (ok) sleepers_.push_back(static_cast<std::uint32_t>(i));
    }
    // Asleep: held at rest. Each new sleeper and its sleeping neighbours take their wake reference
    // at the next force evaluation (the new sleeper's damping forces are gone by then).
    for (const std::uint32_t i : sleepers_) {
        const auto c = static_cast<Eigen::Index>(i);
        p.asleep[i] = 2;
        p.velocity_m_s.col(c).setZero();
        p.angular_velocity_rad_s.col(c).setZero();
        p.sleep_force_n.col(c) = p.force_n.col(c);
        p.wake_impulse_n_s.col(c).setZero();
        ++sleeps_;
    }
    for (const std::uint32_t i : sleepers_) {
        for (std::uint32_t k = L.pair_offsets[i]; k < L.pair_offsets[i + 1]; ++k) {
            const std::size_t j = L.pair_j[k];
            if (j < act && p.asleep[j] == 1 && within_gap(x, rad, i, j, 0.0)) p.asleep[j] = 2;
        }
        for (std::uint32_t q = L.rev_offsets[i]; q < L.rev_offsets[i + 1]; ++q) {
            const std::size_t r = sched_->pair_row[L.rev_pair[q]];
            if (p.asleep[r] == 1 && within_gap(x, rad, r, i, 0.0)) p.asleep[r] = 2;
        }
    }
    refreeze(sleepers_);
    // The new sleepers stay listed (in the halo, evaluated) until a rebuild moves the ones far from
    // awake bodies out: worth a rebuild of its own once they are a tenth of the active block.
    sleepers_since_rebuild_ += sleepers_.size();
    if (sleepers_since_rebuild_ > act / 10) need_rebuild_ = true;
    return sleepers_.size();
}

ContactField Solver::contact_history() const
{
    CRATERSIM_CHECK(!dirty_, "solver: contacts read between modify_particles() and the next step");
    std::vector<NeighborLists::Carry> pairs, walls;
    lists_.export_history(pairs, walls);
    ContactField c;
    c.width = lists_.history_width();
    const auto w = static_cast<std::size_t>(c.width);
    c.pair_grains.reserve(2 * pairs.size());
    c.pair_history.reserve(w * pairs.size());
    for (const NeighborLists::Carry& k : pairs) {
        c.pair_grains.push_back(k.row);
        c.pair_grains.push_back(k.col);
        // The lists hold grain pairs' history in floats: the values are floats already.
        for (std::size_t q = 0; q < w; ++q) c.pair_history.push_back(static_cast<float>(k.h[q]));
    }
    c.wall_grains.reserve(walls.size());
    c.wall_history.reserve(w * walls.size());
    for (const NeighborLists::Carry& k : walls) {
        c.wall_grains.push_back(k.row);
        c.wall_index.push_back(static_cast<std::uint8_t>(k.col));
        c.wall_history.insert(c.wall_history.end(), k.h, k.h + w);
    }
    return c;
}

void Solver::seed_contact_history(const ContactField& contacts)
{
    if (contacts.empty()) return;
    CRATERSIM_CHECK(contacts.width == lists_.history_width(), "solver: contacts of " + std::to_string(contacts.width) +
                                                                  " history values for a law of " +
                                                                  std::to_string(lists_.history_width()));
    const auto w = static_cast<std::size_t>(contacts.width);
    std::vector<NeighborLists::Carry> pairs(contacts.pair_count()), walls(contacts.wall_count());
    for (std::size_t k = 0; k < pairs.size(); ++k) {
        pairs[k] = NeighborLists::Carry{contacts.pair_grains[2 * k], contacts.pair_grains[2 * k + 1], {}};
        for (std::size_t q = 0; q < w; ++q) pairs[k].h[q] = contacts.pair_history[w * k + q];
    }
    for (std::size_t k = 0; k < walls.size(); ++k) {
        CRATERSIM_CHECK(contacts.wall_index[k] < config_.walls.size(), "solver: a contact with a wall not present");
        walls[k] = NeighborLists::Carry{contacts.wall_grains[k], contacts.wall_index[k], {}};
        std::copy(contacts.wall_history.begin() + static_cast<std::ptrdiff_t>(w * k),
                  contacts.wall_history.begin() + static_cast<std::ptrdiff_t>(w * (k + 1)), walls[k].h);
    }
    if (dirty_) setup();
    lists_.seed_history(std::move(pairs), std::move(walls));
    dirty_ = true;
    setup();
}

std::size_t Solver::sleep_quiet_grains()
{
    if (!sleeping()) return 0;
    if (dirty_) setup();
    Particles& p = particles_;
    const std::size_t act = lists_.active_count(), ns = lists_.small_count();
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (i == act) i = ns;
        if (i >= p.size()) break;
        const auto c = static_cast<Eigen::Index>(i);
        const double r = p.radius_m[i];
        const bool quiet = p.velocity_m_s.col(c).squaredNorm() < sleep_speed2_ &&
                           p.angular_velocity_rad_s.col(c).squaredNorm() * r * r < sleep_speed2_;
        p.quiet_steps[i] = quiet ? std::max(p.quiet_steps[i], sleep_hold_steps_) : 0;
        p.quiet_anchor_m.col(c) = p.position_m.col(c);
    }
    const std::size_t n = sleep_pass();
    if (need_rebuild_) rebuild_lists();
    need_rebuild_ = false;
    return n;
}

std::size_t Solver::hold_sleepers(const std::function<bool(const Eigen::Vector3d&)>& hold)
{
    if (!sleeping()) return 0;
    if (dirty_) setup();
    Particles& p = particles_;
    std::size_t n = 0;
    for (std::size_t i = 0; i < lists_.small_count(); ++i) {
        if (!p.asleep[i] || !hold(p.position_m.col(static_cast<Eigen::Index>(i)))) continue;
        p.asleep[i] = Particles::kHeld;
        ++n;
    }
    return n;
}

std::size_t Solver::release_held(const std::function<bool(const Eigen::Vector3d&)>& release)
{
    if (!sleeping()) return 0;
    if (dirty_) setup();
    Particles& p = particles_;
    std::size_t n = 0;
    for (std::size_t i = 0; i < lists_.small_count(); ++i) {
        if (p.asleep[i] != Particles::kHeld || !release(p.position_m.col(static_cast<Eigen::Index>(i)))) continue;
        p.asleep[i] = 2;
        p.wake_impulse_n_s.col(static_cast<Eigen::Index>(i)).setZero();
        ++n;
    }
    return n;
}

std::size_t Solver::held_grains() const
{
    const auto& a = particles_.asleep;
    return static_cast<std::size_t>(
        std::count(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(lists_.small_count()), Particles::kHeld));
}

std::size_t Solver::memory_bytes() const
{
    const Particles& p = particles_;
    const std::size_t n = p.size();
    const std::size_t particle_bytes =
        n * (15 * sizeof(double) + 4 * sizeof(double) + sizeof(TypeId) + sizeof(std::uint32_t));
    return particle_bytes + lists_.memory_bytes() +
           (sched_->cross_out.capacity() + sched_->large_out.capacity()) * sizeof(double) +
           sched_->cross.capacity() * sizeof(detail::ForceSchedule::CrossPair) +
           (sched_->cross_in.capacity() + sched_->cross_fill.capacity()) * sizeof(std::uint32_t) +
           sched_->pair_live.capacity() + sched_->pair_row.capacity() * sizeof(std::uint32_t) +
           (row_energy_.capacity() + row_ratio_.capacity()) * sizeof(double);
}

}  // namespace cratersim::sim
