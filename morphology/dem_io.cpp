// SPDX-License-Identifier: MIT
// GeoTIFF (GDAL) and PNG (OpenCV) readers and writers of elevation maps.
#include "morphology/dem_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <sstream>

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <gdalwarper.h>
#include <ogr_spatialref.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "core/input_file.h"
#include "morphology/detail/stats.h"
#include "morphology/detail/text.h"

namespace cratersim::morphology {

namespace {

constexpr const char* kLevelKey = "CRATERSIM_REFERENCE_LEVEL_M";
constexpr const char* kPngKeyword = "cratersim";

/// Silences GDAL's stderr printing while alive; the last message goes into our exceptions.
struct QuietGdal {
    QuietGdal()
    {
        GDALAllRegister();
        CPLPushErrorHandler(CPLQuietErrorHandler);
        CPLErrorReset();
    }
    ~QuietGdal() { CPLPopErrorHandler(); }
    QuietGdal(const QuietGdal&) = delete;
    QuietGdal& operator=(const QuietGdal&) = delete;
    static std::string last() { return CPLGetLastErrorMsg(); }
};

float nan_f() { return std::numeric_limits<float>::quiet_NaN(); }

void check_map(const ElevationMap& map)
{
    if (map.rows <= 0 || map.cols <= 0 || map.elevation_m.size() != static_cast<std::size_t>(map.rows) * map.cols ||
        !(map.cell_size_m > 0))
        throw InputError("elevation map is empty or malformed: " + to_string(map));
}

// Plausible numbers of an elevation map (checked on every value a file or flag supplies).
constexpr double kMinCell = 1e-9, kMaxCell = 1e5;  // m: a nanometre to 100 km
constexpr double kMaxAbsCoordinate = 1e12;  // m: origins, offsets and the reference level
constexpr double kMaxAbsElevation = 1e7;  // m: larger is an undeclared no-data value

[[noreturn]] void refuse(const std::string& path, const std::string& reason)
{
    throw InputError(std::vector<Diagnostic>{Diagnostic{path, 0, "", reason}});
}

void check_number(const std::string& path, const char* what, double v, double lo, double hi, const char* unit)
{
    if (!std::isfinite(v) || v < lo || v > hi)
        refuse(path, detail::sformat("%s = %g %s: not plausible (allowed [%g, %g] %s)", what, v, unit, lo, hi, unit));
}

// Refuses an empty raster or one larger than the limit, from its header alone.
void check_size(const std::string& path, long long rows, long long cols, std::uint64_t max_cells)
{
    if (rows <= 0 || cols <= 0) refuse(path, detail::sformat("has no pixels (%lld x %lld)", rows, cols));
    const double cells = static_cast<double>(rows) * static_cast<double>(cols);
    if (cells > static_cast<double>(max_cells) || rows > INT_MAX || cols > INT_MAX)
        refuse(path, detail::sformat("%lld x %lld pixels (%.3g cells): larger than the %.3g cells read "
                                     "(--max-cells N raises the limit; about 35 bytes a cell are needed)",
                                     rows, cols, cells, static_cast<double>(max_cells)));
}

// One elevation as stored: NaN stays no-data, anything else must be a plausible elevation.
float checked_elevation(const std::string& path, double v, long long file_row, long long file_col)
{
    if (std::isnan(v)) return nan_f();
    if (!(std::abs(v) <= kMaxAbsElevation))
        refuse(path, detail::sformat("pixel (row %lld, column %lld) holds %g m: not a plausible elevation (allowed "
                                     "+-%g m; a no-data value the file does not declare?)",
                                     file_row, file_col, v, kMaxAbsElevation));
    return static_cast<float>(v);
}

// Pixel size from the options (which win) or the file; then checks the map's geometry.
void set_pixel_size(ElevationMap& map, const DemReadOptions& o, bool from_file, const std::string& path)
{
    if (o.pixel_size_m) {
        check_number(path, "pixel size (--pixel-size)", *o.pixel_size_m, kMinCell, kMaxCell, "m");
        map.cell_size_m = *o.pixel_size_m;
        map.origin_x_m = map.origin_z_m = 0.0;
    } else if (!from_file) {
        refuse(path, "the file gives no pixel size; pass it (--pixel-size M)");
    }
    check_number(path, "pixel size", map.cell_size_m, kMinCell, kMaxCell, "m");
    check_number(path, "origin x", map.origin_x_m, -kMaxAbsCoordinate, kMaxAbsCoordinate, "m");
    check_number(path, "origin z", map.origin_z_m, -kMaxAbsCoordinate, kMaxAbsCoordinate, "m");
    check_number(path, "reference level", map.reference_level_m, -kMaxAbsCoordinate, kMaxAbsCoordinate, "m");
}

// The vertical scale of the options, checked.
void check_z_scale(const std::string& path, const DemReadOptions& o)
{
    if (o.z_scale_m) check_number(path, "vertical scale (--z-scale)", *o.z_scale_m, 1e-12, 1e4, "m per count");
    check_number(path, "vertical offset (--z-offset)", o.z_offset_m, -kMaxAbsElevation, kMaxAbsElevation, "m");
}

// Band 1 must hold elevations, not colours, and not 8-bit counts unless a scale is given.
void check_band(const std::string& path, GDALRasterBand* band, int band_count, const DemReadOptions& o)
{
    const GDALColorInterp ci = band->GetColorInterpretation();
    if (ci == GCI_PaletteIndex || ci == GCI_RedBand || ci == GCI_GreenBand || ci == GCI_BlueBand ||
        ci == GCI_AlphaBand || ci == GCI_HueBand || ci == GCI_CyanBand || ci == GCI_YCbCr_YBand ||
        band->GetColorTable() != nullptr || (band_count >= 3 && ci != GCI_GrayIndex && ci != GCI_Undefined))
        refuse(path, std::string("a colour image (band 1 is ") + GDALGetColorInterpretationName(ci) +
                         "), not an elevation map");
    const GDALDataType type = band->GetRasterDataType();
    if (GDALDataTypeIsComplex(type)) refuse(path, "holds complex numbers, not elevations");
    if (GDALGetDataTypeSizeBits(type) <= 8 && !o.z_scale_m)
        refuse(path,
               "an 8-bit image (counts 0 to 255, not metres): not an elevation map; give its vertical "
               "scale (--z-scale M per count) to read it as one");
}

// A number of our metadata, parsed whole; `fallback` when the key is absent.
double metadata_number(const std::string& path, const char* key, const char* text, double fallback)
{
    if (text == nullptr) return fallback;
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end == text || *end != '\0' || !std::isfinite(v))
        refuse(path, detail::sformat("metadata %s = \"%.40s\": not a finite number", key, text));
    return v;
}

}  // namespace

void write_geotiff(const ElevationMap& map, const std::string& path)
{
    check_map(map);
    QuietGdal quiet;
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!driver) throw IoError("GDAL has no GTiff driver");
    char** create_options = CSLSetNameValue(nullptr, "COMPRESS", "DEFLATE");
    GDALDataset* ds = driver->Create(path.c_str(), map.cols, map.rows, 1, GDT_Float32, create_options);
    CSLDestroy(create_options);
    if (!ds) throw IoError("cannot create " + path + ": " + QuietGdal::last());
    // North-up: the first raster row is the largest z.
    double gt[6] = {map.origin_x_m,  map.cell_size_m, 0.0, map.origin_z_m + map.rows * map.cell_size_m, 0.0,
                    -map.cell_size_m};
    ds->SetGeoTransform(gt);
    OGRSpatialReference srs;
    srs.SetLocalCS("cratersim scene frame (x = impact direction, east; z = transverse, north; metres)");
    srs.SetLinearUnits(SRS_UL_METER, 1.0);
    char* wkt = nullptr;
    srs.exportToWkt(&wkt);
    ds->SetProjection(wkt);
    CPLFree(wkt);
    ds->SetMetadataItem(kLevelKey, detail::sformat("%.17g", map.reference_level_m).c_str());
    GDALRasterBand* band = ds->GetRasterBand(1);
    band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
    band->SetUnitType("m");
    band->SetDescription("elevation relative to the undisturbed surface");
    CPLErr err = CE_None;
    for (int r = 0; r < map.rows && err == CE_None; ++r) {
        auto* row = const_cast<float*>(&map.elevation_m[static_cast<std::size_t>(map.rows - 1 - r) * map.cols]);
        err = band->RasterIO(GF_Write, 0, r, map.cols, 1, row, map.cols, 1, GDT_Float32, 0, 0);
    }
    GDALClose(ds);
    if (err != CE_None) throw IoError("cannot write " + path + ": " + QuietGdal::last());
}

namespace {

/// Metres per unit of a band's vertical unit (GDAL's unit type); 0 for a unit not known here.
double vertical_unit_m(std::string u)
{
    std::transform(u.begin(), u.end(), u.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    while (!u.empty() && std::isspace(static_cast<unsigned char>(u.back()))) u.pop_back();
    while (!u.empty() && std::isspace(static_cast<unsigned char>(u.front()))) u.erase(u.begin());
    if (u.empty() || u == "m" || u == "metre" || u == "meter" || u == "metres" || u == "meters") return 1.0;
    if (u == "km" || u == "kilometre" || u == "kilometer" || u == "kilometres" || u == "kilometers") return 1000.0;
    if (u == "cm" || u == "centimetre" || u == "centimeter" || u == "centimetres" || u == "centimeters") return 0.01;
    if (u == "mm" || u == "millimetre" || u == "millimeter" || u == "millimetres" || u == "millimeters") return 1e-3;
    if (u == "ft" || u == "foot" || u == "feet" || u == "international foot") return 0.3048;
    if (u == "us survey foot" || u == "us_survey_foot" || u == "ftus" || u == "us-ft") return 1200.0 / 3937.0;
    return 0.0;
}

/// The no-data value of a warped copy of a band with no no-data of its own: NaN for floating
/// types, the type's lowest value for integers (read back as no-data, not as an elevation).
double fill_value(GDALDataType type)
{
    if (GDALDataTypeIsFloating(type)) return std::numeric_limits<double>::quiet_NaN();
    if (!GDALDataTypeIsSigned(type)) return 0.0;
    return -std::ldexp(1.0, GDALGetDataTypeSizeBits(type) - 1);
}

struct DatasetCloser {
    void operator()(GDALDataset* d) const { GDALClose(d); }
};

/// A geographic raster as a warped VRT in an azimuthal equidistant projection centred on
/// (lon0, lat0) on a sphere of radius R (GDAL: bilinear, no-data kept).
std::unique_ptr<GDALDataset, DatasetCloser> warped_to_metres(const std::string& path, GDALDataset* ds, double lon0,
                                                             double lat0, double radius_m, DemInfo& info)
{
    OGRSpatialReference dst;
    const std::string proj = detail::sformat(
        "+proj=aeqd +lat_0=%.12g +lon_0=%.12g +x_0=0 +y_0=0 +R=%.12g +units=m "
        "+no_defs",
        lat0, lon0, radius_m);
    if (dst.importFromProj4(proj.c_str()) != OGRERR_NONE)
        refuse(path, "cannot build the local projection " + proj + ": " + QuietGdal::last());
    char* wkt = nullptr;
    dst.exportToWkt(&wkt);
    const std::string dst_wkt = wkt ? wkt : "";
    CPLFree(wkt);
    GDALRasterBand* band = ds->GetRasterBand(1);
    int has_nodata = 0;
    const double nodata = band->GetNoDataValue(&has_nodata);
    GDALWarpOptions* wo = GDALCreateWarpOptions();
    wo->nBandCount = 1;
    wo->panSrcBands = static_cast<int*>(CPLMalloc(sizeof(int)));
    wo->panDstBands = static_cast<int*>(CPLMalloc(sizeof(int)));
    wo->panSrcBands[0] = wo->panDstBands[0] = 1;
    wo->padfDstNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
    wo->padfDstNoDataReal[0] = has_nodata ? nodata : fill_value(band->GetRasterDataType());
    if (has_nodata) {
        wo->padfSrcNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
        wo->padfSrcNoDataReal[0] = nodata;
    }
    wo->papszWarpOptions = CSLSetNameValue(wo->papszWarpOptions, "INIT_DEST", "NO_DATA");
    GDALDatasetH vrt = GDALAutoCreateWarpedVRT(ds, nullptr, dst_wkt.c_str(), GRA_Bilinear, 0.125, wo);
    GDALDestroyWarpOptions(wo);
    if (!vrt)
        refuse(path, "geographic raster (degrees): GDAL could not reproject it to metres (" + QuietGdal::last() +
                         "); reproject it first, e.g. gdalwarp -t_srs \"" + proj + "\" IN OUT.tif");
    info.reprojection = detail::sformat(
        "reprojected by GDAL (bilinear) from degrees to an azimuthal equidistant projection centred on lon %.8g, "
        "lat %.8g deg on a sphere of R = %.10g m",
        lon0, lat0, radius_m);
    return std::unique_ptr<GDALDataset, DatasetCloser>(GDALDataset::FromHandle(vrt));
}

}  // namespace

ElevationMap read_geotiff(const std::string& path, const DemReadOptions& options, DemInfo* info_out)
{
    if (const std::string reason = unreadable_reason(path); !reason.empty()) refuse(path, reason);
    check_z_scale(path, options);
    QuietGdal quiet;
    GDALDataset* ds = static_cast<GDALDataset*>(
        GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
    if (!ds) {
        const std::string why = QuietGdal::last();
        refuse(path, "not a raster this program reads (GeoTIFF, PNG or another GDAL format)" +
                         (why.empty() ? std::string() : ": " + why));
    }
    const std::unique_ptr<GDALDataset, DatasetCloser> closer(ds);
    DemInfo info;
    if (ds->GetDriver()) info.driver = ds->GetDriver()->GetDescription();
    if (ds->GetRasterCount() < 1) refuse(path, "holds no raster band");
    if (!options.window_radius_m) check_size(path, ds->GetRasterYSize(), ds->GetRasterXSize(), options.max_cells);
    GDALRasterBand* source_band = ds->GetRasterBand(1);
    check_band(path, source_band, ds->GetRasterCount(), options);

    double gt[6];
    bool has_gt = ds->GetGeoTransform(gt) == CE_None;
    if (has_gt)
        for (double v : gt)
            if (!std::isfinite(v)) refuse(path, detail::sformat("geotransform holds %g: not a finite number", v));
    // The coordinate system: metres through a projected CRS's unit; degrees reprojected.
    GDALDataset* read_from = ds;
    std::unique_ptr<GDALDataset, DatasetCloser> warped;
    if (const OGRSpatialReference* srs = ds->GetSpatialRef()) {
        info.crs = srs->GetName() ? srs->GetName() : "";
        if (srs->IsGeographic() && has_gt) {
            info.geographic = true;
            info.body_radius_m = srs->GetSemiMajor();
            check_number(path, "the CRS's semi-major axis", info.body_radius_m, 1.0, 1e9, "m");
            if (options.pixel_size_m) {
                info.notes.push_back("geographic CRS not reprojected: --pixel-size gives the pixel size");
            } else {
                const double lon0 = options.center_lonlat_deg ? (*options.center_lonlat_deg)[0]
                                                              : gt[0] + gt[1] * 0.5 * ds->GetRasterXSize();
                const double lat0 = options.center_lonlat_deg ? (*options.center_lonlat_deg)[1]
                                                              : gt[3] + gt[5] * 0.5 * ds->GetRasterYSize();
                check_number(path, "centre longitude", lon0, -360.0, 360.0, "deg");
                check_number(path, "centre latitude", lat0, -90.0, 90.0, "deg");
                warped = warped_to_metres(path, ds, lon0, lat0, info.body_radius_m, info);
                read_from = warped.get();
                if (!options.window_radius_m)
                    check_size(path, read_from->GetRasterYSize(), read_from->GetRasterXSize(), options.max_cells);
                has_gt = read_from->GetGeoTransform(gt) == CE_None;
            }
        } else if (srs->IsProjected()) {
            info.linear_unit_m = srs->GetLinearUnits();
            check_number(path, "the CRS's linear unit", info.linear_unit_m, 1e-6, 1e6, "m");
        }
    } else if (options.center_lonlat_deg) {
        refuse(path, "--center-lonlat: the raster has no geographic coordinate system");
    }
    if (options.center_lonlat_deg && !info.geographic)
        info.notes.push_back("--center-lonlat used for a raster in metres: ignored");

    ElevationMap map;
    map.cols = read_from->GetRasterXSize();
    map.rows = read_from->GetRasterYSize();
    bool flip = true;
    if (has_gt) {
        if (gt[2] != 0.0 || gt[4] != 0.0) refuse(path, "rotated rasters are not supported; warp it first");
        const double u = info.linear_unit_m;
        info.pixel_width_m = gt[1] * u;
        info.pixel_height_m = std::abs(gt[5]) * u;
        if (!(gt[1] > 0) || gt[5] == 0.0)
            refuse(path,
                   detail::sformat("geotransform pixel size %g x %g: not a raster of positive width", gt[1], gt[5]));
        info.pixel_anisotropy = std::abs(info.pixel_height_m - info.pixel_width_m) / info.pixel_width_m;
        if (!options.pixel_size_m && info.pixel_anisotropy > kMaxPixelAnisotropy)
            refuse(path, detail::sformat("pixels are %.9g m wide and %.9g m high (%.3g %% apart, more than %.3g %%): "
                                         "resample them to square pixels (e.g. gdalwarp -tr S S IN OUT.tif) or "
                                         "give --pixel-size M to take them as square",
                                         info.pixel_width_m, info.pixel_height_m, 100 * info.pixel_anisotropy,
                                         100 * kMaxPixelAnisotropy));
        if (info.pixel_anisotropy > 0 && !options.pixel_size_m)
            info.notes.push_back(
                detail::sformat("pixels %.9g x %.9g m (%.2g %% apart) taken as square of %.9g m, their geometric mean",
                                info.pixel_width_m, info.pixel_height_m, 100 * info.pixel_anisotropy,
                                std::sqrt(info.pixel_width_m) * std::sqrt(info.pixel_height_m)));
        map.cell_size_m = std::sqrt(info.pixel_width_m) * std::sqrt(info.pixel_height_m);
        map.origin_x_m = gt[0] * u;
        flip = gt[5] < 0;
        map.origin_z_m = (flip ? gt[3] + map.rows * gt[5] : gt[3]) * u;
        info.pixel_size_source = "geotransform";
    }
    map.reference_level_m = metadata_number(path, kLevelKey, ds->GetMetadataItem(kLevelKey), 0.0);
    set_pixel_size(map, options, has_gt, path);
    if (options.pixel_size_m) info.pixel_size_source = "--pixel-size";

    // The vertical: the source band's scale, offset and unit (the warped copy has the raw values).
    GDALRasterBand* band = read_from->GetRasterBand(1);
    int has_nodata = 0;
    const double nodata = band->GetNoDataValue(&has_nodata);
    info.has_no_data = has_nodata != 0;
    info.no_data = nodata;
    int has_scale = 0, has_offset = 0;
    double scale = source_band->GetScale(&has_scale), offset = source_band->GetOffset(&has_offset);
    if (!has_scale) scale = 1.0;
    if (!has_offset) offset = 0.0;
    info.z_unit = source_band->GetUnitType() ? source_band->GetUnitType() : "";
    if (options.z_scale_m) {
        scale = *options.z_scale_m, offset = options.z_offset_m;
        info.z_source = "--z-scale";
    } else {
        const double unit = vertical_unit_m(info.z_unit);
        if (unit == 0.0)
            refuse(path, "vertical unit \"" + info.z_unit +
                             "\" is not one this program knows (m, km, cm, mm, ft, US survey foot): give --z-scale "
                             "(metres per stored value) and --z-offset");
        scale *= unit;
        offset *= unit;
        info.z_source = has_scale || has_offset || !info.z_unit.empty() ? "band" : "none";
        if (info.z_unit.empty()) info.notes.push_back("the band names no vertical unit: metres assumed");
    }
    if (!std::isfinite(scale) || scale == 0.0 || !std::isfinite(offset))
        refuse(path, detail::sformat("band scale %g and offset %g: not finite numbers", scale, offset));
    info.z_scale = scale;
    info.z_offset_m = offset;
    // The window: map rows run along +z, file rows down the raster when it is north-up (flip).
    const int file_rows = map.rows;
    int col0 = 0, row0 = 0;  // the window's first column and first map row
    if (options.window_radius_m) {
        const double radius = *options.window_radius_m, cell = map.cell_size_m;
        check_number(path, "window radius (--radius)", radius, 1e-9, 1e12, "m");
        const double cx =
            options.window_centre_m ? (*options.window_centre_m)[0] : map.origin_x_m + 0.5 * map.cols * cell;
        const double cz =
            options.window_centre_m ? (*options.window_centre_m)[1] : map.origin_z_m + 0.5 * map.rows * cell;
        const auto span = [&](double centre, double origin, int n) {
            const double lo = std::floor((centre - radius - origin) / cell - 0.5) - 1;
            const double hi = std::ceil((centre + radius - origin) / cell - 0.5) + 1;
            return std::array<double, 2>{std::max(lo, 0.0), std::min(hi, n - 1.0)};
        };
        const auto xs = span(cx, map.origin_x_m, map.cols), zs = span(cz, map.origin_z_m, map.rows);
        if (!std::isfinite(cx) || !std::isfinite(cz) || xs[1] < xs[0] || zs[1] < zs[0])
            refuse(path, detail::sformat("--radius: the window of radius %g m about (%g, %g) m lies off the raster "
                                         "(x %g..%g m, z %g..%g m)",
                                         radius, cx, cz, map.origin_x_m, map.origin_x_m + map.cols * cell,
                                         map.origin_z_m, map.origin_z_m + map.rows * cell));
        col0 = static_cast<int>(xs[0]);
        row0 = static_cast<int>(zs[0]);
        map.cols = static_cast<int>(xs[1]) - col0 + 1;
        map.rows = static_cast<int>(zs[1]) - row0 + 1;
        map.origin_x_m += col0 * cell;
        map.origin_z_m += row0 * cell;
        check_size(path, map.rows, map.cols, options.max_cells);
    }
    map.elevation_m.assign(static_cast<std::size_t>(map.rows) * map.cols, 0.0f);
    std::vector<double> row(static_cast<std::size_t>(map.cols));
    for (int r = 0; r < map.rows; ++r) {  // r: the window's r-th row in file order
        const int file_row = flip ? file_rows - (row0 + map.rows) + r : row0 + r;
        if (band->RasterIO(GF_Read, col0, file_row, map.cols, 1, row.data(), map.cols, 1, GDT_Float64, 0, 0) != CE_None)
            refuse(path, "cannot read its pixels (truncated or corrupt?): " + QuietGdal::last());
        float* out = &map.elevation_m[static_cast<std::size_t>(flip ? map.rows - 1 - r : r) * map.cols];
        for (int c = 0; c < map.cols; ++c) {
            const double v = row[static_cast<std::size_t>(c)];
            const bool missing = std::isnan(v) || (has_nodata && v == nodata);
            out[c] = missing ? nan_f() : checked_elevation(path, v * scale + offset, file_row, col0 + c);
        }
    }
    if (info_out) *info_out = std::move(info);
    return map;
}

namespace {

std::uint32_t crc32(const std::uint8_t* data, std::size_t n, std::uint32_t crc = 0)
{
    static const auto table = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t c = i;
            for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
            t[i] = c;
        }
        return t;
    }();
    crc = ~crc;
    for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
    return ~crc;
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v)
{
    for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

std::uint32_t get_u32(const std::uint8_t* p)
{
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

/// Inserts a tEXt chunk right after IHDR (the PNG signature is 8 bytes, IHDR 25).
std::vector<std::uint8_t> with_text_chunk(const std::vector<std::uint8_t>& png, const std::string& keyword,
                                          const std::string& text)
{
    std::vector<std::uint8_t> chunk = {'t', 'E', 'X', 't'};
    chunk.insert(chunk.end(), keyword.begin(), keyword.end());
    chunk.push_back(0);
    chunk.insert(chunk.end(), text.begin(), text.end());
    std::vector<std::uint8_t> out(png.begin(), png.begin() + 33);
    put_u32(out, static_cast<std::uint32_t>(chunk.size() - 4));
    out.insert(out.end(), chunk.begin(), chunk.end());
    put_u32(out, crc32(chunk.data(), chunk.size()));
    out.insert(out.end(), png.begin() + 33, png.end());
    return out;
}

std::optional<std::string> find_text_chunk(const std::vector<std::uint8_t>& png, const std::string& keyword)
{
    std::size_t pos = 8;
    while (pos + 12 <= png.size()) {
        const std::uint32_t len = get_u32(&png[pos]);
        if (pos + 12 + len > png.size()) break;
        const std::string type(png.begin() + static_cast<std::ptrdiff_t>(pos + 4),
                               png.begin() + static_cast<std::ptrdiff_t>(pos + 8));
        if (type == "tEXt") {
            const auto* d = &png[pos + 8];
            const std::string body(d, d + len);
            const std::size_t z = body.find('\0');
            if (z != std::string::npos && body.substr(0, z) == keyword) return body.substr(z + 1);
        }
        if (type == "IEND") break;
        pos += 12 + len;
    }
    return std::nullopt;
}

constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

bool has_png_signature(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    char head[8] = {};
    return in.read(head, sizeof head) &&
           std::equal(std::begin(head), std::end(head), std::begin(kPngSignature),
                      [](char a, std::uint8_t b) { return static_cast<std::uint8_t>(a) == b; });
}

// The file's first bytes, where our text chunk sits (right after IHDR), without reading it all.
std::vector<std::uint8_t> read_head(const std::string& path, std::size_t max_bytes)
{
    std::ifstream in(path, std::ios::binary);
    std::vector<std::uint8_t> bytes(max_bytes);
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    bytes.resize(static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
    return bytes;
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes)
{
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw IoError("cannot write " + path);
}

// A `key=value` line of our text chunk, parsed whole; `fallback` when the key is absent.
double text_value(const std::string& path, const std::string& text, const std::string& key, double fallback)
{
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line))
        if (line.rfind(key + "=", 0) == 0)
            return metadata_number(path, key.c_str(), line.c_str() + key.size() + 1, fallback);
    return fallback;
}

}  // namespace

void write_png16(const ElevationMap& map, const std::string& path)
{
    check_map(map);
    auto [lo, hi] = detail::finite_range(map);
    if (!std::isfinite(lo)) lo = hi = 0.0f;
    const double scale = hi > lo ? (static_cast<double>(hi) - lo) / 65534.0 : 1e-9;
    const double offset = lo - scale;  // count 1 is the minimum
    cv::Mat img(map.rows, map.cols, CV_16U);
    for (int r = 0; r < map.rows; ++r)
        for (int c = 0; c < map.cols; ++c) {
            const float v = map.at(map.rows - 1 - r, c);
            img.at<std::uint16_t>(r, c) =
                std::isnan(v) ? 0
                              : static_cast<std::uint16_t>(std::clamp(std::lround((v - offset) / scale), 1L, 65535L));
        }
    std::vector<std::uint8_t> png;
    if (!cv::imencode(".png", img, png)) throw IoError("cannot encode " + path);
    const std::string text = detail::sformat(
        "elevation_m = offset_m + scale_m * count; count 0 = no-data; row 0 = largest z (north)\n"
        "scale_m=%.17g\noffset_m=%.17g\ncell_size_m=%.17g\norigin_x_m=%.17g\norigin_z_m=%.17g\nreference_level_m=%."
        "17g\n",
        scale, offset, map.cell_size_m, map.origin_x_m, map.origin_z_m, map.reference_level_m);
    write_bytes(path, with_text_chunk(png, kPngKeyword, text));
}

ElevationMap read_png16(const std::string& path, const DemReadOptions& options, DemInfo* info)
{
    if (const std::string reason = unreadable_reason(path); !reason.empty()) refuse(path, reason);
    if (!has_png_signature(path)) refuse(path, "not a PNG file (no PNG signature)");
    check_z_scale(path, options);
    // The size from the header (IHDR follows the signature) before anything is decoded.
    const std::vector<std::uint8_t> head = read_head(path, 1u << 20);
    if (head.size() >= 24 && std::equal(head.begin() + 12, head.begin() + 16, "IHDR"))
        check_size(path, get_u32(&head[20]), get_u32(&head[16]), options.max_cells);
    // GDAL decodes (libpng's warnings go through its quiet handler).
    QuietGdal quiet;
    const char* const png_only[] = {"PNG", nullptr};
    GDALDataset* ds = static_cast<GDALDataset*>(
        GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, png_only, nullptr, nullptr));
    if (!ds) refuse(path, "not a readable PNG: " + QuietGdal::last());
    struct Closer {
        GDALDataset* d;
        ~Closer() { GDALClose(d); }
    } closer{ds};
    if (ds->GetRasterCount() < 1) refuse(path, "holds no image");
    check_size(path, ds->GetRasterYSize(), ds->GetRasterXSize(), options.max_cells);
    const std::optional<std::string> text = find_text_chunk(head, kPngKeyword);
    ElevationMap map;
    map.rows = ds->GetRasterYSize();
    map.cols = ds->GetRasterXSize();
    double scale = 0, offset = options.z_offset_m;
    if (text) {
        scale = text_value(path, *text, "scale_m", 0);
        offset = text_value(path, *text, "offset_m", 0);
        map.cell_size_m = text_value(path, *text, "cell_size_m", 0);
        map.origin_x_m = text_value(path, *text, "origin_x_m", 0);
        map.origin_z_m = text_value(path, *text, "origin_z_m", 0);
        map.reference_level_m = text_value(path, *text, "reference_level_m", 0);
    }
    GDALRasterBand* band = ds->GetRasterBand(1);
    DemReadOptions band_options = options;
    if (text && scale > 0) band_options.z_scale_m = scale;  // our own chunk says what a count is
    check_band(path, band, ds->GetRasterCount(), band_options);
    if (options.z_scale_m) scale = *options.z_scale_m, offset = options.z_offset_m;
    if (!(scale > 0)) refuse(path, "no elevation scale in the file; pass it (--z-scale M)");
    check_number(path, "elevation scale", scale, 1e-12, 1e4, "m per count");
    check_number(path, "elevation offset", offset, -kMaxAbsElevation, kMaxAbsElevation, "m");
    set_pixel_size(map, options, text && map.cell_size_m != 0, path);
    map.elevation_m.resize(static_cast<std::size_t>(map.rows) * map.cols);
    std::vector<double> counts(static_cast<std::size_t>(map.cols));
    for (int r = 0; r < map.rows; ++r) {
        // Image row 0 is the north (largest z) row.
        if (band->RasterIO(GF_Read, 0, r, map.cols, 1, counts.data(), map.cols, 1, GDT_Float64, 0, 0) != CE_None)
            refuse(path, "cannot read its pixels (truncated or corrupt?): " + QuietGdal::last());
        float* out = &map.elevation_m[static_cast<std::size_t>(map.rows - 1 - r) * map.cols];
        for (int c = 0; c < map.cols; ++c) {
            const double n = counts[static_cast<std::size_t>(c)];
            out[c] = n == 0 ? nan_f() : checked_elevation(path, offset + scale * n, r, c);
        }
    }
    if (info) {
        *info = DemInfo{};
        info->driver = "PNG";
        info->pixel_width_m = info->pixel_height_m = map.cell_size_m;
        info->pixel_size_source = options.pixel_size_m ? "--pixel-size" : "png text";
        info->z_scale = scale;
        info->z_offset_m = offset;
        info->z_unit = "m";
        info->z_source = options.z_scale_m ? "--z-scale" : "png text";
        info->has_no_data = true;
        info->no_data = 0;
    }
    return map;
}

Report dem_report(const DemInfo& i)
{
    Report r;
    r.add("driver", i.driver);
    r.add("pixel_width_m", i.pixel_width_m);
    r.add("pixel_height_m", i.pixel_height_m);
    r.add("pixel_anisotropy", i.pixel_anisotropy);
    r.add("pixel_size_source", i.pixel_size_source);
    r.add("crs", i.crs);
    r.add("linear_unit_m", i.linear_unit_m);
    r.add("geographic", i.geographic);
    r.add("reprojection", i.reprojection);
    if (i.geographic) r.add("body_radius_m", i.body_radius_m);
    r.add("z_scale", i.z_scale);
    r.add("z_offset_m", i.z_offset_m);
    r.add("z_unit", i.z_unit);
    r.add("z_source", i.z_source);
    r.add("has_no_data", i.has_no_data);
    if (i.has_no_data) r.add("no_data", i.no_data);
    std::string notes;
    for (const std::string& n : i.notes) notes += (notes.empty() ? "" : "; ") + n;
    r.add("notes", notes);
    return r;
}

ElevationMap read_dem(const std::string& path, const DemReadOptions& options, DemInfo* info)
{
    if (const std::string reason = unreadable_reason(path); !reason.empty()) refuse(path, reason);
    return has_png_signature(path) ? read_png16(path, options, info) : read_geotiff(path, options, info);
}

namespace {

/// Diverging colour at t in [-1, 1]: deep blue, light blue, white, tan, brown (BGR).
cv::Vec3b diverging(double t)
{
    static const std::array<cv::Vec3d, 5> anchors = {cv::Vec3d{97, 28, 5}, cv::Vec3d{222, 165, 67},
                                                     cv::Vec3d{247, 247, 247}, cv::Vec3d{96, 180, 223},
                                                     cv::Vec3d{10, 60, 140}};
    const double f = (std::clamp(t, -1.0, 1.0) + 1.0) * 2.0;
    const int i = std::min(3, static_cast<int>(f));
    const cv::Vec3d c =
        anchors[static_cast<std::size_t>(i)] * (1.0 - (f - i)) + anchors[static_cast<std::size_t>(i) + 1] * (f - i);
    return {cv::saturate_cast<std::uint8_t>(c[0]), cv::saturate_cast<std::uint8_t>(c[1]),
            cv::saturate_cast<std::uint8_t>(c[2])};
}

}  // namespace

void write_color_png(const ElevationMap& map, const std::string& path, const std::vector<PlanePoint>& outline)
{
    check_map(map);
    auto [lo, hi] = detail::finite_range(map);
    const double vmax = std::isfinite(lo)
                            ? std::max({std::abs(static_cast<double>(lo)), std::abs(static_cast<double>(hi)), 1e-9})
                            : 1e-9;
    const int f = std::clamp(640 / std::max(map.rows, map.cols), 1, 8);
    const int h = map.rows * f, w = map.cols * f, bar = 130, pad = 20;
    cv::Mat img(std::max(h, 240) + 2 * pad, w + bar + 2 * pad, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int r = 0; r < h; ++r)
        for (int c = 0; c < w; ++c) {
            const float v = map.at(map.rows - 1 - r / f, c / f);
            img.at<cv::Vec3b>(r + pad, c + pad) = std::isnan(v) ? cv::Vec3b(150, 150, 150) : diverging(v / vmax);
        }
    if (outline.size() >= 2) {
        std::vector<cv::Point> pts;
        for (const auto& q : outline)
            pts.emplace_back(static_cast<int>(std::lround(pad + (q.x_m - map.origin_x_m) / map.cell_size_m * f)),
                             static_cast<int>(std::lround(pad + h - (q.z_m - map.origin_z_m) / map.cell_size_m * f)));
        cv::polylines(img, pts, true, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    // Colour bar, top = +vmax.
    const int bx = w + 2 * pad, by = pad + 20, bh = std::max(h, 240) - 40, bw = 22;
    for (int r = 0; r < bh; ++r)
        cv::line(img, {bx, by + r}, {bx + bw, by + r}, cv::Scalar(diverging(1.0 - 2.0 * r / (bh - 1))), 1);
    cv::rectangle(img, {bx, by}, {bx + bw, by + bh - 1}, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, "elevation (mm)", {bx - 10, pad + 8}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    for (int k = 0; k <= 4; ++k) {
        const int y = by + static_cast<int>(std::lround((bh - 1) * k / 4.0));
        const double mm = 1e3 * vmax * (1.0 - k / 2.0);
        cv::line(img, {bx + bw, y}, {bx + bw + 5, y}, cv::Scalar(0, 0, 0), 1);
        cv::putText(img, detail::sformat("%+.2f", mm), {bx + bw + 8, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.42,
                    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    cv::putText(img, detail::sformat("cell %.3g mm", map.cell_size_m * 1e3), {bx - 10, by + bh + 16},
                cv::FONT_HERSHEY_SIMPLEX, 0.38, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    bool ok = false;
    try {
        ok = cv::imwrite(path, img);
    } catch (const cv::Exception& e) {
        throw IoError("cannot write " + path + ": " + e.what());
    }
    if (!ok) throw IoError("cannot write " + path);
}

}  // namespace cratersim::morphology
