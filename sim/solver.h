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

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/report.h"
#include "core/scene.h"
#include "sim/contact_model.h"
#include "sim/detail/distance_pass.h"
#include "sim/neighbor_list.h"
#include "sim/particles.h"
#include "sim/state_archive.h"
#include "sim/walls.h"

namespace cratersim::sim {

/// When the solver declares a run numerically failed (it then throws NumericalError).
struct StabilityLimits {
    double max_overlap_fraction = 0.3;   ///< overlap / smaller radius above this: blow-up
    double energy_growth_fraction = 0.5; ///< E - E_min > this x (kinetic + elastic at E_min): blow-up
    double energy_floor_j = 1e-15;       ///< per particle, added to the growth allowance
    int check_interval_steps = 50;       ///< checks every this many steps
};

struct SolverConfig {
    ContactTable contacts;
    RollingModel rolling_model = RollingModel::None;
    std::vector<Wall> walls;
    Eigen::Vector3d gravity_m_s2{0.0, 9.81, 0.0};  ///< +g y: y points down
    double dt_s = 0.0;
    double skin_m = 0.0;              ///< Verlet skin; 0: 0.1 x the smallest diameter
    double large_radius_factor = 2.0; ///< radius above this x the median: own neighbour lists
    int threads = 0;                  ///< OpenMP threads; 0: all available
    /// Fewer particles than this: loops run on one thread (thread start-up and barriers would cost
    /// more than the work). Results do not depend on it: they are thread-count independent.
    std::size_t parallel_min_particles = 2048;
    StabilityLimits stability;
    double reference_speed_m_s = 0.0; ///< for the Hertz times reported; 0: max(1 m/s, 2 max |v|)
    /// The scalar distance pass even where the CPU has AVX-512 (the same bits, slower: for
    /// comparisons and tests; CRATERSIM_SIMD=scalar does it for a whole process).
    bool scalar_distance_pass = false;
};

/// Time scales of one pair of contact types present in a run.
struct PairTimeScales {
    std::string pair;             ///< e.g. "grain-wall"
    double rayleigh_time_s = 0.0; ///< smallest T_R of the two bodies (walls excluded)
    double hertz_time_s = 0.0;    ///< Hertz duration at reference_speed_m_s, mean radii and masses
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
};

class Solver {
public:
    using Callback = std::function<void(Solver&)>;

    /// \throws InputError for an inconsistent configuration (dt, missing pair coefficients...).
    Solver(SolverConfig config, Particles particles);

    /// Advances n steps of dt. \throws NumericalError naming the cause and a stable dt.
    void step(std::uint64_t n = 1);
    /// Calls `callback` after every `every` steps (within step()).
    void on_step(Callback callback, std::uint64_t every = 1);

    const Particles& particles() const { return particles_; }
    /// Write access for scenarios (launch a projectile, delete grains...): lists (keeping the
    /// contact history of particles that remain), forces and the energy reference are rebuilt
    /// before the next step.
    Particles& modify_particles();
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
    bool parallel() const;
    void rebuild_lists();
    void partition_rows();
    /// First half kick and drift; returns the largest displacement since the last rebuild.
    NeighborLists::Displacement initial_integrate();
    /// Forces and torques; `step`: also updates the contact history and gives the second half kick.
    void compute_forces(bool step);
    template <RollingModel kRolling, bool kStep>
    void compute_forces_t();
    void check_stability();
    [[noreturn]] void fail(const std::string& cause) const;
    struct Measure {
        Energy energy;
        double max_overlap_fraction = 0.0;
        std::uint32_t id_a = 0, id_b = 0;  ///< ids of the worst pair (id_b = UINT32_MAX: a wall)
    };
    Measure measure() const;

    const SolverConfig config_;
    Particles particles_;
    NeighborLists lists_;
    int threads_ = 1;
    double time_s_ = 0.0;
    std::uint64_t step_ = 0;
    bool dirty_ = true;
    std::size_t lists_initialized_for_ = static_cast<std::size_t>(-1);
    // Force schedule, redone at every full rebuild: the small particles are split into ranges of
    // rows [row_begin_[r], row_begin_[r + 1]), one per thread; a range writes only its own
    // particles. Pairs whose second body lies in a later range ("cross" pairs) are evaluated first
    // into slots (kSlot doubles: force on i, torque on i, torque on j, touching flag).
    static constexpr std::size_t kSlot = 10;
    static constexpr std::size_t kRangesPerThread = 8;
    struct CrossPair {
        std::uint32_t i, k;  ///< row and pair index
    };
    std::vector<std::size_t> row_begin_;
    std::vector<CrossPair> cross_;                 ///< in pair order
    std::vector<std::uint32_t> cross_in_offsets_;  ///< per range: [off[r], off[r + 1]) of cross_in_
    std::vector<std::uint32_t> cross_in_;          ///< cross_ indices whose j is in range r, in pair order
    std::vector<std::uint32_t> cross_fill_;        ///< scratch
    std::vector<double> cross_out_;                ///< kSlot per cross pair
    std::vector<double> large_out_;                ///< kSlot per large-list entry
    // Per pair: Zero guarantees a zero history, so that the force pass resets only the history of
    // pairs that have just separated. Derived from the history at every partition_rows() (nothing to
    // save). An enum rather than a char type: its stores do not alias every other object.
    using PairLive = detail::PairLive;
    std::vector<PairLive> pair_live_;
    // Per small pair, derived at every partition_rows() as pair_live_: its first body, R* and m*.
    std::vector<std::uint32_t> pair_row_;
    std::vector<double> pair_reff_, pair_meff_;
    detail::DistancePassFn distance_pass_ = nullptr;  ///< scalar or AVX-512 (the same bits)
    bool uniform_small_type_ = false;  ///< every small particle has the same type (derived)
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
};

}  // namespace cratersim::sim
