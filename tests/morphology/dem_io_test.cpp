// SPDX-License-Identifier: MIT
// GeoTIFF and PNG round trips (values, no-data, pixel size, origin, orientation), external files
// without metadata, and the colour PNG.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/errors.h"
#include "morphology/dem_io.h"

namespace cratersim::morphology {
namespace {

namespace fs = std::filesystem;

class DemIo : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::temp_directory_path() /
               ("cratersim_dem_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
        // An asymmetric map (so a flip would show), with a no-data cell.
        map_.rows = 30;
        map_.cols = 40;
        map_.cell_size_m = 0.5e-3;
        map_.origin_x_m = -0.01;
        map_.origin_z_m = -0.0075;
        map_.reference_level_m = 1.25e-3;
        for (int r = 0; r < map_.rows; ++r)
            for (int c = 0; c < map_.cols; ++c) map_.elevation_m.push_back(static_cast<float>(1e-4 * r - 2e-5 * c * c));
        map_.elevation_m[5 * 40 + 7] = std::nanf("");
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    fs::path dir_;
    ElevationMap map_;
};

TEST_F(DemIo, GeoTiffRoundTripIsExact)
{
    write_geotiff(map_, path("m.tif"));
    const ElevationMap back = read_dem(path("m.tif"));
    EXPECT_EQ(back, map_);  // bitwise, NaN included
}

TEST_F(DemIo, PixelSizeOverridesAndIsRequired)
{
    write_geotiff(map_, path("m.tif"));
    DemReadOptions o;
    o.pixel_size_m = 2e-3;
    const ElevationMap back = read_geotiff(path("m.tif"), o);
    EXPECT_DOUBLE_EQ(back.cell_size_m, 2e-3);
    EXPECT_EQ(back.elevation_m.size(), map_.elevation_m.size());

    // A plain 16-bit PNG from elsewhere: no pixel size, no scale.
    cv::Mat img(10, 12, CV_16U, cv::Scalar(1000));
    img.at<std::uint16_t>(0, 0) = 0;
    ASSERT_TRUE(cv::imwrite(path("plain.png"), img));
    EXPECT_THROW(read_dem(path("plain.png")), InputError);
    DemReadOptions po;
    po.pixel_size_m = 1e-3;
    EXPECT_THROW(read_dem(path("plain.png"), po), InputError);  // still no scale
    po.z_scale_m = 1e-5;
    po.z_offset_m = -0.01;
    const ElevationMap plain = read_dem(path("plain.png"), po);
    EXPECT_EQ(plain.rows, 10);
    EXPECT_NEAR(plain.at(5, 5), -0.01 + 1000 * 1e-5, 1e-7);
    EXPECT_TRUE(std::isnan(plain.at(9, 0)));  // image row 0 is the north (largest z) row
}

TEST_F(DemIo, Png16RoundTripWithinHalfACount)
{
    write_png16(map_, path("m.png"));
    const ElevationMap back = read_dem(path("m.png"));
    ASSERT_EQ(back.rows, map_.rows);
    ASSERT_EQ(back.cols, map_.cols);
    EXPECT_DOUBLE_EQ(back.cell_size_m, map_.cell_size_m);
    EXPECT_DOUBLE_EQ(back.origin_x_m, map_.origin_x_m);
    EXPECT_DOUBLE_EQ(back.origin_z_m, map_.origin_z_m);
    EXPECT_DOUBLE_EQ(back.reference_level_m, map_.reference_level_m);
    float lo = 1, hi = -1;
    for (float v : map_.elevation_m)
        if (!std::isnan(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    const double half_count = 0.5 * (hi - lo) / 65534.0;
    for (std::size_t i = 0; i < map_.elevation_m.size(); ++i) {
        if (std::isnan(map_.elevation_m[i])) {
            EXPECT_TRUE(std::isnan(back.elevation_m[i]));
            continue;
        }
        EXPECT_NEAR(back.elevation_m[i], map_.elevation_m[i], half_count * 1.01 + 1e-9) << i;
    }
}

TEST_F(DemIo, ColorPngHasTheMapAndABar)
{
    write_color_png(map_, path("c.png"), {{-0.005, -0.002}, {0.005, -0.002}, {0.0, 0.004}});
    const cv::Mat img = cv::imread(path("c.png"));
    ASSERT_FALSE(img.empty());
    EXPECT_GT(img.cols, map_.cols * 8);  // upscaled plus the colour bar
    EXPECT_GE(img.rows, map_.rows * 8);
}

TEST_F(DemIo, Errors)
{
    // A missing input is bad input (exit 2), not a failure of the program.
    EXPECT_THROW(read_dem(path("missing.tif")), InputError);
    EXPECT_THROW(read_dem(path("missing.png")), InputError);
    EXPECT_THROW(write_geotiff(map_, path("no/such/dir/m.tif")), IoError);
    EXPECT_THROW(write_color_png(map_, path("no/such/dir/c.png")), IoError);
    EXPECT_THROW(write_geotiff(ElevationMap{}, path("e.tif")), InputError);
}

}  // namespace
}  // namespace cratersim::morphology
