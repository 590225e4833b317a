// SPDX-License-Identifier: MIT
// The impact run: a prepared bed, the projectile launched just above the surface with V_p
// (cos a, sin a, 0) and its spin, stepped until the projectile is at rest with the bed quiet, or it
// leaves the domain or clearly rebounds away (the bed is then run on to rest without it), or the
// time cap. Records the trajectory every few steps and optional grain snapshots. Its whole state
// can be saved and loaded (checkpoints): a loaded run continues bit for bit.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/fields.h"
#include "core/report.h"
#include "core/scene.h"
#include "sim/solver.h"
#include "sim/state_archive.h"

namespace cratersim::sim {

/// Why the projectile's part of the run ended.
enum class ImpactEnd {
    Running,  ///< not ended yet
    Rest,  ///< projectile below run.rest_speed_m_s and every grain that matters (ImpactStatus) below run.rest_grain_speed_m_s, held run.rest_hold_s
    LeftDomain,  ///< above the surface, it reached the container's wall region (the modelled bed ends there)
    Rebounding,  ///< airborne after contact, moving up fast enough to rise Rebound::min_rise_dp D_p above the surface
    TimeCap,  ///< run.end_time_s reached first
};
/// "running", "rest", "left_domain", "rebounding", "time_cap".
const char* to_string(ImpactEnd e);

/// Criteria of "clearly rebounding away", in units of D_p. Documented in sim/README.md.
struct ReboundCriteria {
    double min_clearance_dp = 0.25;  ///< lowest point this far above the undisturbed surface...
    double min_rise_dp = 0.5;  ///< ...and moving up fast enough to rise this far above it
};

/// Where and how the projectile starts: on the ballistic path that reaches the surface (its
/// lowest point at y = 0) at the impact point with velocity V_p (cos a, sin a, 0), `gap_m` higher.
struct Launch {
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< centre at the start
    Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
    Eigen::Vector3d spin_rad_s = Eigen::Vector3d::Zero();
    Eigen::Vector3d contact_position_m = Eigen::Vector3d::Zero();  ///< centre when it reaches y = 0
    double gap_m = 0.0;  ///< height of the lowest point above the surface at the start
    double time_to_contact_s = 0.0;
};

/// The scene's sleeping-grain settings (run.sleeping and the thresholds beside it) in SI units.
SleepSettings scene_sleep_settings(const Scene& scene);

/// The launch of `scene`: gap half a mean grain diameter (less when the vertical speed is too
/// small to climb back that high, so that the path exists).
Launch scene_launch(const Scene& scene);

/// Progress and state after the last sample.
struct ImpactStatus {
    double time_s = 0.0;
    std::uint64_t steps = 0;
    bool projectile_active = true;  ///< false once it left or rebounded (it is then parked)
    bool contacted = false;  ///< its lowest point has reached y = 0
    Eigen::Vector3d projectile_position_m = Eigen::Vector3d::Zero();
    double projectile_speed_m_s = 0.0;
    double max_grain_speed_m_s = 0.0;
    Eigen::Vector3d fastest_grain_position_m = Eigen::Vector3d::Zero();  ///< where that grain is
    /// The fastest grain that matters for the crater: within the rest region (run.rest_region_factor
    /// Uehara crater diameters of the projectile's path, at least 2 D_p, and out of the wall band of
    /// kWallBandDiameters <d>) or flying to land in it.
    double max_region_grain_speed_m_s = 0.0;
    std::size_t stragglers = 0;  ///< grains outside it moving faster than run.rest_grain_speed_m_s
    double straggler_max_speed_m_s = 0.0;
    double straggler_mean_radius_m = 0.0;  ///< their mean distance from the container's axis
    double rest_held_s = 0.0;  ///< how long the rest criterion has held
    ImpactEnd projectile_end = ImpactEnd::Running;  ///< why the projectile's tracking ended
    bool finished = false;  ///< the whole run is over (bed at rest too, or the cap)
    ImpactEnd run_end = ImpactEnd::Running;  ///< what ended the run: rest or time_cap
    bool reached_wall_in_bed = false;  ///< it met the wall region inside the bed: the bed is too small
};

/// A growth of the live region (run.grow_live_region): when, what it became, what it released.
struct LiveGrowth {
    double time_s = 0.0;
    Eigen::Vector3d projectile_m = Eigen::Vector3d::Zero();  ///< where the projectile was
    std::array<double, 2> center_m{0.0, 0.0};  ///< the grown circle's (x, z)
    double diameter_m = 0.0;
    double height_m = 0.0;
    std::uint64_t released = 0;  ///< held grains inside it that became sleepers
};

class ImpactRun {
public:
    /// Builds the solver on `bed` (grains only, ids 0..N-1 in field order) plus the projectile
    /// (id N) at scene_launch(scene), its grains' contacts starting from `contacts` (the prepared
    /// bed's, with their history: sim/README.md, "The bed's contacts"; empty: every contact starts
    /// unloaded tangentially). \throws InputError for an inconsistent scene or bed, or contacts of
    /// another contact law or bed.
    ImpactRun(const Scene& scene, const GrainField& bed, const ContactField& contacts = {});

    /// Advances by up to `samples` trajectory intervals (run.trajectory_every_steps steps each),
    /// stopping early when the run finishes. \throws NumericalError from the solver.
    void advance(std::uint64_t samples = 1);
    bool finished() const { return status_.finished; }
    const ImpactStatus& status() const { return status_; }

    /// Samples so far: the launch, then every run.trajectory_every_steps steps while the
    /// projectile is active (the last one where its tracking ended).
    Trajectory trajectory() const;
    /// Grain snapshots so far (every output.snapshot_interval_s, from the launch).
    const std::vector<GrainField>& snapshots() const { return snapshots_; }
    /// The grains now (without the projectile), in id order.
    GrainField grain_field() const;
    const Launch& launch() const { return launch_; }
    const Solver& solver() const { return solver_; }
    std::size_t grain_count() const { return grain_count_; }
    /// The time cap (run.end_time_s), in s.
    double end_time_s() const { return end_time_s_; }
    /// With sleeping grains: the grains awake at each trajectory sample (times in s); empty without.
    const std::vector<double>& awake_time_s() const { return awake_time_s_; }
    const std::vector<double>& awake_grains() const { return awake_grains_; }
    /// ...and the grains in the lists then (awake plus the sleepers around them: what a step costs).
    const std::vector<double>& listed_grains() const { return listed_grains_; }

    /// The run's state (solver, trajectory, snapshots, timers) for a checkpoint.
    void save(StateWriter& out) const;
    /// Half-width of the rest region around the projectile's path, in m.
    double rest_region_m() const { return rest_region_m_; }
    /// Grains of the far bed held at the start (run.hold_far_bed; 0 when nothing is held).
    std::size_t held_grains() const { return held_grains_; }
    /// The live region now: the scene's (core/scene.h live_region), whether or not anything was
    /// held, grown where the projectile went further than it was sized for (run.grow_live_region).
    const LiveRegion& live_region() const { return live_; }
    /// Each growth of the live region (run.grow_live_region), in order; empty when it never grew.
    const std::vector<LiveGrowth>& live_growths() const { return live_growths_; }
    /// Held grains released by those growths (sleepers that can wake since).
    std::size_t released_grains() const;

    /// Loads a state saved by save() from a run built on the same scene and bed.
    /// \throws InputError when it does not fit (other grain count, truncated, other layout).
    void load(StateReader& in);

private:
    void sample();
    void record_trajectory();
    void park_projectile(ImpactEnd why);
    void grow_live_region(const Eigen::Vector3d& projectile_m, double lowest_m);

    Scene scene_;
    Launch launch_;
    std::size_t grain_count_ = 0;
    Solver solver_;
    ReboundCriteria rebound_;
    double end_time_s_ = 0.0;
    double sample_dt_s_ = 0.0;
    double next_snapshot_s_ = 0.0;
    ImpactStatus status_;
    Trajectory trajectory_;
    std::vector<GrainField> snapshots_;
    std::vector<double> awake_time_s_, awake_grains_, listed_grains_;
    double rest_region_m_ = 0.0;
    LiveRegion live_;
    std::size_t held_grains_ = 0;
    // run.grow_live_region: the projectile's crater disk (the capsule radius the region was sized
    // with) and its floor margin must stay inside; each growth adds the wall band beyond them.
    bool grow_live_ = false;
    double live_disk_m_ = 0.0, live_floor_margin_m_ = 0.0, live_step_m_ = 0.0;
    std::vector<LiveGrowth> live_growths_;
    Eigen::Vector2d path_end_ = Eigen::Vector2d::Zero();  ///< (x, z) of the projectile, last seen in the bed
};

}  // namespace cratersim::sim
