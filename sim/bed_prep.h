// SPDX-License-Identifier: MIT
// Granular bed preparation, the paper's protocol (section II): grains of the scene's size
// distribution inserted without overlaps above the container, falling and settling under a
// temporary grain-grain friction that sets the packing fraction, friction restored, grains above
// h_bed deleted, a short relaxation. The packing fraction is measured in a central probe region.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/scene.h"
#include "sim/packing.h"
#include "sim/particles.h"

namespace cratersim::sim {

// ---------------------------------------------------------------------------------------------
// Calibration: packing fraction obtained for a settling friction (datasets/calibration/).

/// Rows of the calibration table, in the order of the file: settling friction -> phi measured.
struct PackingCalibration {
    std::vector<double> friction;
    std::vector<double> phi;
    std::string source;  ///< where it was read from (for messages)
};

/// Embedded path of the table (relative to datasets/).
inline constexpr std::string_view kPackingCalibrationPath = "calibration/packing_fraction.csv";

/// Parses the CSV table: `#` comment lines, a header naming the columns `settling_friction` and
/// `phi` (others ignored), one row per friction. \throws InputError naming `name` and the line.
PackingCalibration parse_packing_calibration(std::string_view csv, const std::string& name);
/// The table embedded in the binary. \throws InputError when it is missing or malformed.
PackingCalibration load_packing_calibration();

/// How far beyond the table's phi range a request is still served (by the end row's friction):
/// the tolerance the calibration is meant to meet.
inline constexpr double kCalibrationSlack = 0.005;

/// The settling friction that gives `phi`, interpolated linearly between the table's rows (phi must
/// be monotone in friction); within kCalibrationSlack beyond either end, that end's friction.
/// \throws InputError when phi is further outside the table's range.
double settling_friction_for(const PackingCalibration& table, double phi);

// ---------------------------------------------------------------------------------------------
// Insertion

/// Grains on a jittered cubic grid of cells of side cell_factor x the largest diameter inside a
/// vertical cylinder, layer after layer upwards from the floor: one grain per cell, its centre
/// drawn uniformly where the grain stays inside its cell, so no two grains overlap by
/// construction (O(1) per grain, no trial and error). Sizes: exactly the requested proportions
/// (largest remainder) in a random order. Each grain gets a random velocity of up to
/// initial_speed_m_s per component.
struct InsertionSpec {
    double container_radius_m = 0.0;  ///< cylinder around the y axis
    /// When positive, a square box [-a, a) x [-a, a) in x and z instead of the cylinder (a periodic
    /// block: 2a must be a whole number of cells, so that the cells tile across its faces).
    double square_half_width_m = 0.0;
    double floor_y_m = 0.0;  ///< bottom plane (y down): grains at y < floor
    std::size_t grain_count = 0;
    std::vector<double> diameters_m;
    std::vector<double> number_weights;
    double density_kg_m3 = 0.0;
    TypeId type = 0;
    std::uint64_t seed = 1;
    double cell_factor = 1.05;
    double initial_speed_m_s = 0.05;
};

/// Deterministic for a given spec on any platform. \throws InputError for an empty distribution or
/// a container that holds no cell.
std::vector<Sphere> grid_insertion(const InsertionSpec& spec);

/// Exact counts per diameter for n grains (largest remainder of n x the number fractions).
std::vector<std::size_t> exact_counts(const std::vector<double>& number_weights, std::size_t n);

// ---------------------------------------------------------------------------------------------
// The protocol

/// Everything of the preparation that is not in the scene, resolved from it.
struct BedProtocol {
    double settling_friction = 0.0;  ///< grain-grain mu while settling
    bool friction_from_calibration = false;
    double dt_s = 0.0;  ///< time step of the preparation: max(run.dt_s, 0.15 T_R)
    std::size_t inserted_grains = 0;  ///< grains inserted (the cut removes the excess)
    double insertion_cell_factor = 1.05;  ///< InsertionSpec::cell_factor
    double insertion_speed_m_s = 0.05;  ///< InsertionSpec::initial_speed_m_s
    double max_stage_time_s = 4.0;  ///< simulated time cap of each settling stage
    double check_interval_s = 0.005;  ///< kinetic energy tested (and progress told) this often
    double probe_margin_diameters = 3.0;  ///< probe region this many mean diameters from walls,
        ///< surface and bottom
    double profile_slab_diameters = 1.0;  ///< slab thickness of the phi profile
    double surface_cell_diameters = 2.0;  ///< top surface: highest grain top per cell of this side
    /// bumped whenever the protocol's code changes its beds (2: the bed's contacts and their history
    /// kept in the bed file)
    int version = 2;
    // Tiled beds (prepare_tiled_bed).
    BedMethod method = BedMethod::Poured;  ///< resolved: never Auto
    double tile_width_m = 0.0;  ///< the periodic block's side: a whole number of insertion cells
    std::size_t block_inserted_grains = 0;  ///< grains inserted in the block
    double wall_band_diameters = 3.0;  ///< grains this close to the wall relax awake after the tiling
    /// Sleeping during that relaxation: the protocol's own thresholds (RunSpec's meaning), not the
    /// scene's run.* ones, so that a bed does not depend on how its impacts are run.
    double relax_sleep_speed_factor = 0.1;
    double relax_sleep_hold_s = 0.002;
    double relax_wake_speed_factor = 2.0;
    double relax_wake_force_factor = 5.0;
    /// true (bed.tiled_relax resolved to "whole"): the tiled interior may wake during that
    /// relaxation, which then goes on until the whole bed is at rest, and the thresholds are
    /// strict (kWhole* below); false ("band"): the interior is pinned, a fixed body
    bool relax_interior_wakes = false;
    /// the block's last relaxation lasts at least this long (and bed.relax_time_s): "whole" only
    double block_rest_time_s = 0.0;
    /// bumped whenever the tiling's code changes its beds (2: fixed interior; 3: rattlers; 4: the
    /// tiles start from the block's contacts with their history; 5: at least 3 rattlers, for
    /// small beds, and bed.tiled_relax)
    int tiled_version = 5;
};

struct SleepSettings;
struct SolverConfig;
/// A tiled bed relaxed whole (sim/README.md, "Tiled beds"): a grain sleeps after 10 ms below
/// 0.02 sqrt(g <d>) (not while it still falls), a sleeper wakes at 0.5 m g of force change, and the
/// block rests 0.3 s after its cut (its median net force 0.16 m g at the kinetic-energy criterion,
/// 0.003 m g after 0.3 s: a woken interior stays where it is).
inline constexpr double kWholeSleepSpeedFactor = 0.02;
inline constexpr double kWholeSleepHoldS = 0.01;
inline constexpr double kWholeWakeForceFactor = 0.5;
inline constexpr double kWholeBlockRestS = 0.3;

/// The sleeping thresholds of a tiled bed's wall relaxation (BedProtocol::relax_*); its sleepers
/// wake only with relax_interior_wakes (else the interior is held fixed while the band along the
/// wall relaxes against it).
SleepSettings relax_sleep_settings(const Scene& scene, const BedProtocol& protocol);

/// Resolves the protocol: the scene's bed.settling_friction, else the calibration table's friction
/// for bed.packing_fraction; the number of grains to insert (phi + 0.005 over the container up to
/// 1.05 h_bed + 4 d_max, so that the settled column's surface lies above h_bed everywhere); the
/// method (bed.method; auto: tiled when the container is at least 3 tile widths across) and, for a
/// tiled bed, the block (bed.tile_width_m rounded to whole insertion cells, at least 8 of them).
/// \throws InputError when phi is outside the calibrated range.
BedProtocol resolve_bed_protocol(const Scene& scene, const PackingCalibration& table);

/// Text of every input that determines the bed, one `key = value` line each, numbers with 17
/// significant digits: the cache key's inputs.
std::string bed_key_text(const Scene& scene, const BedProtocol& protocol);
/// 64-bit FNV-1a of the text, as 16 hex digits.
std::string bed_key_hash(const std::string& key_text);

/// Measurements of a bed in its container (floor at y = floor_y_m, surface near y = 0).
struct BedMeasurement {
    double phi = 0.0;  ///< in the probe region, exact volumes; 0 when the region is empty
    ProbeRegion probe;
    std::vector<PhiSlab> profile;  ///< phi in slabs of the cylinder rho < R - margin, surface down
    SurfaceStats surface;  ///< top surface in cells of surface_cell_diameters, rho < surface_radius
    double max_overlap_over_diameter = 0.0;
    std::size_t outside_container = 0;  ///< grains crossing the cylinder or the floor (> 1e-3 r)
    double kinetic_energy_per_grain_j = 0.0;
};
/// Radius of the disc over which the top surface is measured: R - probe margin, at least R / 2.
double surface_radius(const Scene& scene, const BedProtocol& protocol);
BedMeasurement measure_bed(const Particles& grains, const Scene& scene, const BedProtocol& protocol);

/// Progress of a preparation, told every check interval.
struct BedProgress {
    std::string phase;  ///< "settle", "restore friction", "relax"
    double time_s = 0.0;  ///< simulated time since the start
    double kinetic_energy_per_grain_j = 0.0;
    std::size_t grains = 0;
    std::size_t grains_settled = 0;  ///< grains whose own kinetic energy is below the criterion
    double eta_s = -1.0;  ///< estimated wall time left in this phase; < 0: unknown
};
using BedProgressCallback = std::function<void(const BedProgress&)>;

struct PreparedBed {
    Particles grains;
    /// the grains' contacts with their history at the end (indices into `grains`): the impact run
    /// starts from them (sim/README.md, "The bed's contacts")
    ContactField contacts;
    BedMeasurement measurement;
    std::size_t inserted_grains = 0;
    double simulated_time_s = 0.0;
    bool settled = false;  ///< every stage reached the kinetic-energy criterion
    std::size_t solver_memory_bytes = 0;  ///< largest Solver::memory_bytes() during the preparation
    SurfaceStats column_surface;  ///< top surface of the settled column before the cut
    int image_rebuilds = 0;  ///< tiled: times the block's periodic images were made anew
    std::size_t wall_rattlers = 0;  ///< tiled: grains still moving when the wall band was done
};

/// Runs the protocol (poured or tiled, as resolved). Deterministic: same scene and protocol, same
/// bed bit for bit, for any thread count. \throws NumericalError when the settled column's surface
/// (mean + 2 std) is not at least half a mean diameter above h_bed.
PreparedBed prepare_bed(const Scene& scene, const BedProtocol& protocol, const BedProgressCallback& progress = {});

/// The protocol's insertion of `grain_count` grains (sizes, seed, cells, speeds, floor at h_bed);
/// the caller sets the region (container_radius_m, or square_half_width_m for a periodic block).
InsertionSpec protocol_insertion(const Scene& scene, const BedProtocol& protocol, std::size_t grain_count);
/// `config` with the grain-grain friction of the settling stage (protocol.settling_friction).
SolverConfig with_settling_friction(SolverConfig config, const Scene& scene, const BedProtocol& protocol);

/// A tiled bed (sim/README.md, "Tiled beds"): the protocol in a periodic block of side
/// protocol.tile_width_m (a floor, periodic in x and z), the block tiled over the container, the
/// grains crossing its wall left out, and the band of protocol.wall_band_diameters along the wall
/// relaxed (sleeping grains: the tiled interior is at rest) for bed.relax_time_s and to rest: the
/// awake grains' mean kinetic energy below bed.settle_kinetic_energy_j, or only rattlers left awake
/// (at most wall_rattler_limit() grains, for bed.relax_time_s: grains that slide round the wall
/// without settling, or spin about the vertical on one contact, which no torque of the rolling
/// model resists; they stay in the bed, counted in wall_rattlers).
inline constexpr double kWallRattlerFraction = 1e-4;
/// The most grains left awake that count as rattlers: kWallRattlerFraction of the bed's grains, and
/// at least 3 (a 3 000-grain bed's band ended with one grain at rest but for its spin, 15.6 rad/s
/// about the vertical: without the floor it ran to the stage's 4 s cap).
inline std::size_t wall_rattler_limit(std::size_t grains)
{
    return std::max<std::size_t>(3, static_cast<std::size_t>(kWallRattlerFraction * static_cast<double>(grains)));
}
PreparedBed prepare_tiled_bed(const Scene& scene, const BedProtocol& protocol,
                              const BedProgressCallback& progress = {});

}  // namespace cratersim::sim
