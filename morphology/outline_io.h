// SPDX-License-Identifier: MIT
// Crater outlines mapped outside cratersim: a polygon in a GIS vector file (GeoJSON, Shapefile,
// GeoPackage, ... through GDAL's OGR) or a binary mask raster, as a polygon in metres.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "morphology/elevation.h"

namespace cratersim::morphology {

struct OutlineReadOptions {
    /// Vector files: the feature (its FID) whose polygon is the crater. Unset: the first feature
    /// of the first layer with a polygon.
    std::optional<std::int64_t> feature;
    /// Mask rasters: the pixel size, m (overrides the file's; required when it has none).
    std::optional<double> pixel_size_m;
};

/// What reading the outline found and did (`analyze --outline --json`: `outline_source`).
struct OutlineInfo {
    std::string kind;  ///< "vector" or "mask"
    std::string driver;  ///< GDAL's short name (GeoJSON, ESRI Shapefile, GPKG, PNG, GTiff, ...)
    std::string crs;  ///< the CRS's name, or "none"
    std::int64_t feature = -1;  ///< vector: the FID read
    std::size_t points = 0;
    std::string projection;  ///< how the coordinates became metres
};

/// The crater's outline in metres: x east, z north in a projected CRS (its linear unit made
/// metres); a geographic CRS (degrees, GeoJSON's default) projected by OGR to an azimuthal
/// equidistant projection centred on the polygon's mean point on a sphere of the CRS's semi-major
/// axis; a multipolygon's largest part; the exterior ring (holes left out). A raster is a mask:
/// its non-zero cells are the crater (read as by `read_dem`, so its pixel size and georeference
/// follow the same rules), outlined at sub-cell precision halfway between cell centres.
/// \throws InputError naming the file: no polygon (or no such feature), an empty mask, a raster
///         without a pixel size, anything GDAL cannot read.
std::vector<PlanePoint> read_outline(const std::string& path, const OutlineReadOptions& options = {},
                                     OutlineInfo* info = nullptr);

}  // namespace cratersim::morphology
