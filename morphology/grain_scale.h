// SPDX-License-Identifier: MIT
// The grain size an elevation map shows: the curvature of its surface grains' caps.
#pragma once

#include <string>

#include "core/fields.h"
#include "morphology/elevation.h"

namespace cratersim::morphology {

/// What the far field of a map says about its grain scale (morphology/README.md "Grain size from
/// the map").
struct GrainScale {
    bool grain_field = false;  ///< the far field is a surface of resolved spherical caps
    double diameter_m = 0.0;  ///< estimated mean grain diameter (set when grain_field), m
    double cap_radius_m = 0.0;  ///< interquartile mean over the caps of the largest ball under each cap's top, m
    double cap_radius_q25_m = 0.0, cap_radius_q75_m = 0.0;  ///< its quartiles, m
    int caps = 0;  ///< caps (strict local maxima of the far field) measured
    double relief_ratio = 0.0;  ///< far-field roughness / cap_radius_m: ~0.5-0.8 on grain beds
    std::string message;  ///< the judgement and its numbers, either way
};

/// Estimates the grain size of a map from the caps of its far field (the annulus where `reference`
/// was measured): at each local maximum, the radius of the largest ball whose grey-level opening
/// leaves the top in place (a sphere's cap admits every ball up to its own radius and no larger;
/// no-data admits none), by bisection on a ladder of 49 radii from half a cell to 8 cells; the
/// interquartile mean over up to 256 caps, less `kCapFlatteningCells`, is the grain radius. The map is judged
/// a grain field when at least 16 caps were measured, their radius lies between 1.25 and 8
/// cells (grains of two cells or more, up to 16), and the far-field roughness is at least `kMinReliefRatio` of it (grains stand out by a
/// good part of their size; a terrain's bumps of the same curvature are far lower). Deterministic.
GrainScale estimate_grain_scale(const ElevationMap& map, const ReferenceLevel& reference);

/// A cell holds the highest point over its footprint (rasterize_top_surface, and most "highest
/// return per cell" DEMs), which flattens each cap's top: the bare radius comes out
/// 0.24-0.42 cell too large on cratersim's maps of poured beds at cells of d/8 to d/2 (less 0.35 cell:
/// within -4..+7 % of d; morphology/README.md "Grain size from the map").
inline constexpr double kCapFlatteningCells = 0.35;
/// Far-field roughness over the cap radius below which the caps are a terrain's bumps: poured
/// beds 0.5-0.9 at cells of d/8 to d/2, a jittered lattice's flat top layer 0.15-0.27; value noise of
/// peak 0.2 d on a lattice of d 0.10-0.12.
inline constexpr double kMinReliefRatio = 0.2;

}  // namespace cratersim::morphology
