// SPDX-License-Identifier: MIT
// Elevation maps on disk: GeoTIFF through GDAL (QGIS and planetary tools open it), 16-bit PNG with
// its scale stored in the file, and a colour-mapped PNG with a colour bar in mm.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/fields.h"
#include "core/report.h"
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
    /// Largest raster read, cells; checked from the file's header before any pixel is read (of the
    /// window only, when one is set).
    std::uint64_t max_cells = kDefaultMaxDemCells;
    /// Read only the square of side 2 R about `window_centre_m` (the map's frame, m; unset: the
    /// raster's centre), one cell more each side, so that one crater of a mosaic larger than memory
    /// can be measured (`analyze --radius`; the analysis then crops the same square). Rasters
    /// read by GDAL; a PNG is read whole.
    std::optional<double> window_radius_m;
    std::optional<std::array<double, 2>> window_centre_m;
    /// Geographic rasters (degrees): the centre (longitude, latitude in degrees) of the local
    /// projection they are reprojected to. Unset: the raster's centre.
    std::optional<std::array<double, 2>> center_lonlat_deg;
};

/// Largest relative difference of a raster's pixel width and height read as square pixels (the
/// fifth digit differs in reprojected products); beyond it the raster is refused with the numbers.
inline constexpr double kMaxPixelAnisotropy = 1e-3;

/// What reading an external raster found and did, for the report (`analyze --dem --json`: `dem`).
struct DemInfo {
    std::string driver;  ///< GDAL's short name (GTiff, PDS, PDS4, ISIS3, PNG, ...)
    double pixel_width_m = 0, pixel_height_m = 0;  ///< as the file gives them, in metres (after any reprojection)
    double pixel_anisotropy = 0;  ///< | |height| - width | / width
    std::string pixel_size_source;  ///< "geotransform", "--pixel-size", "png text"
    std::string crs;  ///< the file's coordinate system, by name ("" when it has none)
    double linear_unit_m = 1.0;  ///< metres per unit of a projected CRS
    bool geographic = false;  ///< the file's CRS is in degrees
    std::string reprojection;  ///< how a geographic raster was made metric ("" when not)
    double body_radius_m = 0;  ///< the ellipsoid's semi-major axis of a geographic CRS
    double z_scale = 1.0, z_offset_m = 0.0;  ///< elevation = z_offset_m + z_scale x stored value
    std::string z_unit;  ///< the band's unit as the file names it ("" when none: metres assumed)
    std::string z_source;  ///< "band" (its scale/offset/unit), "--z-scale" or "none"
    bool has_no_data = false;
    double no_data = 0;
    std::vector<std::string> notes;  ///< what was taken with a remark (near-square pixels, ...)
};

/// `info` for reports (keys as DemInfo's fields; notes joined by "; ").
Report dem_report(const DemInfo& info);

/// Reads band 1 of any raster GDAL opens (GeoTIFF, PDS3, PDS4, ISIS3, ...): the geotransform (no
/// rotation; pixels square within kMaxPixelAnisotropy, taken as square of the geometric mean
/// size; any difference when `pixel_size_m` overrides), in metres through the linear unit of a
/// projected CRS; a geographic CRS (degrees) is reprojected by GDAL (bilinear) to an azimuthal
/// equidistant projection centred on `center_lonlat_deg` (or the raster's centre) on a sphere of
/// the ellipsoid's semi-major axis (the body's radius: the Moon's 1 737 400 m, Mars's 3 396 190 m);
/// no-data to NaN; the band's scale, offset and unit (m, km, ft; none: metres) applied, or
/// `z_scale_m`. Every number the file supplies is checked: a finite pixel size in [1e-9, 1e5] m,
/// finite origin, scale and offset, elevations within +-1e7 m (a larger value is an undeclared
/// no-data value). `info` gets what was found and done.
/// \throws InputError `path: reason` for a file that is not a readable raster, a colour image, an
///         8-bit raster without z_scale_m, rotated pixels, pixels further from square than
///         kMaxPixelAnisotropy (with both sizes and how to resample), a missing pixel size, a
///         vertical unit it does not know, a raster larger than max_cells, or an implausible number.
ElevationMap read_geotiff(const std::string& path, const DemReadOptions& options = {}, DemInfo* info = nullptr);

/// 16-bit PNG: count 0 is no-data, counts 1..65535 span [min, max] elevation linearly; the scale,
/// offset, cell size, origin and reference level are stored in a `tEXt` chunk (keyword `cratersim`),
/// so `read_png16` restores the map to within half a count.
/// \throws IoError when the file cannot be written.
void write_png16(const ElevationMap& map, const std::string& path);

/// Reads a grey PNG (16-bit; 8-bit only with z_scale_m): our text chunk if present, else
/// `options` (pixel size and scale required). Decoded through GDAL, so libpng prints nothing.
/// \throws InputError as read_geotiff.
ElevationMap read_png16(const std::string& path, const DemReadOptions& options = {}, DemInfo* info = nullptr);

/// Reads a PNG (by its signature) with read_png16, anything else with read_geotiff.
/// \throws InputError as read_geotiff.
ElevationMap read_dem(const std::string& path, const DemReadOptions& options = {}, DemInfo* info = nullptr);

/// Colour-mapped elevation (diverging: blue below the level, white at it, brown above; no-data grey),
/// north up, with a colour bar in mm and, if given, the crater outline drawn over it.
/// \throws IoError when the file cannot be written.
void write_color_png(const ElevationMap& map, const std::string& path, const std::vector<PlanePoint>& outline = {});

}  // namespace cratersim::morphology
