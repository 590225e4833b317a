// SPDX-License-Identifier: MIT
// The DEM solver: Hertz-Mindlin contacts with history and rolling resistance (LIGGGHTS 3.8
// equivalent), static walls, gravity, velocity-Verlet translation and rotation (nve/sphere),
// Verlet lists, OpenMP. A const configuration plus explicit state; no global state.
//
// Determinism: each contact is evaluated once, and each particle sums its contacts in a fixed order
// (large particles' contacts, its pairs as the second body in pair order, its own row, its walls;
// sim/README.md). No floating-point sum depends on the thread count or on how contacts are batched
// for the vectorised law, so results are bit-identical for any number of threads.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/report.h"
#include "core/scene.h"
#include "sim/contact_model.h"
#include "sim/neighbor_list.h"
#include "sim/particles.h"
#include "sim/state_archive.h"
#include "sim/walls.h"

namespace cratersim::sim {

namespace detail {
struct ForceSchedule;
}  // namespace detail

/// When the solver declares a run numerically failed (it then throws NumericalError).
struct StabilityLimits {
    double max_overlap_fraction = 0.3;  ///< overlap / smaller radius above this: blow-up
    double energy_growth_fraction = 0.5;  ///< E - E_min > this x (kinetic + elastic at E_min): blow-up
    double energy_floor_j = 1e-15;  ///< per particle, added to the growth allowance
    int check_interval_steps = 50;  ///< checks every this many steps
};

/// Sleeping grains (sim/README.md, "Sleeping grains"). A grain falls asleep when it has been quiet
/// (speed and |omega| R below `speed_m_s`, and, when `drift_m` > 0, within `drift_m` of where its
/// quiet steps began) for `hold_s`, and so has every body it touches; it is
/// then held at rest (v = omega = 0) and costs nothing: it is not integrated, and a contact between
/// two sleepers is neither listed nor evaluated (its history is kept). The sleepers near an awake
/// body (the halo) are listed and their forces evaluated; one wakes, in the same step, when a
/// moving body touches it, or when its contact force has changed from the one it fell asleep with
/// enough to set it moving: the impulse of the change, J = sum of (F - F_asleep) dt forgotten over
/// a memory tau, exceeds m v_wake. A short push wakes it when it would have set it moving faster
/// than v_wake; a lasting one when it exceeds `wake_force_fraction` m g (tau = v_wake / (that g)).
/// A grain that wakes wakes the sleepers within `wake_shell_m` of its surface. Walls never wake
/// anything by themselves.
struct SleepSettings {
    bool enabled = false;
    double speed_m_s = 0.0;  ///< quiet below this speed (and |omega| R below it)
    double hold_s = 0.0;  ///< quiet this long, with every body it touches, to fall asleep
    /// > 0: quiet also means within this distance of where the quiet steps began, so that a grain
    /// shaken in place by an elastic wave (fast, but going nowhere) can sleep while one creeping
    /// at the same speed cannot; 0: the speed alone
    double drift_m = 0.0;
    double wake_speed_m_s = 0.0;  ///< wakes when the force change's impulse / m exceeds this; 0: speed_m_s
    double wake_force_fraction = 1.0;  ///< ...or a lasting force change exceeds this x m g
    double wake_shell_m = 0.0;  ///< a waking grain wakes the sleepers within this surface gap
    double halo_m =
        0.0;  ///< sleepers within the list cutoff plus this of an awake body are listed; 0: the largest grain diameter
    int check_interval_steps = 0;  ///< sleep decisions every this many steps; 0: the hold time / 8
    /// false: sleepers never wake; they are fixed bodies (a tiled bed's interior, at rest in the
    /// contacts of its periodic block, while the band along the wall relaxes against it).
    bool wake = true;
};

struct SolverConfig {
    ContactTable contacts;  ///< the law (contacts.model()) and its coefficients per pair of types
    std::vector<Wall> walls;
    Eigen::Vector3d gravity_m_s2{0.0, 9.81, 0.0};  ///< +g y: y points down
    double dt_s = 0.0;
    /// Verlet skin (with adaptive_skin: the smallest); 0: 0.1 x the smallest diameter.
    double skin_m = 0.0;
    /// The skin follows the grains' speed (sim/README.md, "Thread scaling": the adaptive skin): at
    /// each full rebuild it is set so that the fastest grain's travel would take kSkinTargetSteps
    /// steps to trigger the next, between skin_m and skin_max_m; false: skin_m always.
    bool adaptive_skin = true;
    double skin_max_m = 0.0;  ///< the largest adaptive skin; 0: 5 x skin_m
    /// Isolated grains (sim/README.md, "Isolated grains"): a grain that at a full rebuild is far
    /// from every other body (ejecta in flight) triggers the next one by its own clearance, not by
    /// half the skin (the adaptive skin still follows it). No contact is missed either way; the
    /// rebuilds come at other steps, so results move by round-off (the particles' order).
    /// CRATERSIM_ISOLATED_GRAINS=off in the environment turns it off for a whole process.
    bool isolated_grains = true;
    double large_radius_factor = 2.0;  ///< radius above this x the median: own neighbour lists
    int threads = 0;  ///< OpenMP threads; 0: all available
    /// Fewer particles than this (awake and listed, with sleeping): loops run on one thread (thread
    /// start-up and barriers would cost more than the work). Results do not depend on it: they are
    /// thread-count independent.
    std::size_t parallel_min_particles = 2048;
    StabilityLimits stability;
    double reference_speed_m_s = 0.0;  ///< for the Hertz times reported; 0: max(1 m/s, 2 max |v|)
    /// The scalar distance pass even where the CPU has AVX-512 (the same bits, slower: for
    /// comparisons and tests; CRATERSIM_SIMD=scalar does it for a whole process).
    bool scalar_distance_pass = false;
    SleepSettings sleep;
};

/// Time scales of one pair of contact types present in a run.
struct PairTimeScales {
    std::string pair;  ///< e.g. "grain-wall"
    double rayleigh_time_s = 0.0;  ///< smallest T_R of the two bodies (walls excluded)
    double hertz_time_s = 0.0;  ///< Hertz duration at reference_speed_m_s, mean radii and masses
    double reference_speed_m_s = 0.0;
};

/// Mechanical energy, in J. potential_j = -sum m g . x (relative to the frame origin).
struct Energy {
    double kinetic_j = 0.0;
    double potential_j = 0.0;
    double elastic_j = 0.0;  ///< Hertz + tangential (+ EPSD2 rolling) springs
    double total_j() const { return kinetic_j + potential_j + elastic_j; }
};

struct SolverStats {
    std::uint64_t steps = 0;
    std::uint64_t full_rebuilds = 0;
    std::uint64_t large_rebuilds = 0;
    double max_overlap_fraction = 0.0;  ///< largest seen at the stability checks
    // Sleeping grains (all 0 when sleeping is off).
    std::size_t awake_grains = 0;  ///< small particles awake now (all of them without sleeping)
    std::size_t listed_sleepers = 0;  ///< sleepers in the lists (the halo around awake bodies)
    std::uint64_t wakes = 0;  ///< grains woken so far...
    std::uint64_t wakes_by_force = 0;  ///< ...of which by their force change...
    std::uint64_t wakes_by_touch = 0;  ///< ...by the touch of a moving body (the rest: in a shell)
    std::uint64_t sleeps = 0;  ///< grains that fell asleep so far
};

class Solver {
public:
    using Callback = std::function<void(Solver&)>;

    /// \throws LogicError for an inconsistent configuration (dt, missing pair coefficients...): the
    /// configuration is made by code from a validated scene.
    Solver(SolverConfig config, Particles particles);
    Solver(Solver&&) noexcept;
    ~Solver();

    /// Advances n steps of dt. \throws NumericalError naming the cause and a stable dt.
    void step(std::uint64_t n = 1);
    /// Calls `callback` after every `every` steps (within step()).
    void on_step(Callback callback, std::uint64_t every = 1);

    const Particles& particles() const { return particles_; }
    /// Write access for scenarios (launch a projectile, delete grains...): lists (keeping the
    /// contact history of particles that remain), forces and the energy reference are rebuilt
    /// before the next step.
    Particles& modify_particles();
    /// Write access to positions, velocities and angular velocities between steps without the set-up
    /// of modify_particles() (lists, contact history and the force schedule stay as they are): for
    /// particles driven from outside (the periodic images of a bed block). Each may move only a
    /// small fraction of the skin per step; the solver rebuilds its lists at skin/2 as always.
    Particles& kinematics() { return particles_; }
    /// Current index of the particle with stable id `id` (the store is re-sorted by cell).
    ParticleIndex index_of(std::uint32_t id) const { return lists_.index_of(id); }

    double time_s() const { return time_s_; }
    std::uint64_t step_count() const { return step_; }
    const SolverConfig& config() const { return config_; }
    int threads() const { return threads_; }
    const std::vector<PairTimeScales>& time_scales() const { return time_scales_; }
    /// The smallest Rayleigh time among the particles, in s.
    double min_rayleigh_time_s() const { return min_rayleigh_s_; }
    /// Time scales as a report (one child per pair), printed by commands at start.
    Report time_scales_report() const;
    Energy energy() const;
    SolverStats stats() const;
    /// Bytes of particle arrays, lists, history and per-contact buffers.
    std::size_t memory_bytes() const;
    /// The contacts with history of the small particles (grain pairs and grain-wall), by particle
    /// id: the listed ones and the frozen ones of sleepers; the large particles' are left out. What
    /// a prepared bed hands to the impact run (sim/README.md, "The bed's contacts").
    ContactField contact_history() const;
    /// Takes contacts by particle id (ContactField's grain indices read as ids: a bed's grains
    /// have ids 0..N-1 in the impact run) as if they had been carried: the lists are rebuilt and
    /// the forces taken with them at once. Contacts of particles not present, or no longer
    /// touching, are dropped as at any rebuild. \throws LogicError for a width other than the law's.
    void seed_contact_history(const ContactField& contacts);
    /// Sleeping grains: puts to sleep at once every small particle that is quiet and touches only
    /// quiet bodies, as if each had been quiet for the hold time (for a bed known to be settled).
    /// Returns how many fell asleep. No effect when sleeping is off.
    std::size_t sleep_quiet_grains();
    /// Sleeping grains: every sleeping small particle whose position `hold` picks is held asleep
    /// for good (Particles::kHeld): nothing wakes it, it is a fixed body to the grains that touch
    /// it and costs nothing beyond their contacts. Returns how many are held (0 when sleeping is
    /// off). The lists are unchanged: a held grain was asleep already.
    std::size_t hold_sleepers(const std::function<bool(const Eigen::Vector3d&)>& hold);
    /// The held grains whose position `release` picks become sleepers again, as if they had just
    /// fallen asleep (their wake reference taken at their next force evaluation): touch and force
    /// change wake them from then on. Returns how many. The lists are unchanged (asleep either way).
    std::size_t release_held(const std::function<bool(const Eigen::Vector3d&)>& release);
    /// Small particles awake now (without sleeping: all of them).
    std::size_t awake_grains() const;
    /// Small particles held asleep for good (hold_sleepers).
    std::size_t held_grains() const;
    const NeighborLists& neighbor_lists() const { return lists_; }

    /// Appends the whole evolving state (particles with their last forces, lists, contact history,
    /// step, time, stability monitor) to `out`. A solver of the same configuration that loads it
    /// continues bit for bit as this one would, for any thread count.
    void save_state(StateWriter& out) const;
    /// Replaces this solver's state with one saved by save_state.
    /// \throws InputError when the state is truncated or was saved by a different layout.
    void load_state(StateReader& in);

private:
    template <class Archive>
    void serialize_state(Archive& a);
    void setup();
    /// Whether the passes of a step run on the team: set by partition_rows() from the rows the
    /// force pass works on (the active block and the large bodies), not from every particle.
    bool parallel() const { return parallel_; }
    void rebuild_lists();
    void partition_rows();
    /// First half kick and drift, in parts: the per-thread maxima sized (drift_begin), the active
    /// block's rows (drift_rows: orphaned worksharing, run by every thread of the enclosing team,
    /// each keeping its largest displacement apart), then the large particles and the largest
    /// displacement since the last rebuild (drift_large, one thread).
    void drift_begin();
    void drift_rows();
    NeighborLists::Displacement drift_large();
    /// What the lists need after a drift with displacement `d` (skin: the lists' skin before it):
    /// nothing; the large bodies' lists; a full rebuild (at half the skin, or a large body past
    /// its halo); a full rebuild with a smaller skin (the grains have slowed); or the step fails
    /// (a non-finite position, a jump of over 9.5 skins).
    enum class ListAction { None, Large, Full, Shrink, Fail };
    ListAction list_action(const NeighborLists::Displacement& d, double skin) const;
    /// A step's drift, force pass and (`in_team`) wake scan on one team, one fork-join, where the
    /// lists need nothing (returns None); otherwise, with the drift done and `d` set, the action
    /// the caller takes before the force pass (what one thread does between them).
    ListAction step_on_one_team(double skin, NeighborLists::Displacement& d, const std::function<void()>* in_team);
    /// Forces and torques; `step`: also updates the contact history and gives the second half kick
    /// (the passes of solver.cpp's ForcePass, for the configured law).
    void compute_forces(bool step, const std::function<void()>* in_team = nullptr);
    void check_stability();
    bool sleeping() const { return config_.sleep.enabled; }
    /// A large particle has moved beyond the sleepers listed around it (sleeping only).
    bool large_left_halo(const NeighborLists::Displacement& d) const;
    /// The wake pass, which wakes the listed sleepers a step has disturbed (sleeping only), in three
    /// parts, so that its scans need no fork-join of their own: the large bodies' touches (before
    /// the force pass), the listed sleepers' force test and the touch test (orphaned worksharing,
    /// run by the force pass's team after its barrier), the union and the waking (after it).
    void wake_begin();
    void wake_scan();
    void wake_end();
    /// Puts to sleep the grains quiet for the hold time among quiet bodies (sleeping only).
    std::size_t sleep_pass();
    /// The frozen sum of each listed sleeper of `sleepers`: its contacts with sleepers and walls
    /// (sleeping only), shared by the team when there are many.
    void frozen_sums(const std::vector<std::uint32_t>& sleepers);
    template <class Law>
    void frozen_sum_t(std::size_t i);
    /// Freezes or thaws the pairs of grains that changed state, and retakes the sums concerned.
    void refreeze(const std::vector<std::uint32_t>& changed);
    [[noreturn]] void fail(const std::string& cause) const;
    /// An overlap above the limit at a resolved dt with no energy gained: physics, not numerics.
    [[noreturn]] void fail_overlap(const std::string& cause) const;
    struct Measure {
        Energy energy;
        double max_overlap_fraction = 0.0;
        std::uint32_t id_a = 0, id_b = 0;  ///< ids of the worst pair (id_b = UINT32_MAX: a wall)
    };
    Measure measure() const;
    /// Particles the step touches: the active block [0, active) and the large ones.
    std::size_t active() const { return lists_.active_count(); }

    const SolverConfig config_;
    Particles particles_;
    NeighborLists lists_;
    int threads_ = 1;
    bool parallel_ = false;  ///< see parallel()
    double time_s_ = 0.0;
    std::uint64_t step_ = 0;
    bool dirty_ = true;
    std::size_t lists_initialized_for_ = static_cast<std::size_t>(-1);
    /// The force schedule: the split of the contacts over threads and the per-pair values derived
    /// at every partition (sim/detail/force_schedule.h; redone by partition_rows()).
    std::unique_ptr<detail::ForceSchedule> sched_;
    bool uniform_small_type_ = false;  ///< every small particle has the same type (derived)
    bool uniform_type_known_ = false;  ///< with sleeping, derived once (an O(bed) scan)
    mutable std::vector<double> row_energy_, row_ratio_;
    Callback callback_;
    std::uint64_t callback_every_ = 1;
    std::vector<PairTimeScales> time_scales_;
    double min_rayleigh_s_ = 0.0;
    std::string min_rayleigh_pair_;
    // Energy monitor.
    bool have_reference_ = false;
    double energy_min_j_ = 0.0, energy_scale_j_ = 0.0;
    double max_overlap_seen_ = 0.0;
    double last_max_speed_m_s_ = 0.0;
    // Sleeping grains.
    std::uint32_t sleep_hold_steps_ = 0;
    std::uint64_t sleep_check_every_ = 1;
    double sleep_speed2_ = 0.0;  ///< squared quiet speed
    double sleep_drift2_ = 0.0;  ///< squared quiet drift (0: none)
    double wake_speed_m_s_ = 0.0;  ///< the wake impulse per unit mass
    double wake_memory_s_ = 0.0, wake_decay_ = 1.0;
    bool need_rebuild_ = false;  ///< grains changed state: rebuild before the next step
    std::size_t sleepers_since_rebuild_ = 0;
    std::uint64_t last_rebuild_step_ = 0;
    static constexpr std::uint64_t kTransitionRebuildSteps = 16;
    /// The adaptive skin's aim: this many steps between full rebuilds at the fastest grain's speed.
    static constexpr double kSkinTargetSteps = 32.0;
    /// The skin for the next full rebuild, from the largest squared displacement `moved2` over the
    /// `steps` steps since the last one (a function of the state alone: the same for any thread
    /// count, and after a resume).
    double adapted_skin(double moved2, std::uint64_t steps) const;
    /// SolverConfig::isolated_grains, unless CRATERSIM_ISOLATED_GRAINS=off.
    bool isolated_grains() const;
    /// The squared displacement the adaptive skin follows: the largest of any small particle.
    static double skin_moved2(const NeighborLists::Displacement& d);
    Eigen::Matrix3Xd large_full_ref_;  ///< large particles' positions at the last full rebuild
    double large_halo_m_ = 0.0;
    std::vector<std::uint32_t> halo_;  ///< sleepers listed at the last partition_rows() (checkpointed)
    std::vector<std::uint32_t> woken_, sleepers_, affected_;  ///< scratch of the wake and sleep passes
    std::vector<std::vector<std::uint32_t>> woken_by_thread_;  ///< the wake pass's candidates, per thread
    std::vector<std::uint64_t> wake_counts_;  ///< per thread: wakes by force, by touch (the wake scan's)
    /// What one thread's rows of the drift pass found (drift_rows; drift_large reduces them into a
    /// NeighborLists::Displacement).
    struct DriftRows {
        double small_m2 = 0.0;  ///< the largest squared displacement (isolated grains apart)
        double isolated_m = 0.0;  ///< an isolated grain's largest displacement
        double isolated_slack_m = HUGE_VAL;  ///< the least clearance left to an isolated grain
        bool bad = false;  ///< a non-finite displacement seen
    };
    std::vector<DriftRows> drift_by_thread_;
    std::vector<double> frozen_ft_;  ///< per listed sleeper: force and torque of its frozen contacts
    std::vector<std::uint8_t> blocked_;  ///< scratch of the sleep pass
    std::uint64_t wakes_ = 0, sleeps_ = 0;
    std::uint64_t wakes_by_force_ = 0, wakes_by_touch_ = 0;
};

}  // namespace cratersim::sim
