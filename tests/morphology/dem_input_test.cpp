// SPDX-License-Identifier: MIT
// External elevation maps from hostile or careless sources: 8-bit images are counts, not metres;
// every number a file supplies is checked; sizes are bounded from the header; text is not a
// raster; narrow no-data gaps do not hide a crater.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <zlib.h>
#include <opencv2/imgcodecs.hpp>

#include "core/errors.h"
#include "morphology/analyze.h"
#include "morphology/dem_io.h"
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

}  // namespace
}  // namespace cratersim::morphology
