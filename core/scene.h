// SPDX-License-Identifier: MIT
// The scene: everything that determines a run, read from TOML, resolved against the paper's
// defaults (datasets/defaults/paper.toml) and validated. Frame and units: docs/frame.md, sections 1-3
// (SI; x along the impact, y down, z = x cross y; degrees only in `*_deg` keys).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/contact_models.h"
#include "core/material.h"
#include "core/report.h"

namespace cratersim {

using Vec3 = std::array<double, 3>;

/// Coefficients of one kind of contact (paper, table III).
struct ContactCoefficients {
    double restitution = 0.0;  ///< e, in (0, 1]
    double friction = 0.0;  ///< Coulomb mu, >= 0
    double rolling_friction = 0.0;  ///< mu_r, >= 0
    bool operator==(const ContactCoefficients&) const = default;
};

/// How a bed is prepared: poured whole (the paper's protocol in the container), or a periodic
/// block prepared by that protocol and tiled to the container (large beds); auto: tiled when the
/// container is at least 3 tile widths across.
enum class BedMethod { Auto, Poured, Tiled };
/// How a tiled bed comes to rest after the tiling (sim/README.md, "Tiled beds"): only the band along
/// the wall relaxes, against the interior held fixed; or the whole bed, the interior free to wake;
/// auto: the whole bed up to kWholeRelaxMaxGrains grains (estimated from the scene), else the band.
enum class TiledRelax { Auto, Band, Whole };
/// The largest tiled bed (grains, estimated) that `bed.tiled_relax = "auto"` relaxes whole.
inline constexpr double kWholeRelaxMaxGrains = 300000.0;

/// The granular bed and its preparation protocol (paper, section II).
struct BedSpec {
    double diameter_m = 0.0;  ///< container (cylinder) inner diameter
    double height_m = 0.0;  ///< h_bed: grains above are deleted after settling
    double packing_fraction = 0.0;  ///< target phi, in (0.50, 0.66)
    std::string wall_material;
    std::optional<double> settling_friction;  ///< grain-grain mu while settling; unset: calibrated from phi
    double settle_kinetic_energy_j = 0.0;  ///< settled when the mean kinetic energy per grain is below this
    double relax_time_s = 0.0;  ///< relaxation after the flat cut
    double repose_angle_deg = 0.0;  ///< macroscopic friction mu_rep = tan(angle), for the Uehara law
    BedMethod method = BedMethod::Auto;
    double tile_width_m = 0.0;  ///< side of the periodic block of a tiled bed
    TiledRelax tiled_relax = TiledRelax::Auto;  ///< how a tiled bed comes to rest
    /// diameter_m / height_m = "auto" in the scene: sized from the impact (estimate_bed_size);
    /// the numbers above then hold the chosen size.
    bool diameter_auto = false;
    bool height_auto = false;
    double wall_margin_diameters = 0.0;  ///< auto sizing: estimated crater edge to wall, in <d>
    double floor_margin_diameters = 0.0;  ///< auto sizing: projectile's estimated lowest point to floor, in <d>
    /// Auto sizing and the live region: the wall (or the held far bed) at least this many projectile
    /// diameters from the projectile's estimated path, whatever the crater's size (0: off).
    double wall_distance_projectile_diameters = 0.0;
    bool operator==(const BedSpec&) const = default;
};

/// Grain material and size distribution (paper, table I).
struct GrainSpec {
    std::string material;
    std::vector<double> diameters_m;  ///< discrete diameters
    std::vector<double> number_weights;  ///< relative number of grains of each diameter (any scale)

    /// Number fractions (weights normalised to sum 1).
    std::vector<double> number_fractions() const;
    /// Number-mean diameter, in m.
    double mean_diameter_m() const;
    /// Mean grain volume, in m^3.
    double mean_volume_m3() const;
    double min_diameter_m() const;
    double max_diameter_m() const;
    bool operator==(const GrainSpec&) const = default;
};

struct ProjectileSpec {
    std::string material;
    double diameter_m = 0.0;  ///< D_p
    bool operator==(const ProjectileSpec&) const = default;
};

/// Named spin components of the paper: transverse (omega_z), vertical (omega_y), along the impact
/// direction (omega_xy, i.e. omega_xy (cos a, sin a, 0)); or a full vector.
enum class SpinAxis { Vector, Transverse, Vertical, ImpactDirection };

struct SpinSpec {
    SpinAxis axis = SpinAxis::Vector;
    Vec3 vector_rad_s{0.0, 0.0, 0.0};  ///< used when axis == Vector
    std::optional<double> rate_rad_s;  ///< signed component, for a named axis
    std::optional<double> nu;  ///< signed normalised spin |omega| d / V_p, for a named axis
    bool operator==(const SpinSpec&) const = default;
};

struct ImpactSpec {
    double alpha_deg = 0.0;  ///< impact angle from the horizontal, in (0, 90]
    std::optional<double> speed_m_s;  ///< V_p; exactly one of speed and fall height is set
    std::optional<double> fall_height_m;  ///< h, V_p = sqrt(2 g h)
    std::array<double, 2> point_m{0.0, 0.0};  ///< impact point (x, z) on the surface
    SpinSpec spin;
    bool operator==(const ImpactSpec&) const = default;
};

struct RunSpec {
    double dt_s = 0.0;
    double end_time_s = 0.0;  ///< time cap
    double rest_speed_m_s = 0.0;  ///< projectile at rest below this speed...
    double rest_grain_speed_m_s = 0.0;  ///< ...and every grain slower than this...
    double rest_hold_s = 0.0;  ///< ...held this long
    /// Grains that matter for rest: within this x the Uehara crater diameter (at least 2 D_p) of
    /// the projectile's path, or flying to land there; faster grains elsewhere are reported as
    /// stragglers, not waited for.
    double rest_region_factor = 0.0;
    int threads = 0;  ///< OpenMP threads, 0 = all cores
    std::uint64_t seed = 0;
    int trajectory_every_steps = 0;  ///< trajectory sample interval
    double checkpoint_interval_s = 0.0;  ///< wall-clock seconds between checkpoints; 0 = none
    // Sleeping grains (sim/README.md): grains at rest among grains at rest cost nothing.
    bool sleeping = false;
    double sleep_speed_factor = 0.0;  ///< quiet below this x sqrt(g <d>) (speed and |omega| R)
    double sleep_hold_s = 0.0;  ///< quiet this long, with every body it touches, to fall asleep
    double sleep_drift_diameters = 0.0;  ///< > 0: quiet also means within this x <d> of where the quiet began
    double wake_speed_factor = 0.0;  ///< wakes when its force change would have set it moving this x the sleep speed...
    double wake_force_factor = 0.0;  ///< ...or a lasting force change exceeds this x its weight m g
    double wake_shell_diameters = 0.0;  ///< a waking grain wakes the sleepers within this x <d> of its surface
    /// With sleeping: the grains outside the live region (live_region()) start asleep and never
    /// wake (fixed bodies): the bed beyond what the impact needs costs nothing.
    bool hold_far_bed = false;
    /// With a held far bed: when the projectile travels further than the live region was sized for
    /// (its crater disk, the capsule radius about it, or its depth plus the floor margin reaching
    /// out), the region grows around it and the held grains inside become sleepers that can wake.
    bool grow_live_region = false;
    /// Overlap / smaller radius above which the run stops; 0: from the impact (the solver's 0.3, or
    /// 1.5 x the Hertz overlap of two small grains struck at (1 + e) V_p, whichever is larger).
    double max_overlap_fraction = 0.0;
    /// The sleep speed, in m/s: sleep_speed_factor sqrt(g <d>).
    double sleep_speed_m_s(double gravity_m_s2, double mean_diameter_m) const;
    bool operator==(const RunSpec&) const = default;
};

struct OutputSpec {
    std::string path;  ///< run file (relative to the working directory)
    double snapshot_interval_s = 0.0;  ///< grain snapshots every this long; 0 = none
    double map_cell_diameters = 0.0;  ///< the elevation map's cell edge, in mean grain diameters
    bool operator==(const OutputSpec&) const = default;
};

/// A fully resolved scene: every value set, every range checked. Members carry no defaults of
/// their own: the defaults are data, in datasets/defaults/paper.toml.
struct Scene {
    std::map<std::string, Material> materials;  ///< by name
    BedSpec bed;
    GrainSpec grains;
    ProjectileSpec projectile;
    ImpactSpec impact;
    NormalModel normal_model = NormalModel::Hertz;
    RollingModel rolling_model = RollingModel::None;
    /// V of the Hooke law's stiffness (contact.characteristic_velocity_m_s): set with normal_model
    /// "hooke" only
    std::optional<double> characteristic_velocity_m_s;
    ContactCoefficients grain_grain, grain_projectile, grain_wall, projectile_wall;
    RunSpec run;
    OutputSpec output;
    double gravity_m_s2 = 0.0;

    /// The files this scene was read from, outermost last (for messages; not compared).
    std::vector<std::string> sources;

    const Material& grain_material() const { return materials.at(grains.material); }
    const Material& projectile_material() const { return materials.at(projectile.material); }
    const Material& wall_material() const { return materials.at(bed.wall_material); }
    /// The contact law: the scene's normal and rolling sub-models (the other slots have one entry).
    ContactModel contact_model() const;

    /// Impact speed V_p, in m/s (from the speed or the fall height).
    double impact_speed_m_s() const;
    /// Impact velocity V_p (cos a, sin a, 0), in m/s.
    Vec3 impact_velocity_m_s() const;
    /// Initial angular velocity of the projectile, in rad/s, in the scene frame.
    Vec3 spin_rad_s() const;

    bool operator==(const Scene& o) const;
};

/// Numbers derived from a scene, printed by `cratersim check` and stored in run files.
struct SceneDerived {
    double impact_speed_m_s = 0.0;
    double fall_height_m = 0.0;  ///< h = V_p^2 / (2 g)
    double froude = 0.0;  ///< Fr = V_p^2 / (g D_p)
    Vec3 spin_rad_s{0, 0, 0};
    double spin_nu = 0.0;  ///< signed |omega| d / V_p (paper eq. 3)
    std::string spin_sense;  ///< plain words: topspin/backspin, clockwise seen from above...
    double rayleigh_time_grain_s = 0.0;  ///< at the smallest grain radius
    double rayleigh_time_projectile_s = 0.0;
    double rayleigh_time_critical_s = 0.0;  ///< the smallest: bounds the time step
    double dt_over_rayleigh = 0.0;
    double hertz_time_grain_grain_s = 0.0;  ///< mean grains, approach speed V_p
    double hertz_time_grain_projectile_s = 0.0;  ///< mean grain on projectile, approach speed V_p
    double expected_grain_count = 0.0;  ///< phi V_bed / <V_grain>
    double uehara_crater_diameter_m = 0.0;  ///< paper eq. 4 with H = h (penetration not yet known)
};

SceneDerived derive(const Scene& scene);

/// The container an impact needs (bed.diameter_m / height_m = "auto"), from documented estimates:
/// - crater: the Uehara et al. diameter D_c (paper eq. 4, SceneDerived);
/// - penetration: depth d of the projectile's lowest point, Uehara et al. (PRL 90, 194301, 2003):
///   d = (0.14 / mu_rep) (rho_p / rho_bulk)^(1/2) D_p^(2/3) H^(1/3), H = h + d, rho_bulk = phi rho_grain;
/// - downrange travel: a straight path at alpha down to that depth, t = d / tan(alpha) (long at low
///   alpha; the run flags a crater or projectile that reaches the wall band anyway).
/// The crater is held as a capsule: disks of radius rho = max(D_c, D_p) / 2 + wall margin, and at
/// least bed.wall_distance_projectile_diameters D_p (a rigid wall or held bed closer than that
/// stops a slow ball shallower), around the impact point and the end of the travel; the container
/// is the circle around it. An impact point
/// of (0, 0) moves upstream by t / 2 (the capsule centred); any other is kept and sized around.
/// Both sizes are rounded up to kBedSizeStep_m, so that nearby impacts share cached beds.
struct BedSizing {
    double crater_diameter_m = 0.0;  ///< D_c
    double penetration_m = 0.0;  ///< d (vertical, lowest point of the projectile)
    double travel_m = 0.0;  ///< t (downrange, +x)
    double wall_margin_m = 0.0;
    double floor_margin_m = 0.0;
    double crater_capsule_radius_m = 0.0;  ///< max(D_c, D_p) / 2 + wall margin: the crater's reach
    double capsule_radius_m = 0.0;  ///< rho: that, and at least the wall distance in D_p
    std::array<double, 2> point_m{0.0, 0.0};  ///< the impact point it sizes around
    double diameter_m = 0.0;  ///< the container that holds the capsule
    double height_m = 0.0;  ///< d + floor margin (at least D_p + 2 largest grains)
};
inline constexpr double kBedSizeStep_m = 0.005;
/// A bed size rounded up to the next kBedSizeStep_m (a size already on a step stays).
inline double step_up_bed_size(double m) { return std::ceil(m / kBedSizeStep_m - 1e-9) * kBedSizeStep_m; }
/// The wall band: packing next to a wall differs within a few grains (and a tiled bed relaxes a
/// band of 3 <d> along its wall): a crater or a projectile in the bed coming this close (in <d>)
/// to the wall is flagged by the run, with the diameter to use instead.
inline constexpr double kWallBandDiameters = 5.0;
/// The allowed elevation-map cell edges (output.map_cell_diameters), in mean grain diameters: d/16
/// to 4 d (a study sweeps it to where the crater's metrics fail; beyond d/2 it flags the map as coarse).
inline constexpr double kMinMapCellDiameters = 0.0625, kMaxMapCellDiameters = 4.0;

/// Sizes the container for `scene`'s impact (whatever its bed.diameter_m / height_m say).
BedSizing estimate_bed_size(const Scene& scene);

/// Whether `scene`'s container holds its impact as estimated (estimate_bed_size): the capsule of
/// the crater's reach (the crater disk and its wall margin, not the D_p floor of the wall distance:
/// a fixed container is checked for where its crater goes) from the scene's impact point to the end
/// of the estimated travel, inside the wall. Where it reaches past it, the crater is expected to meet the
/// wall: the impact point that centres the capsule (the auto container's placement) and the bed
/// diameter that would hold it where it is (`cratersim check` and the run say both).
struct ContainerFit {
    bool fits = true;
    double reach_m = 0.0;  ///< the capsule's farthest point from the container's axis
    double wall_radius_m = 0.0;  ///< bed.diameter_m / 2
    std::array<double, 2> centred_point_m{0.0, 0.0};  ///< the impact point that centres the capsule
    double centred_reach_m = 0.0;  ///< the capsule's reach from that point
    double diameter_m = 0.0;  ///< the container that holds the capsule from the scene's point
};
ContainerFit container_fit(const Scene& scene);
/// The warning for a scene whose container does not hold its impact (container_fit), naming the
/// keys to change; empty where it fits (an auto container always does: it is sized to).
std::string container_fit_warning(const Scene& scene, const std::string& scene_name);

/// The part of the bed an impact needs (run.hold_far_bed): the container that bed.diameter_m =
/// height_m = "auto" would choose for it (estimate_bed_size), placed around the scene's own impact
/// point (the capsule from the point to the end of the estimated travel, centred). Grains whose
/// centre lies outside it are held when the bed reaches beyond it by more than the wall band
/// (kWallBandDiameters <d>) sideways (`radial`) or downwards (`floor`); a thinner far bed is live.
struct LiveRegion {
    bool radial = false;  ///< the bed reaches beyond the live circle by more than the band
    bool floor = false;  ///< the bed is deeper than the live depth by more than the band
    std::array<double, 2> center_m{0.0, 0.0};  ///< (x, z) of the live circle's centre
    double diameter_m = 0.0;  ///< the live circle
    double height_m = 0.0;  ///< the live depth below the surface (y = 0)
    bool holds() const { return radial || floor; }
    /// Whether a grain centred at (x, y, z) lies in the held far bed.
    bool held(double x, double y, double z) const
    {
        return (radial && std::hypot(x - center_m[0], z - center_m[1]) > 0.5 * diameter_m) || (floor && y > height_m);
    }
};
/// `scene`'s live region (whatever run.hold_far_bed says; holds() false where nothing is held).
LiveRegion live_region(const Scene& scene);
/// `region` grown to hold a disk of `radius_m` about `point_m` (x, z) and a depth of `depth_m`
/// (run.grow_live_region: the projectile travelled further than the estimate): the smallest circle
/// around the old one and the disk, and the deeper of the two floors; where both already fit,
/// `region` itself. The hold flags are set again as live_region() sets them (a region grown past
/// the bed holds nothing more on that side).
LiveRegion grown_live_region(const Scene& scene, const LiveRegion& region, std::array<double, 2> point_m,
                             double radius_m, double depth_m);
/// Whether a run of `scene` holds part of its bed (run.hold_far_bed with sleeping on, and a live
/// region smaller than the bed).
bool holds_far_bed(const Scene& scene);
/// The same for `scene`'s live region `region` (live_region(scene)), already derived.
bool holds_far_bed(const Scene& scene, const LiveRegion& region);
/// Whether `scene` asks to hold its far bed (run.hold_far_bed, a live region smaller than the bed)
/// but holds nothing, sleeping being off: `cratersim check` and the run say so.
bool far_bed_hold_needs_sleeping(const Scene& scene);
/// The grains a run of `scene` may move: the expected grain count times the live region's share of
/// the bed's volume where the far bed is held, else the whole expected count.
double live_grain_estimate(const Scene& scene);

/// Reads, resolves and validates a scene file. Resolution order: the embedded paper defaults,
/// then each file of the scene's top-level `include = [...]` (relative to the scene's folder, else
/// an embedded datasets/ path), then the scene itself; later values win.
/// \throws InputError listing every problem, one line each (file:line: key = value: reason), also
///         for a file (or include) that cannot be read: missing, a folder, a device, a symbolic
///         link loop, larger than kMaxSceneFileBytes (core/input_file.h), or an include cycle.
Scene load_scene(const std::string& path);

/// Same as load_scene for TOML text; `name` is used in messages and to resolve includes
/// (relative to its folder). Use name "<default>" for the embedded default scene.
Scene load_scene_text(const std::string& text, const std::string& name);

/// The embedded default scene (datasets/scenes/default.toml).
Scene load_default_scene();

/// The resolved scene as TOML, every key written; load_scene_text(to_toml(s)) == s.
std::string to_toml(const Scene& scene);

/// The resolved scene as a report tree (sections as children), for `--json` output.
Report scene_report(const Scene& scene);

/// The derived numbers as a report, keys with SI unit suffixes.
Report derived_report(const SceneDerived& d);

const char* to_string(BedMethod m);
const char* to_string(TiledRelax m);
const char* to_string(SpinAxis a);

}  // namespace cratersim
