// SPDX-License-Identifier: MIT
// Elevation maps on disk: GeoTIFF through GDAL (QGIS and planetary tools open it), 16-bit PNG with
// its scale stored in the file, and a colour-mapped PNG with a colour bar in mm.
#pragma once

#include <cstdint>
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

/// Largest external raster read by default, cells (rows x cols): 1e8 (10 000 x 10 000 cells,
/// about 3.5 GB through the analysis).
inline constexpr std::uint64_t kDefaultMaxDemCells = 100'000'000;

/// How an external elevation map is read.
struct DemReadOptions {
    /// Pixel size, m. Unset: from the file (GeoTIFF geotransform, our PNG text chunk); required
    /// when the file has none.
    std::optional<double> pixel_size_m;
    /// Vertical scale, m per count: elevation = z_offset_m + z_scale_m x value, for any raster
    /// (it replaces the file's own scale and offset). Required for 8-bit rasters (JPEG, 8-bit PNG
    /// or TIFF: counts, not metres) and for PNGs without our text chunk.
    std::optional<double> z_scale_m;
    double z_offset_m = 0.0;
    /// Largest raster read, cells; checked from the file's header before any pixel is read.
    std::uint64_t max_cells = kDefaultMaxDemCells;
};

/// Reads band 1 of any raster GDAL opens (GeoTIFF, PDS, ...): geotransform (square pixels, no
/// rotation), no-data value to NaN, band scale/offset applied (or `z_scale_m`). Every number the
/// file supplies is checked: a finite pixel size in [1e-9, 1e5] m, finite origin, scale and
/// offset, elevations within +-1e7 m (a larger value is an undeclared no-data value).
/// \throws InputError `path: reason` for a file that is not a readable raster, a colour image, an
///         8-bit raster without z_scale_m, rotated or non-square pixels, a missing pixel size, a
///         raster larger than max_cells, or an implausible number.
ElevationMap read_geotiff(const std::string& path, const DemReadOptions& options = {});

/// 16-bit PNG: count 0 is no-data, counts 1..65535 span [min, max] elevation linearly; the scale,
/// offset, cell size, origin and reference level are stored in a `tEXt` chunk (keyword `cratersim`),
/// so `read_png16` restores the map to within half a count.
/// \throws IoError when the file cannot be written.
void write_png16(const ElevationMap& map, const std::string& path);

/// Reads a grey PNG (16-bit; 8-bit only with z_scale_m): our text chunk if present, else
/// `options` (pixel size and scale required). Decoded through GDAL, so libpng prints nothing.
/// \throws InputError as read_geotiff.
ElevationMap read_png16(const std::string& path, const DemReadOptions& options = {});

/// Reads a PNG (by its signature) with read_png16, anything else with read_geotiff.
/// \throws InputError as read_geotiff.
ElevationMap read_dem(const std::string& path, const DemReadOptions& options = {});

/// Colour-mapped elevation (diverging: blue below the level, white at it, brown above; no-data grey),
/// north up, with a colour bar in mm and, if given, the crater outline drawn over it.
/// \throws IoError when the file cannot be written.
void write_color_png(const ElevationMap& map, const std::string& path, const std::vector<PlanePoint>& outline = {});

}  // namespace cratersim::morphology
