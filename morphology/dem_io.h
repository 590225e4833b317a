// SPDX-License-Identifier: MIT
// Elevation maps on disk: GeoTIFF through GDAL (QGIS and planetary tools open it), 16-bit PNG with
// its scale stored in the file, and a colour-mapped PNG with a colour bar in mm.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/fields.h"
#include "morphology/elevation.h"

namespace cratersim::morphology {

/// Writes a single-band Float32 GeoTIFF: north-up (x east = the impact direction, z north =
/// transverse), pixel size cell_size_m in metres, origin from the map, NaN no-data, a local
/// engineering CRS in metres, and the reference level as metadata (CRATERSIM_REFERENCE_LEVEL_M).
/// \throws IoError when GDAL cannot create the file.
void write_geotiff(const ElevationMap& map, const std::string& path);

/// How an external elevation map is read.
struct DemReadOptions {
    /// Pixel size, m. Unset: from the file (GeoTIFF geotransform, our PNG text chunk); required
    /// when the file has none.
    std::optional<double> pixel_size_m;
    /// 16-bit PNG without our text chunk: elevation = offset + scale x count, m (count 0: no-data).
    std::optional<double> png_scale_m;
    double png_offset_m = 0.0;
};

/// Reads band 1 of any raster GDAL opens (GeoTIFF, PDS, ...): geotransform (square pixels, no
/// rotation), no-data value to NaN, band scale/offset applied.
/// \throws IoError when the file cannot be opened; InputError for rotated or non-square pixels,
///         or a missing pixel size.
ElevationMap read_geotiff(const std::string& path, const DemReadOptions& options = {});

/// 16-bit PNG: count 0 is no-data, counts 1..65535 span [min, max] elevation linearly; the scale,
/// offset, cell size, origin and reference level are stored in a `tEXt` chunk (keyword `cratersim`),
/// so `read_png16` restores the map to within half a count.
/// \throws IoError when the file cannot be written.
void write_png16(const ElevationMap& map, const std::string& path);

/// Reads a 16-bit (or 8-bit) grey PNG; our text chunk if present, else `options` (pixel size and
/// scale required).
/// \throws IoError, InputError as read_geotiff.
ElevationMap read_png16(const std::string& path, const DemReadOptions& options = {});

/// Reads `.png` with read_png16, anything else with read_geotiff.
ElevationMap read_dem(const std::string& path, const DemReadOptions& options = {});

/// Colour-mapped elevation (diverging: blue below the level, white at it, brown above; no-data grey),
/// north up, with a colour bar in mm and, if given, the crater outline drawn over it.
/// \throws IoError when the file cannot be written.
void write_color_png(const ElevationMap& map, const std::string& path, const std::vector<PlanePoint>& outline = {});

}  // namespace cratersim::morphology
