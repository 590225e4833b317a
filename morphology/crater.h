// SPDX-License-Identifier: MIT
// Crater region, outline, rim and ejecta of a levelled elevation map, and the crater's metrics.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/fields.h"
#include "morphology/elevation.h"

namespace cratersim::morphology {

/// How the crater is found. Zero means "derive": from the grain diameter d when it is known,
/// otherwise from the map (see each field).
struct CraterOptions {
    /// Mean grain diameter d, m. 0: unknown (external DEMs).
    double grain_diameter_m = 0.0;
    /// A cell belongs to the crater when it lies more than this below the undisturbed level, m.
    /// 0: d / 2 (half a grain: above the grain-scale roughness of a settled bed, whose caps scatter by
    /// about d / 4, and far below the depth of any crater worth the name); unknown d: 4 x the
    /// far-field roughness (`roughness_m`), at least 1e-6 of the map's side.
    double depth_threshold_m = 0.0;
    /// Far-field roughness (ReferenceLevel::roughness_m), m; used only when d is unknown.
    double roughness_m = 0.0;
    /// Diameter of the disk that closes grain-scale holes and notches (morphological closing), m.
    /// 0: d (one grain); unknown d: 3 cells.
    double closing_diameter_m = 0.0;
    /// Pits smaller than this are dents, not craters, m^2. 0: pi d^2; unknown d: 16 cells.
    double min_area_m2 = 0.0;
    /// The crater is the region containing this point, or the one nearest to it, m. Unset: map centre.
    std::optional<PlanePoint> impact_point;
    /// Stations of the width profile w(s) along the long axis.
    int profile_stations = 48;
};

enum class CraterStatus {
    Found,  ///< a crater region was found and measured
    NoCrater,  ///< the map holds data but no region deep and large enough (flat bed, tiny dent)
    NoData,  ///< every cell is no-data, or the undisturbed level could not be measured
};
std::string to_string(CraterStatus status);

/// Width of the crater across its long axis (the second-moment ellipse's major axis), sampled at
/// equally spaced stations over the crater's extent along that axis.
struct WidthProfile {
    double axis_x = 1.0, axis_z = 0.0;  ///< unit vector of the long axis, towards growing s
    double start_x_m = 0.0, start_z_m = 0.0;  ///< point on the axis where s = 0 (one end of the crater)
    std::vector<double> s_m;  ///< station abscissae from that end, m
    std::vector<double> width_m;  ///< total thickness across the axis at each station, m
};

/// Crater metrics. Elevation relative to the undisturbed level; lengths in m, areas in m^2.
struct CraterMetrics {
    double threshold_m = 0;  ///< depth threshold that defined the region
    double area_m2 = 0;  ///< area inside the sub-cell outline
    double mask_area_m2 = 0;  ///< cells of the region (holes closed) x cell area
    double perimeter_m = 0;  ///< length of the sub-cell outline
    double d_eq_m = 0;  ///< 4 area / perimeter (the paper's equivalent diameter, raw outline)
    /// Length of the crater's outline at the grain scale, m: the outline of the map averaged over
    /// half a closing diameter (d, or 3 cells when d is unknown), smoothed along its arc over one
    /// (morphology/README.md "Metrics"); the raw outline's grain-scale wiggles and the tendrils it
    /// sends along the gaps between surface grains left out, the crater's shape kept.
    double perimeter_smooth_m = 0;
    /// 4 area / perimeter_smooth_m: the equivalent diameter to set beside the paper's D_eq and crater
    /// laws (within 3 % of d_area for the default scene's circular craters, where d_eq is ~half).
    double d_eq_smooth_m = 0;
    /// sqrt(4 area / pi): the diameter of the circle of the same area. Unlike d_eq it does not
    /// follow the outline's grain-scale wiggles (on DEM craters they double the perimeter, so d_eq
    /// comes out near half of this); d_eq <= d_area always (isoperimetric), equal for a circle.
    double d_area_m = 0;
    double l_x_m = 0;  ///< extent along x (the impact's horizontal direction)
    double l_z_m = 0;  ///< largest transverse extent (along z)
    double aspect_ratio = 0;  ///< L_x / L_z
    double feret_max_m = 0;  ///< largest distance between two outline points (convex hull)
    double centroid_x_m = 0, centroid_z_m = 0;
    double semi_major_m = 0, semi_minor_m = 0;  ///< second-moment equivalent ellipse
    double orientation_rad = 0;  ///< major axis from +x towards +z, (-pi/2, pi/2]
    double ellipticity = 0;  ///< a / b >= 1 (as in the Robbins & Hynek Mars crater database)
    double eccentricity = 0;  ///< sqrt(1 - b^2 / a^2)
    double max_depth_m = 0;  ///< deepest point below the undisturbed level (positive down)
    double max_depth_x_m = 0, max_depth_z_m = 0;
    double volume_m3 = 0;  ///< excavated volume: depth integrated over the region
    double rim_height_m = 0;  ///< median over 72 sectors of the highest point in the rim band
    double rim_height_max_m = 0;  ///< highest point of the rim band
    /// The rim crest (crater databases, e.g. Robbins & Hynek 2012): the highest point of each of the
    /// 72 sectors of the rim band raised above the threshold; 0 when fewer than a third are.
    int rim_crest_sectors = 0;  ///< sectors whose crest is raised (of 72)
    double rim_crest_diameter_m = 0;  ///< circle fitted to the crest points (least squares)
    double rim_crest_x_m = 0, rim_crest_z_m = 0;  ///< that circle's centre
    double rim_ellipse_major_m = 0, rim_ellipse_minor_m = 0;  ///< ellipse fitted to them: full axes
    double rim_ellipse_angle_rad = 0;  ///< its major axis from +x towards +z, (-pi/2, pi/2]
    double rim_crest_height_m = 0;  ///< mean height of the crest points above the level
    double rim_to_floor_depth_m = 0;  ///< rim_crest_height_m + max_depth_m (rim-to-floor depth)
    double rim_area_m2 = 0;  ///< raised cells (above the threshold) in the rim band
    double rim_band_m = 0;  ///< rim band: cells outside the crater within this distance of it
    double ejecta_area_m2 = 0;  ///< raised cells beyond the rim band, connected to the rim
    double ejecta_volume_m3 = 0;
    double ejecta_extent_m = 0;  ///< farthest ejecta cell from the crater centroid
    std::array<double, 7> hu_moments{};  ///< Hu's invariants of the outline
    WidthProfile profile;
    bool touches_map_edge = false;  ///< region reaches the map's border: the crater may be cut
    bool touches_no_data = false;  ///< region borders no-data (a container wall, a data gap)
    bool outline_simple = true;  ///< sub-cell outline is a simple polygon (CGAL check)
    int pit_count = 0;  ///< separate regions deeper than the threshold and large enough
};

/// The crater found in a map.
struct CraterMeasurement {
    CraterStatus status = CraterStatus::NoCrater;
    std::string message;  ///< what was found, or why nothing was
    CraterMetrics metrics;  ///< meaningful when status == Found
    std::vector<PlanePoint> outline;  ///< sub-cell outline, m (closed, not repeated)
    /// Per cell: 0 none, 1 crater, 2 rim band (raised), 3 ejecta; rows x cols, row-major.
    std::vector<std::uint8_t> labels;
};

/// Finds and measures the crater of a levelled map (cells relative to the undisturbed level):
/// the connected region deeper than the threshold (8-connected, after a closing that removes
/// grain-scale holes) that contains the impact point or lies nearest to it; its outline from OpenCV
/// contours refined to sub-cell precision along the outline's normal (linear interpolation of the
/// threshold crossing); the rim band and the ejecta blanket beyond it. Never throws on degenerate
/// data: flat maps, tiny dents, all no-data give a status and a message.
CraterMeasurement measure_crater(const ElevationMap& levelled, const CraterOptions& options = {});

/// The planform metrics of an outline given on its own (a crater mapped in GIS, a mask's contour),
/// m: area, perimeter, D_eq, D_area, L_x, L_z, Feret diameter, ellipse, width profile, Hu moments
/// (the relief metrics stay 0: there is no map); perimeter_smooth_m is the outline smoothed over
/// `grain_scale_m` (0: the raw length). A closed ring's repeated last point is dropped. Status
/// NoCrater, with why, for fewer than 3 points or no area.
CraterMeasurement measure_outline(const std::vector<PlanePoint>& outline, double grain_scale_m = 0.0,
                                  int profile_stations = 48);

/// The metrics as named scalars (`area_m2`, `perimeter_m`, `d_eq_m`, ...), for the run file.
Metrics to_metrics(const CraterMetrics& m);

}  // namespace cratersim::morphology
