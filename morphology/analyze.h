// SPDX-License-Identifier: MIT
// The whole morphology pipeline in one call: grain field or elevation map -> levelled map ->
// crater -> metrics -> shape class. What `cratersim analyze` runs, for run files and external DEMs.
#pragma once

#include <optional>

#include <string>
#include <vector>

#include "core/fields.h"
#include "core/report.h"
#include "morphology/crater.h"
#include "morphology/elevation.h"
#include "morphology/grain_scale.h"
#include "morphology/shape_class.h"

namespace cratersim::morphology {

struct AnalysisOptions {
    RasterOptions raster;  ///< grain fields only
    ReferenceOptions reference;  ///< centre unset: the impact point (grain fields: the origin; maps: the centre)
    CraterOptions crater;  ///< grain_diameter_m unset: the field's mean diameter (grain fields)
    ShapeThresholds shape;
    /// Set: only the square of side 2 R about the impact point (else the map's centre) is analysed
    /// (`crop_map`), so that one crater of a large tile is measured and no other crater, nor the
    /// tile's edge, can take the level or the region; the level is then measured 0.70-0.95 R from
    /// that point: R of three to four crater radii (the annulus beyond the continuous ejecta). m.
    std::optional<double> window_radius_m;
    /// Maps of unknown grain size (crater.grain_diameter_m 0): read it from the far field's caps
    /// (estimate_grain_scale). A map judged a grain field is then measured as if its d were given
    /// (thresholds at the grain scale) and, unless `plane_for_grain_fields`, against a level, as a
    /// bed is (the plane of a terrain would tilt towards the ejecta); any other map as before.
    bool estimate_grain_diameter = false;
    bool plane_for_grain_fields = false;
};

/// Where the grain diameter the crater was measured with came from.
enum class GrainDiameterSource {
    Given,  ///< by the caller (a run's grains, `--grain-diameter D`)
    Estimated,  ///< from the map (AnalysisOptions::estimate_grain_diameter, a grain field)
    Unknown,  ///< none: thresholds from the far-field roughness (terrain)
};
std::string to_string(GrainDiameterSource source);

/// Everything the pipeline found. `map` is levelled: cells relative to the measured undisturbed
/// surface, whose absolute elevation is `map.reference_level_m`.
struct CraterAnalysis {
    ElevationMap map;
    ReferenceLevel reference;
    CraterMeasurement crater;
    ShapeDecision shape;
    GrainDiameterSource grain_diameter_source = GrainDiameterSource::Unknown;
    double grain_diameter_m = 0.0;  ///< what the thresholds used (0: unknown)
    std::optional<GrainScale> grain_scale;  ///< the estimate, when one was made

    /// Crater metrics plus the reference level, as named scalars (for the run file).
    Metrics metrics() const;
    /// The shape class as the core value type (label "none" when no crater was found).
    Classification classification() const;
};

/// Rasterises the grains' top surface, then as `analyze(ElevationMap, ...)`. The impact point
/// defaults to the scene origin (x = z = 0, the container's centre).
/// \throws InputError for an empty field or an impossible raster (see rasterize_top_surface).
CraterAnalysis analyze(const GrainField& grains, const AnalysisOptions& options = {});

/// Levels the map at its far field and finds, measures and classifies the crater. Degenerate
/// maps (all no-data, flat, a tiny dent) give a status, never an exception.
CraterAnalysis analyze(ElevationMap map, const AnalysisOptions& options = {});

/// A crater mapped elsewhere (a GIS polygon, a mask): the planform metrics of its outline
/// (measure_outline; `grain_diameter_m` > 0 smooths the perimeter over it) and their shape class;
/// no map, no depth. The status says when the outline is no crater.
CraterAnalysis analyze(const std::vector<PlanePoint>& outline, double grain_diameter_m,
                       const ShapeThresholds& shape = {});

/// The result as a report: `status`, `shape_class`, `area_m2`, `perimeter_m`, `d_eq_m`, `l_x_m`,
/// `l_z_m`, `max_depth_m`, ... at the top level, the profile and features in children.
Report analysis_report(const CraterAnalysis& a);

}  // namespace cratersim::morphology
