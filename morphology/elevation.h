// SPDX-License-Identifier: MIT
// Elevation maps from grain fields (top surface of the sphere caps) and the measured undisturbed level.
#pragma once

#include <optional>
#include <string>

#include "core/fields.h"

namespace cratersim::morphology {

/// A horizontal point (x, z) in the scene frame, m.
struct PlanePoint {
    double x_m = 0.0;
    double z_m = 0.0;
};

/// How the top surface is rasterised.
struct RasterOptions {
    /// Cell edge, m. 0: a quarter of the mean grain diameter (d / 4).
    double cell_size_m = 0.0;
    /// Horizontal window [x_min, x_max] x [z_min, z_max], m. Unset: the grains' extent (centres +- r).
    std::optional<double> x_min_m, x_max_m, z_min_m, z_max_m;
};

/// Rasterises the top surface of a grain field: each cell holds the highest point of any sphere
/// over the cell's square footprint (the cap, not the centre), as elevation (-y) in the scene frame;
/// cells that no sphere covers are no-data (NaN). The reference level is left at 0 (absolute
/// elevation); call `level_map` to make it relative to the measured undisturbed surface.
/// Cost: O(grains x cells per grain footprint), linear in the grain count.
/// \throws InputError for an empty field, a non-positive radius, a non-finite position, or a
///         window that would need more than 2e8 cells.
ElevationMap rasterize_top_surface(const GrainField& grains, const RasterOptions& options = {});

/// Where the undisturbed level is measured: an annulus about the impact point, well outside the
/// rim, away from walls and map edges.
struct ReferenceOptions {
    /// Centre of the annulus, m. Unset: the map centre.
    std::optional<PlanePoint> centre;
    /// Annulus radii as fractions of the largest radius that stays inside the map and the data
    /// (distance from the centre to the nearest map edge): defaults 0.70 and 0.95.
    double inner_fraction = 0.70;
    double outer_fraction = 0.95;
    /// Cells closer than this to a no-data cell or the map edge (a container wall) are excluded, m.
    /// 0: the larger of three cells and 5 % of the available radius.
    double wall_margin_m = 0.0;
    /// Fit a plane to the annulus instead of a level (the pre-impact surface of a real terrain has
    /// a regional slope; a simulated bed is level by construction): least squares, refitted
    /// without the cells more than 3 robust deviations off it (rim, ejecta, other craters) until
    /// they stop changing (at most 8 rounds).
    bool fit_plane = false;
};

/// The measured undisturbed surface.
struct ReferenceLevel {
    bool valid = false;  ///< false when the annulus holds no data
    double level_m = 0.0;  ///< median elevation of the annulus (robust to rim and ejecta), m; a plane's at the centre
    double roughness_m = 0.0;  ///< 1.4826 x median absolute deviation (from the level or plane) in the annulus, m
    bool plane = false;  ///< a fitted plane (ReferenceOptions::fit_plane) rather than a level
    double slope_x = 0.0, slope_z = 0.0;  ///< the plane's gradient (dy/dx, dy/dz; 0.02 = 2 %)
    double centre_x_m = 0.0, centre_z_m = 0.0;  ///< where level_m is the plane's elevation
    long plane_inliers = 0;  ///< cells of the last fit
    double inner_radius_m = 0.0;  ///< annulus used, m
    double outer_radius_m = 0.0;
    long cells = 0;  ///< cells that entered the median
    std::string message;  ///< why it is not valid, when it is not
};

/// Measures the undisturbed level of a map in its far field (median over an annulus; see
/// ReferenceOptions). If the annulus is empty the radii shrink towards the centre (down to a
/// quarter of the available radius) before giving up. Never throws on odd data; `valid` says.
ReferenceLevel measure_reference_level(const ElevationMap& map, const ReferenceOptions& options = {});

/// Subtracts `level.level_m` (or the plane) from every cell and adds level_m to
/// `map.reference_level_m`, so that cells hold elevation relative to the undisturbed surface while
/// the absolute level stays recorded.
void level_map(ElevationMap& map, const ReferenceLevel& level);

/// Mean grain diameter of a field, m (2 x mean radius); 0 for an empty field.
double mean_grain_diameter(const GrainField& grains);

/// Centre of cell (row, col), m.
inline PlanePoint cell_centre(const ElevationMap& map, int row, int col)
{
    return {map.origin_x_m + (col + 0.5) * map.cell_size_m, map.origin_z_m + (row + 0.5) * map.cell_size_m};
}

/// The part of `map` whose cells' centres lie within the square of side 2 `radius_m` about
/// `centre` (one crater of a large tile), the same cells, origin moved to the square's corner.
/// \throws InputError when that leaves fewer than 16 x 16 cells (a window off the map, or smaller
///         than a crater the map can resolve), naming the window and the map's extent, or only
///         no-data cells.
ElevationMap crop_map(const ElevationMap& map, PlanePoint centre, double radius_m);

/// One-line description (size, cell, valid fraction, range) for messages and logs.
std::string to_string(const ElevationMap& map);

}  // namespace cratersim::morphology
