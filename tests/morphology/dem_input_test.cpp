// SPDX-License-Identifier: MIT
// External elevation maps from hostile or careless sources: 8-bit images are counts, not metres;
// every number a file supplies is checked; sizes are bounded from the header; text is not a
// raster; narrow no-data gaps do not hide a crater.
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>
#include <zlib.h>
#include <opencv2/imgcodecs.hpp>

#include "core/errors.h"
#include "morphology/analyze.h"
#include "morphology/dem_io.h"
#include "morphology/outline_io.h"
#include "morphology/shape_class.h"
#include "morphology/synthetic.h"
#include "tests/support/test_support.h"

namespace cratersim::morphology {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

/// The one-line message of the InputError reading `path` throws ("" if it reads).
std::string refusal(const std::string& path, const DemReadOptions& o = {})
{
    try {
        read_dem(path, o);
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
        return e.what();
    }
    return "";
}

ElevationMap small_map()
{
    ElevationMap m;
    m.rows = 20;
    m.cols = 30;
    m.cell_size_m = 1e-3;
    for (int i = 0; i < m.rows * m.cols; ++i) m.elevation_m.push_back(1e-4f * static_cast<float>(i % 17));
    return m;
}

/// A GeoTIFF written through GDAL with the given geotransform, type and (optional) no-data value.
void write_raw_tiff(const std::string& path, int rows, int cols, const double gt[6], GDALDataType type, double fill,
                    bool sparse = false)
{
    GDALAllRegister();
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
    char** options = sparse ? CSLSetNameValue(nullptr, "SPARSE_OK", "TRUE") : nullptr;
    GDALDataset* ds = driver->Create(path.c_str(), cols, rows, 1, type, options);
    CSLDestroy(options);
    ASSERT_NE(ds, nullptr);
    if (gt) ds->SetGeoTransform(const_cast<double*>(gt));
    if (!sparse) {
        std::vector<double> row(static_cast<std::size_t>(cols), fill);
        for (int r = 0; r < rows; ++r)
            ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, r, cols, 1, row.data(), cols, 1, GDT_Float64, 0, 0),
                      CE_None);
    }
    GDALClose(ds);
}

void put_u32(std::string& s, std::uint32_t v)
{
    for (int k = 24; k >= 0; k -= 8) s += static_cast<char>((v >> k) & 0xFF);
}

std::string chunk(const std::string& type, const std::string& data)
{
    std::string out;
    put_u32(out, static_cast<std::uint32_t>(data.size()));
    const std::string body = type + data;
    out += body;
    put_u32(out, static_cast<std::uint32_t>(
                     crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
    return out;
}

/// A PNG with our text chunk replaced by `text` (CRC fixed), the pixels of `from`.
std::string png_with_text(const std::string& from, const std::string& text)
{
    std::ifstream in(from, std::ios::binary);
    const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    // Our chunk follows IHDR (8 + 25 bytes).
    const std::size_t at = 33;
    const std::uint32_t len = (std::uint32_t(std::uint8_t(bytes[at])) << 24) |
                              (std::uint32_t(std::uint8_t(bytes[at + 1])) << 16) |
                              (std::uint32_t(std::uint8_t(bytes[at + 2])) << 8) | std::uint8_t(bytes[at + 3]);
    EXPECT_EQ(bytes.substr(at + 4, 4), "tEXt");
    return bytes.substr(0, at) + chunk("tEXt", std::string("cratersim") + '\0' + text) + bytes.substr(at + 12 + len);
}

TEST(DemInput, EightBitImagesAreCountsNotMetres)
{
    TempDir dir;
    cv::Mat img(16, 16, CV_8U, cv::Scalar(208));
    ASSERT_TRUE(cv::imwrite(dir.file("photo.png"), img));
    ASSERT_TRUE(cv::imwrite(dir.file("photo.jpg"), img));
    DemReadOptions o;
    o.pixel_size_m = 1e-3;
    for (const char* name : {"photo.png", "photo.jpg"}) {
        const std::string msg = refusal(dir.file(name), o);
        EXPECT_NE(msg.find("an 8-bit image (counts 0 to 255, not metres): not an elevation map"), std::string::npos)
            << name << ": " << msg;
    }
    // With its vertical scale it is read as one.
    o.z_scale_m = 1e-4;
    const ElevationMap m = read_dem(dir.file("photo.png"), o);
    EXPECT_NEAR(m.at(3, 3), 208 * 1e-4, 1e-7);
    // A colour picture is no elevation map at all.
    cv::Mat colour(16, 16, CV_8UC3, cv::Scalar(10, 200, 30));
    ASSERT_TRUE(cv::imwrite(dir.file("colour.png"), colour));
    EXPECT_NE(refusal(dir.file("colour.png"), o).find("a colour image"), std::string::npos);
}

TEST(DemInput, VerticalScaleAppliesToEveryRaster)
{
    TempDir dir;
    write_geotiff(small_map(), dir.file("m.tif"));
    DemReadOptions o;
    o.z_scale_m = 2.0;
    o.z_offset_m = 0.5;
    const ElevationMap m = read_dem(dir.file("m.tif"), o);
    EXPECT_NEAR(m.at(0, 5), 0.5 + 2.0 * 5e-4, 1e-6);
}

TEST(DemInput, EveryNumberFromAFlagOrFileIsChecked)
{
    TempDir dir;
    write_geotiff(small_map(), dir.file("m.tif"));
    for (double bad : {1e-300, std::numeric_limits<double>::infinity(), std::nan(""), -1e-3, 0.0}) {
        DemReadOptions o;
        o.pixel_size_m = bad;
        EXPECT_NE(refusal(dir.file("m.tif"), o).find("pixel size (--pixel-size)"), std::string::npos) << bad;
    }
    const double tiny[6] = {0.0, 1e-300, 0.0, 0.0, 0.0, -1e-300};
    write_raw_tiff(dir.file("tiny.tif"), 8, 8, tiny, GDT_Float32, 0.0);
    EXPECT_NE(refusal(dir.file("tiny.tif")).find("pixel size = 1e-300 m: not plausible"), std::string::npos);
    const double nan_origin[6] = {std::nan(""), 1e-3, 0.0, 0.0, 0.0, -1e-3};
    write_raw_tiff(dir.file("nan.tif"), 8, 8, nan_origin, GDT_Float32, 0.0);
    EXPECT_NE(refusal(dir.file("nan.tif")).find("geotransform holds nan"), std::string::npos);
    // An undeclared no-data value is no elevation.
    const double gt[6] = {0.0, 1e-3, 0.0, 0.0, 0.0, -1e-3};
    write_raw_tiff(dir.file("nodata.tif"), 8, 8, gt, GDT_Float32, -3.4e38);
    EXPECT_NE(refusal(dir.file("nodata.tif")).find("not a plausible elevation"), std::string::npos);

    // Our PNG's metadata: a NaN cell size, a NaN offset, an infinite scale.
    write_png16(small_map(), dir.file("m.png"));
    for (const std::string& text : {std::string("scale_m=1e-6\noffset_m=0\ncell_size_m=nan\n"),
                                    std::string("scale_m=1e-6\noffset_m=nan\ncell_size_m=1e-3\n"),
                                    std::string("scale_m=inf\noffset_m=0\ncell_size_m=1e-3\n")}) {
        std::ofstream(dir.file("bad.png"), std::ios::binary) << png_with_text(dir.file("m.png"), text);
        EXPECT_NE(refusal(dir.file("bad.png")).find("not a finite number"), std::string::npos) << text;
    }
}

TEST(DemInput, NearSquarePixelsAreTakenAsSquareAndOthersRefusedUnlessThePixelSizeIsGiven)
{
    TempDir dir;
    // North-up, y size negative, the sizes differing in the fifth digit (a reprojected product).
    const double near[6] = {100.0, 1e-3, 0.0, 200.0, 0.0, -1.000004e-3};
    write_raw_tiff(dir.file("near.tif"), 8, 10, near, GDT_Float32, 0.5);
    DemInfo info;
    const ElevationMap m = read_dem(dir.file("near.tif"), {}, &info);
    EXPECT_NEAR(m.cell_size_m, std::sqrt(1e-3 * 1.000004e-3), 1e-15);
    EXPECT_NEAR(info.pixel_anisotropy, 4e-6, 1e-9);
    EXPECT_EQ(info.pixel_size_source, "geotransform");
    ASSERT_FALSE(info.notes.empty());
    EXPECT_NE(info.notes.front().find("taken as square"), std::string::npos);
    EXPECT_NEAR(m.origin_x_m, 100.0, 1e-12);
    EXPECT_NEAR(m.origin_z_m, 200.0 - 8 * 1.000004e-3, 1e-12);

    const double far[6] = {0.0, 1e-3, 0.0, 0.0, 0.0, -1.01e-3};
    write_raw_tiff(dir.file("far.tif"), 8, 10, far, GDT_Float32, 0.5);
    const std::string why = refusal(dir.file("far.tif"));
    EXPECT_NE(why.find("0.001 m wide and 0.00101 m high"), std::string::npos) << why;
    EXPECT_NE(why.find("gdalwarp -tr"), std::string::npos) << why;
    DemReadOptions o;
    o.pixel_size_m = 1e-3;  // the user's word gets past it
    EXPECT_EQ(refusal(dir.file("far.tif"), o), "");
    EXPECT_NEAR(read_dem(dir.file("far.tif"), o, &info).cell_size_m, 1e-3, 0.0);
    EXPECT_EQ(info.pixel_size_source, "--pixel-size");
}

/// Writes `map` (metres, a local frame) as a geographic raster on a sphere of radius R around
/// (lon0, lat0): each pixel holds the map's elevation at the pixel centre's local position.
void write_lonlat_tiff(const ElevationMap& map, const std::string& path, double lon0, double lat0, double radius)
{
    const double deg = 180.0 / M_PI, cell = map.cell_size_m;
    const double dlat = cell / radius * deg, dlon = dlat / std::cos(lat0 / deg);
    const int rows = map.rows, cols = map.cols;
    const double west = lon0 - 0.5 * cols * dlon, north = lat0 + 0.5 * rows * dlat;
    GDALAllRegister();
    GDALDataset* ds =
        GetGDALDriverManager()->GetDriverByName("GTiff")->Create(path.c_str(), cols, rows, 1, GDT_Float32, nullptr);
    ASSERT_NE(ds, nullptr);
    double gt[6] = {west, dlon, 0.0, north, 0.0, -dlat};
    ds->SetGeoTransform(gt);
    OGRSpatialReference srs;
    srs.SetGeogCS("Moon 2000", "D_Moon_2000", "Moon_2000_IAU_IAG", radius, 0.0);
    char* wkt = nullptr;
    srs.exportToWkt(&wkt);
    ds->SetProjection(wkt);
    CPLFree(wkt);
    std::vector<float> row(static_cast<std::size_t>(cols));
    for (int r = 0; r < rows; ++r) {
        const double lat = north - (r + 0.5) * dlat;
        for (int c = 0; c < cols; ++c) {
            const double lon = west + (c + 0.5) * dlon;
            // Local metres (equirectangular about the centre; the crater spans 1e-3 of R).
            const double x = radius * std::cos(lat0 / deg) * (lon - lon0) / deg, z = radius * (lat - lat0) / deg;
            const int mc = static_cast<int>(std::floor((x - map.origin_x_m) / cell));
            const int mr = static_cast<int>(std::floor((z - map.origin_z_m) / cell));
            row[static_cast<std::size_t>(c)] = mc >= 0 && mc < map.cols && mr >= 0 && mr < map.rows
                                                   ? map.elevation_m[static_cast<std::size_t>(mr) * map.cols + mc]
                                                   : 0.0f;
        }
        ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, r, cols, 1, row.data(), cols, 1, GDT_Float32, 0, 0),
                  CE_None);
    }
    ds->GetRasterBand(1)->SetUnitType("m");
    GDALClose(ds);
}

/// A 1 km lunar crater, 150 m deep with a 20 m rim, on 10 m pixels.
SyntheticCrater lunar_crater()
{
    SyntheticCrater c;
    c.length_m = 1000.0;
    c.depth_m = 150.0;
    c.rim_height_m = 20.0;
    c.grain_diameter_m = 40.0;
    c.cell_size_m = 10.0;
    return c;
}

TEST(DemInput, GeographicRastersAreReprojectedToMetresOnTheBodysRadius)
{
    // The lunar crater stored in degrees at 45 E, 30 N.
    const SyntheticCrater c = lunar_crater();
    const ElevationMap local = render_synthetic(c);
    TempDir dir;
    const double moon = 1737400.0;
    write_lonlat_tiff(local, dir.file("moon.tif"), 45.0, 30.0, moon);
    DemInfo info;
    const ElevationMap m = read_dem(dir.file("moon.tif"), {}, &info);
    EXPECT_TRUE(info.geographic);
    EXPECT_DOUBLE_EQ(info.body_radius_m, moon);
    EXPECT_NE(info.reprojection.find("azimuthal equidistant"), std::string::npos);
    EXPECT_NEAR(m.cell_size_m, 10.0, 0.5);  // metres now, not degrees
    AnalysisOptions o;
    o.crater.grain_diameter_m = c.grain_diameter_m;
    o.crater.impact_point = PlanePoint{0.0, 0.0};  // the projection's centre
    const CraterAnalysis a = analyze(m, o);
    ASSERT_EQ(a.crater.status, CraterStatus::Found) << a.crater.message;
    const AnalyticMetrics exact = analytic_metrics(c, a.crater.metrics.threshold_m);
    EXPECT_NEAR(a.crater.metrics.area_m2 / exact.area_m2, 1.0, 0.03);
    EXPECT_NEAR(a.crater.metrics.l_x_m / exact.l_x_m, 1.0, 0.03);
    EXPECT_NEAR(a.crater.metrics.max_depth_m / c.depth_m, 1.0, 0.03);
    EXPECT_NEAR(a.crater.metrics.centroid_x_m, exact.centroid_x_m, 15.0);
    EXPECT_EQ(a.shape.shape, ShapeClass::Circle);

    // About another centre (the crater then sits off the origin by the offset on the sphere).
    DemReadOptions off;
    off.center_lonlat_deg = std::array<double, 2>{45.01, 30.0};
    const ElevationMap shifted = read_dem(dir.file("moon.tif"), off, &info);
    EXPECT_NE(info.reprojection.find("lon 45.01"), std::string::npos) << info.reprojection;
    off.center_lonlat_deg = std::array<double, 2>{45.0, 95.0};
    EXPECT_NE(refusal(dir.file("moon.tif"), off).find("centre latitude"), std::string::npos);
    (void)shifted;
}

TEST(DemInput, VerticalUnitsScaleAndOffsetAndProjectedFeetAreHonoured)
{
    TempDir dir;
    const double gt[6] = {1000.0, 2.0, 0.0, 5000.0, 0.0, -2.0};
    const auto tiff = [&](const std::string& name, const char* unit, double scale, double offset,
                          const OGRSpatialReference* srs) {
        GDALAllRegister();
        GDALDataset* ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(dir.file(name).c_str(), 6, 4, 1,
                                                                                   GDT_Int16, nullptr);
        ds->SetGeoTransform(const_cast<double*>(gt));
        if (srs) {
            char* wkt = nullptr;
            srs->exportToWkt(&wkt);
            ds->SetProjection(wkt);
            CPLFree(wkt);
        }
        GDALRasterBand* b = ds->GetRasterBand(1);
        b->SetUnitType(unit);
        b->SetScale(scale);
        b->SetOffset(offset);
        std::vector<double> row(6, 100.0);
        for (int r = 0; r < 4; ++r)
            EXPECT_EQ(b->RasterIO(GF_Write, 0, r, 6, 1, row.data(), 6, 1, GDT_Float64, 0, 0), CE_None);
        GDALClose(ds);
        return dir.file(name);
    };
    DemInfo info;
    // km, scale 0.01, offset -2: (100 x 0.01 - 2) km = -1000 m.
    const ElevationMap km = read_dem(tiff("km.tif", "km", 0.01, -2.0, nullptr), {}, &info);
    EXPECT_NEAR(km.elevation_m[0], -1000.0f, 1e-3);
    EXPECT_EQ(info.z_unit, "km");
    EXPECT_EQ(info.z_source, "band");
    EXPECT_NEAR(info.z_scale, 10.0, 1e-12);
    const ElevationMap ft = read_dem(tiff("ft.tif", "ft", 1.0, 0.0, nullptr), {}, &info);
    EXPECT_NEAR(ft.elevation_m[0], 30.48f, 1e-4);
    EXPECT_NE(refusal(tiff("furlong.tif", "furlong", 1.0, 0.0, nullptr)).find("vertical unit \"furlong\""),
              std::string::npos);
    DemReadOptions o;  // --z-scale replaces the band's scale, offset and unit
    o.z_scale_m = 0.5;
    EXPECT_NEAR(read_dem(dir.file("furlong.tif"), o, &info).elevation_m[0], 50.0f, 1e-4);
    EXPECT_EQ(info.z_source, "--z-scale");
    // A projected CRS in international feet: pixels and origin in metres.
    OGRSpatialReference utm_ft;
    utm_ft.SetWellKnownGeogCS("WGS84");
    utm_ft.SetUTM(33, TRUE);
    utm_ft.SetLinearUnits("Foot", 0.3048);
    const ElevationMap feet = read_dem(tiff("utm_ft.tif", "m", 1.0, 0.0, &utm_ft), {}, &info);
    EXPECT_NEAR(feet.cell_size_m, 2.0 * 0.3048, 1e-12);
    EXPECT_NEAR(feet.origin_x_m, 1000.0 * 0.3048, 1e-9);
    EXPECT_NEAR(info.linear_unit_m, 0.3048, 1e-12);
    EXPECT_FALSE(info.geographic);
}

TEST(DemInput, SizesAreBoundedFromTheHeader)
{
    TempDir dir;
    const double gt[6] = {0.0, 1e-3, 0.0, 0.0, 0.0, -1e-3};
    write_raw_tiff(dir.file("huge.tif"), 20000, 20000, gt, GDT_Float32, 0.0, true);  // sparse: a few kB
    const std::string msg = refusal(dir.file("huge.tif"));
    EXPECT_NE(msg.find("20000 x 20000 pixels (4e+08 cells): larger than the 1e+08 cells read"), std::string::npos)
        << msg;
    // A PNG header announcing 20000 x 20000 16-bit pixels, with no pixels behind it.
    std::string png = std::string("\x89PNG\r\n\x1a\n", 8);
    std::string ihdr;
    put_u32(ihdr, 20000);
    put_u32(ihdr, 20000);
    ihdr += std::string("\x10\x00\x00\x00\x00", 5);
    png += chunk("IHDR", ihdr) + chunk("IEND", "");
    std::ofstream(dir.file("huge.png"), std::ios::binary) << png;
    EXPECT_NE(refusal(dir.file("huge.png")).find("larger than the 1e+08 cells read"), std::string::npos);
    // The limit is a setting.
    write_geotiff(small_map(), dir.file("m.tif"));
    DemReadOptions o;
    o.max_cells = 100;
    EXPECT_NE(refusal(dir.file("m.tif"), o).find("20 x 30 pixels"), std::string::npos);
}

TEST(DemInput, WhatIsNoRasterIsBadInput)
{
    TempDir dir;
    EXPECT_NE(refusal(dir.write("text.tif", "hello\n")).find("not a raster this program reads"), std::string::npos);
    EXPECT_EQ(refusal(dir.write("empty.tif", "")).rfind(dir.file("empty.tif") + ": not a raster", 0), 0u);
    EXPECT_EQ(refusal(dir.path()), dir.path() + ": is a folder, not a file");
    EXPECT_EQ(refusal("/dev/zero"), "/dev/zero: not a regular file (a device, pipe or socket)");
    fs::create_symlink("b.tif", dir.file("a.tif"));
    fs::create_symlink("a.tif", dir.file("b.tif"));
    EXPECT_EQ(refusal(dir.file("a.tif")),
              dir.file("a.tif") + ": a symbolic link loop (too many levels of symbolic links)");
    // A PNG cut short: GDAL's libpng messages go into the refusal, none to stderr.
    write_png16(small_map(), dir.file("m.png"));
    fs::resize_file(dir.file("m.png"), fs::file_size(dir.file("m.png")) / 2);
    ::testing::internal::CaptureStderr();
    EXPECT_NE(refusal(dir.file("m.png")), "");
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(DemInput, NarrowNoDataStripesDoNotHideTheCrater)
{
    SyntheticCrater c;
    c.shape.q = 0.6;
    const ElevationMap full = render_synthetic(c);
    ElevationMap striped = full;
    for (int r = 0; r < striped.rows; ++r)
        for (int col = 0; col < striped.cols; col += 7)
            striped.elevation_m[static_cast<std::size_t>(r) * striped.cols + col] = std::nanf("");
    AnalysisOptions o;
    o.crater.grain_diameter_m = c.grain_diameter_m;
    const CraterAnalysis a = analyze(full, o), b = analyze(striped, o);
    ASSERT_EQ(a.crater.status, CraterStatus::Found);
    ASSERT_EQ(b.crater.status, CraterStatus::Found) << b.crater.message;
    EXPECT_NEAR(b.crater.metrics.area_m2, a.crater.metrics.area_m2, 0.02 * a.crater.metrics.area_m2);
    EXPECT_NEAR(b.crater.metrics.l_x_m, a.crater.metrics.l_x_m, 0.02 * a.crater.metrics.l_x_m);
    EXPECT_EQ(b.classification().label, a.classification().label);
    EXPECT_NEAR(b.reference.level_m, a.reference.level_m, 1e-5);
}

/// A 400 m x 400 m tile (1 m cells) on a 1 % regional slope with value noise of 5 cm, holding
/// paraboloid craters (no rim): {x, z, radius, depth}, m.
struct TileCrater {
    double x, z, radius, depth;
};
ElevationMap crater_tile(const std::vector<TileCrater>& craters)
{
    ElevationMap m;
    m.rows = m.cols = 400;
    m.cell_size_m = 1.0;
    m.origin_x_m = m.origin_z_m = -200.0;
    m.elevation_m.resize(400 * 400);
    for (int r = 0; r < 400; ++r)
        for (int c = 0; c < 400; ++c) {
            const PlanePoint p = cell_centre(m, r, c);
            const std::uint32_t h =
                static_cast<std::uint32_t>(r) * 2654435761u ^ static_cast<std::uint32_t>(c) * 40503u;
            double e = 1000.0 + 0.01 * p.x_m + 0.05 * (static_cast<double>(h % 1000) / 1000.0 - 0.5);
            for (const TileCrater& k : craters) {
                const double rho2 = (std::pow(p.x_m - k.x, 2) + std::pow(p.z_m - k.z, 2)) / (k.radius * k.radius);
                if (rho2 < 1) e -= k.depth * (1 - rho2);
            }
            m.elevation_m[static_cast<std::size_t>(r) * 400 + c] = static_cast<float>(e);
        }
    return m;
}

TEST(CraterSelection, EachCraterOfATileIsMeasuredAloneInItsWindow)
{
    // Three craters, one near the tile's edge; each measured by its centre and a window of 2.5 radii.
    const std::vector<TileCrater> craters = {{-80, -60, 25, 5}, {40, 50, 35, 7}, {165, -150, 20, 4}};
    const ElevationMap tile = crater_tile(craters);
    for (const TileCrater& k : craters) {
        AnalysisOptions o;
        o.reference.fit_plane = true;
        o.crater.impact_point = PlanePoint{k.x + 3.0, k.z - 2.0};  // near the centre, as a user would click
        o.window_radius_m = 2.5 * k.radius;
        const CraterAnalysis a = analyze(tile, o);
        ASSERT_EQ(a.crater.status, CraterStatus::Found) << a.crater.message;
        const CraterMetrics& m = a.crater.metrics;
        // The paraboloid cut at the threshold: radius R sqrt(1 - t / depth).
        const double area = M_PI * k.radius * k.radius * (1 - m.threshold_m / k.depth);
        EXPECT_LT(std::abs(m.area_m2 / area - 1), 0.03) << k.x << ": " << m.area_m2 << " vs " << area;
        EXPECT_LT(std::hypot(m.centroid_x_m - k.x, m.centroid_z_m - k.z), 1.0) << k.x;
        EXPECT_NEAR(a.reference.slope_x, 0.01, 1e-3) << k.x;
        EXPECT_EQ(m.pit_count, 1) << k.x << ": the window holds this crater only";
        EXPECT_FALSE(m.touches_map_edge) << k.x;
        EXPECT_LE(a.map.cols, static_cast<int>(5 * k.radius) + 1);
    }
    // Without a window, the crater nearest the point is still the one measured, among three pits.
    AnalysisOptions o;
    o.reference.fit_plane = true;
    o.crater.impact_point = PlanePoint{30, 40};
    const CraterAnalysis whole = analyze(tile, o);
    ASSERT_EQ(whole.crater.status, CraterStatus::Found);
    EXPECT_LT(std::hypot(whole.crater.metrics.centroid_x_m - 40, whole.crater.metrics.centroid_z_m - 50), 1.0);
    EXPECT_EQ(whole.crater.metrics.pit_count, 3);
    // A window off the tile, or of fewer than 16 cells a side, is refused with the numbers.
    o.window_radius_m = 30.0;
    o.crater.impact_point = PlanePoint{500, 0};
    try {
        analyze(tile, o);
        ADD_FAILURE() << "a window off the map was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("x -200..200 m"), std::string::npos) << e.what();
    }
    o.window_radius_m = 7.0;
    o.crater.impact_point = PlanePoint{0, 0};
    EXPECT_THROW(analyze(tile, o), InputError);
    ElevationMap holed = tile;  // a window on a no-data patch
    for (int r = 0; r < 100; ++r)
        for (int c = 0; c < 100; ++c) holed.elevation_m[static_cast<std::size_t>(r) * 400 + c] = NAN;
    o.window_radius_m = 30.0;
    o.crater.impact_point = PlanePoint{-150, -150};
    try {
        analyze(holed, o);
        ADD_FAILURE() << "an all-no-data window was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("holds no data"), std::string::npos) << e.what();
    }
}

TEST(CraterSelection, AWindowIsReadAloneFromAMosaicLargerThanTheLimit)
{
    // A north-up mosaic of 40 000 x 40 000 one-metre cells (1.6e9: sixteen times the default limit,
    // 6.4 GB as floats), tiled and sparse on disk, with the crater tile written at x 10 000 m,
    // z -5 000 m (its lower left corner). Whole, it is refused from its header; a window (--radius)
    // is read alone, the same cells as the tile's, and its crater measures as in the tile.
    const TempDir dir;
    const std::string path = dir.file("mosaic.tif");
    const std::vector<TileCrater> craters = {{-80, -60, 25, 5}, {40, 50, 35, 7}};
    const ElevationMap tile = crater_tile(craters);
    {
        GDALAllRegister();
        char** co = CSLSetNameValue(nullptr, "SPARSE_OK", "TRUE");
        co = CSLSetNameValue(co, "TILED", "YES");
        GDALDataset* ds =
            GetGDALDriverManager()->GetDriverByName("GTiff")->Create(path.c_str(), 40000, 40000, 1, GDT_Float32, co);
        CSLDestroy(co);
        ASSERT_NE(ds, nullptr);
        double gt[6] = {-20000, 1, 0, 20000, 0, -1};
        ds->SetGeoTransform(gt);
        for (int t = 0; t < tile.rows; ++t)  // tile row t at z = -5000 + t + 0.5: file row 24 999 - t
            ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(
                          GF_Write, 30000, 24999 - t, tile.cols, 1,
                          const_cast<float*>(&tile.elevation_m[static_cast<std::size_t>(t) * tile.cols]), tile.cols, 1,
                          GDT_Float32, 0, 0),
                      CE_None);
        GDALClose(ds);
    }
    EXPECT_LT(fs::file_size(path), 8u << 20) << "sparse on disk";
    EXPECT_NE(refusal(path).find("cells"), std::string::npos) << refusal(path);

    const TileCrater& k = craters[1];
    DemReadOptions o;
    o.window_radius_m = 2.5 * k.radius;
    o.window_centre_m = std::array<double, 2>{10200 + k.x, -4800 + k.z};
    o.max_cells = 40000;  // the window's 90 x 90 cells, not the mosaic's
    const ElevationMap window = read_dem(path, o);
    EXPECT_LE(window.cols, static_cast<int>(5 * k.radius) + 4);
    EXPECT_LE(window.rows, static_cast<int>(5 * k.radius) + 4);
    for (int r = 0; r < window.rows; ++r)
        for (int c = 0; c < window.cols; ++c) {
            const int tr = static_cast<int>(std::lround(window.origin_z_m + 5000 + r)),
                      tc = static_cast<int>(std::lround(window.origin_x_m - 10000 + c));
            ASSERT_EQ(window.at(r, c), tile.at(tr, tc)) << r << ", " << c;
        }
    AnalysisOptions a;
    a.reference.fit_plane = true;
    a.crater.impact_point = PlanePoint{10200 + k.x + 3.0, -4800 + k.z - 2.0};
    a.window_radius_m = *o.window_radius_m;
    const CraterAnalysis got = analyze(window, a);
    ASSERT_EQ(got.crater.status, CraterStatus::Found) << got.crater.message;
    const double area = M_PI * k.radius * k.radius * (1 - got.crater.metrics.threshold_m / k.depth);
    EXPECT_LT(std::abs(got.crater.metrics.area_m2 / area - 1), 0.03);
    EXPECT_EQ(got.crater.metrics.pit_count, 1);
    // A window off the mosaic: refused with its extent.
    o.window_centre_m = std::array<double, 2>{50000, 0};
    EXPECT_NE(refusal(path, o).find("x -20000..20000 m"), std::string::npos) << refusal(path, o);
}

/// A GeoJSON feature collection: a point, then the polygon `ring` (x y pairs), in `crs` ("" none).
std::string geojson(const std::vector<std::array<double, 2>>& ring, const std::string& crs)
{
    std::string t = "{\"type\": \"FeatureCollection\",";
    if (!crs.empty()) t += "\"crs\": {\"type\": \"name\", \"properties\": {\"name\": \"" + crs + "\"}},";
    t += "\"features\": [{\"type\": \"Feature\", \"properties\": {}, \"geometry\": {\"type\": \"Point\", "
         "\"coordinates\": [0, 0]}}, {\"type\": \"Feature\", \"properties\": {}, \"geometry\": {\"type\": "
         "\"Polygon\", \"coordinates\": [[";
    char buf[96];
    for (std::size_t i = 0; i <= ring.size(); ++i) {
        const auto& p = ring[i % ring.size()];
        std::snprintf(buf, sizeof buf, "%s[%.12f, %.12f]", i ? ", " : "", p[0], p[1]);
        t += buf;
    }
    return t + "]]}}]}";
}

TEST(OutlineInput, GisPolygonsAndMasksGiveThePlanformInMetres)
{
    const TempDir dir;
    // An ellipse of semi-axes 3000 m and 1800 m mapped in UTM (EPSG:32633), then in degrees (GeoJSON's
    // default CRS, WGS 84) about lon 15, lat 36 on the WGS 84 sphere (R = 6378137 m).
    const double a = 3000, b = 1800, area = M_PI * a * b, R = 6378137.0, lat0 = 36.0;
    std::vector<std::array<double, 2>> utm, lonlat;
    for (int k = 0; k < 720; ++k) {
        const double t = 2 * M_PI * k / 720;
        utm.push_back({500000 + a * std::cos(t), 4000000 + b * std::sin(t)});
        lonlat.push_back({15.0 + a * std::cos(t) / (R * std::cos(lat0 * M_PI / 180)) * 180 / M_PI,
                          lat0 + b * std::sin(t) / R * 180 / M_PI});
    }
    for (const auto& [name, text] : {std::pair{"utm.geojson", geojson(utm, "urn:ogc:def:crs:EPSG::32633")},
                                     std::pair{"lonlat.geojson", geojson(lonlat, "")}}) {
        OutlineInfo info;
        const CraterMeasurement m = measure_outline(read_outline(dir.write(name, text), {}, &info));
        ASSERT_EQ(m.status, CraterStatus::Found) << name << ": " << m.message;
        EXPECT_EQ(info.kind, "vector");
        EXPECT_EQ(info.feature, 1) << name << ": the point before it is no outline";
        EXPECT_LT(std::abs(m.metrics.area_m2 / area - 1), 0.002) << name << " " << m.metrics.area_m2;
        EXPECT_LT(std::abs(m.metrics.l_x_m / (2 * a) - 1), 0.002) << name << " " << m.metrics.l_x_m;
        EXPECT_LT(std::abs(m.metrics.l_z_m / (2 * b) - 1), 0.002) << name << " " << m.metrics.l_z_m;
        EXPECT_EQ(classify_shape(m.metrics).shape, ShapeClass::Ellipse) << name;
    }
    // A feature that is no polygon, and a file with no polygon, are refused.
    OutlineReadOptions point;
    point.feature = 0;
    EXPECT_THROW(read_outline(dir.file("utm.geojson"), point), InputError);
    EXPECT_THROW(read_outline(dir.write("points.geojson",
                                        "{\"type\": \"FeatureCollection\", \"features\": [{\"type\": \"Feature\", "
                                        "\"properties\": {}, \"geometry\": {\"type\": \"Point\", \"coordinates\": "
                                        "[1, 2]}}]}")),
                 InputError);
    // A mask: a byte GeoTIFF of 10 m pixels with a disk of radius 600 m set to 255.
    GDALAllRegister();
    const std::string mask = dir.file("mask.tif");
    GDALDataset* ds =
        GetGDALDriverManager()->GetDriverByName("GTiff")->Create(mask.c_str(), 200, 200, 1, GDT_Byte, nullptr);
    ASSERT_NE(ds, nullptr);
    double gt[6] = {1000.0, 10.0, 0.0, 5000.0, 0.0, -10.0};
    ds->SetGeoTransform(gt);
    std::vector<std::uint8_t> cells(200 * 200, 0);
    for (int r = 0; r < 200; ++r)
        for (int c = 0; c < 200; ++c)
            if (std::hypot(c + 0.5 - 100, r + 0.5 - 100) * 10 < 600) cells[static_cast<std::size_t>(r) * 200 + c] = 255;
    ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 200, 200, cells.data(), 200, 200, GDT_Byte, 0, 0),
              CE_None);
    GDALClose(ds);
    OutlineInfo info;
    const CraterMeasurement disk = measure_outline(read_outline(mask, {}, &info));
    ASSERT_EQ(disk.status, CraterStatus::Found);
    EXPECT_EQ(info.kind, "mask");
    EXPECT_LT(std::abs(disk.metrics.area_m2 / (M_PI * 600 * 600) - 1), 0.01) << disk.metrics.area_m2;
    EXPECT_LT(std::abs(disk.metrics.d_area_m / 1200 - 1), 0.005) << disk.metrics.d_area_m;
    EXPECT_EQ(classify_shape(disk.metrics).shape, ShapeClass::Circle);
    // An empty mask has no outline.
    ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(dir.file("empty.tif").c_str(), 50, 50, 1, GDT_Byte,
                                                                  nullptr);
    ds->SetGeoTransform(gt);
    GDALClose(ds);
    EXPECT_THROW(read_outline(dir.file("empty.tif")), InputError);
}

/// Gives a GeoTIFF the lunar equirectangular CRS (projected, metres, on the Moon's sphere).
void set_lunar_projection(const std::string& tif)
{
    GDALAllRegister();
    GDALDataset* src = static_cast<GDALDataset*>(GDALOpen(tif.c_str(), GA_Update));
    ASSERT_NE(src, nullptr);
    OGRSpatialReference srs;
    srs.importFromProj4("+proj=eqc +lat_ts=0 +lon_0=0 +x_0=0 +y_0=0 +R=1737400 +units=m +no_defs");
    char* wkt = nullptr;
    srs.exportToWkt(&wkt);
    src->SetProjection(wkt);
    CPLFree(wkt);
    GDALClose(src);
}

/// GDAL's copy of `tif` in another format (driver), written to `out`.
void copy_raster(const std::string& tif, const char* driver, const std::string& out)
{
    GDALDriver* d = GetGDALDriverManager()->GetDriverByName(driver);
    ASSERT_NE(d, nullptr) << driver << " is a driver of Debian's GDAL";
    GDALDataset* src = static_cast<GDALDataset*>(GDALOpen(tif.c_str(), GA_ReadOnly));
    GDALDataset* copy = d->CreateCopy(out.c_str(), src, FALSE, nullptr, nullptr, nullptr);
    ASSERT_NE(copy, nullptr) << driver << ": " << CPLGetLastErrorMsg();
    GDALClose(copy);
    GDALClose(src);
}

TEST(DemInput, PlanetaryFormatsReadAsTheirGeoTiff)
{
    // A lunar crater in a projected CRS (equirectangular on the Moon's sphere, metres), written as
    // a GeoTIFF and copied by GDAL to ISIS3 (.cub, the USGS cube) and PDS4 (.xml label + image):
    // each reads to the same cells, pixel size and crater.
    SyntheticCrater c = lunar_crater();
    c.base_level_m = -1200.0;  // below the datum, as lunar elevations often are
    TempDir dir;
    const std::string tif = dir.file("crater.tif");
    write_geotiff(render_synthetic(c), tif);
    set_lunar_projection(tif);
    AnalysisOptions o;
    o.crater.grain_diameter_m = c.grain_diameter_m;
    DemInfo tif_info;
    const ElevationMap reference = read_dem(tif, {}, &tif_info);
    const CraterAnalysis expected = analyze(reference, o);
    ASSERT_EQ(expected.crater.status, CraterStatus::Found);
    for (const auto& [driver, name] : {std::pair{"ISIS3", "crater.cub"}, std::pair{"PDS4", "crater.xml"}}) {
        copy_raster(tif, driver, dir.file(name));
        DemInfo info;
        const ElevationMap m = read_dem(dir.file(name), {}, &info);
        EXPECT_EQ(info.driver, driver);
        EXPECT_EQ(m.rows, reference.rows) << driver;
        EXPECT_EQ(m.cols, reference.cols) << driver;
        EXPECT_NEAR(m.cell_size_m, 10.0, 1e-9) << driver;
        EXPECT_NEAR(m.origin_x_m, reference.origin_x_m, 1e-6) << driver;
        EXPECT_NEAR(m.origin_z_m, reference.origin_z_m, 1e-6) << driver;
        const CraterAnalysis a = analyze(m, o);
        ASSERT_EQ(a.crater.status, CraterStatus::Found) << driver << ": " << a.crater.message;
        EXPECT_NEAR(a.crater.metrics.area_m2, expected.crater.metrics.area_m2, 1e-6 * expected.crater.metrics.area_m2)
            << driver;
        EXPECT_NEAR(a.reference.level_m + m.reference_level_m, expected.reference.level_m + reference.reference_level_m,
                    1e-3)
            << driver << ": the absolute level (-1200 m)";
        EXPECT_EQ(a.shape.shape, expected.shape.shape) << driver;
    }
}

TEST(DemInput, AKnownCraterOnATiltedNoisySurfaceMeasuresTheSameInEveryFormatAndPixelSize)
{
    // A lunar ellipse (1 km long, q 0.6) with 0.5 m of value noise, on a surface sloping 10 % in x and
    // -4 % in z, a second crater 250 m across 900 m away and a 200 m no-data patch in the far field;
    // written as GeoTIFF (projected, metres), ISIS3, PDS4 and 16-bit PNG, and at half the pixel
    // size. Each is read and analysed as `analyze --dem` does (plane, grain size `auto`): the slope
    // removed, a terrain (no grain caps), the analytic metrics within 2 %, the class right.
    const auto render = [](double cell) {
        SyntheticCrater c = lunar_crater();
        c.shape.q = 0.6;
        c.noise_m = 0.5;
        c.cell_size_m = cell;
        c.map_size_factor = 3.0;
        ElevationMap m = render_synthetic(c);
        SyntheticCrater small = c;
        small.shape.q = 1.0;
        small.length_m = 250.0;
        small.depth_m = 40.0;
        small.rim_height_m = 5.0;
        small.noise_m = 0.0;
        small.centre_x_m = 850.0;
        small.centre_z_m = 300.0;
        small.map_size_factor = c.map_size_factor * c.length_m / small.length_m;  // the same grid
        const ElevationMap other = render_synthetic(small);
        EXPECT_EQ(other.elevation_m.size(), m.elevation_m.size());
        for (int r = 0; r < m.rows; ++r)
            for (int col = 0; col < m.cols; ++col) {
                const PlanePoint p = cell_centre(m, r, col);
                float& v = m.elevation_m[static_cast<std::size_t>(r) * m.cols + col];
                v += other.at(r, col) + static_cast<float>(0.10 * p.x_m - 0.04 * p.z_m);
                if (std::abs(p.x_m + 1000) < 100 && std::abs(p.z_m + 900) < 100) v = NAN;
            }
        return std::pair{c, m};
    };
    const auto [crater, map] = render(10.0);
    TempDir dir;
    const std::string tif = dir.file("crater.tif");
    write_geotiff(map, tif);
    set_lunar_projection(tif);
    std::vector<std::string> files = {tif};
    for (const auto& [driver, name] : {std::pair{"ISIS3", "crater.cub"}, std::pair{"PDS4", "crater.xml"}}) {
        copy_raster(tif, driver, dir.file(name));
        files.push_back(dir.file(name));
    }
    write_png16(map, dir.file("crater.png"));
    files.push_back(dir.file("crater.png"));
    write_geotiff(render(5.0).second, dir.file("fine.tif"));
    files.push_back(dir.file("fine.tif"));

    AnalysisOptions o;
    o.reference.fit_plane = true;
    o.estimate_grain_diameter = true;
    double first_area = 0;
    for (const std::string& f : files) {
        const CraterAnalysis a = analyze(read_dem(f), o);
        ASSERT_EQ(a.crater.status, CraterStatus::Found) << f << ": " << a.crater.message;
        EXPECT_EQ(a.grain_diameter_source, GrainDiameterSource::Unknown) << f << ": " << a.grain_scale->message;
        EXPECT_NEAR(a.reference.slope_x, 0.10, 2e-3) << f;
        EXPECT_NEAR(a.reference.slope_z, -0.04, 2e-3) << f;
        const CraterMetrics& m = a.crater.metrics;
        const AnalyticMetrics exact = analytic_metrics(crater, m.threshold_m);
        EXPECT_NEAR(m.area_m2 / exact.area_m2, 1.0, 0.02) << f;
        EXPECT_NEAR(m.l_x_m / exact.l_x_m, 1.0, 0.02) << f;
        EXPECT_NEAR(m.l_z_m / exact.l_z_m, 1.0, 0.02) << f;
        EXPECT_NEAR(m.max_depth_m / crater.depth_m, 1.0, 0.02) << f;
        EXPECT_EQ(a.shape.shape, ShapeClass::Ellipse) << f;
        EXPECT_FALSE(m.touches_no_data) << f;
        if (first_area == 0) first_area = m.area_m2;
        EXPECT_NEAR(m.area_m2 / first_area, 1.0, 0.02) << f << ": the same metres in every file";
    }
}

}  // namespace
}  // namespace cratersim::morphology
