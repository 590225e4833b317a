// SPDX-License-Identifier: MIT
// `cratersim analyze --dem` and `cratersim morphology-report` end to end: JSON keys, output files,
// exit codes for bad input.
#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "morphology/dem_io.h"
#include "morphology/synthetic.h"

namespace cratersim {
namespace {

namespace fs = std::filesystem;

struct CliResult {
    int code;
    std::string out;
};

CliResult run(const std::string& args)
{
    const std::string cmd = std::string(CRATERSIM_BINARY) + " " + args + " 2>/dev/null";
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
    std::string out;
    std::array<char, 4096> buf;
    while (pipe && std::fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
    const int status = pclose(pipe.release());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class AnalyzeCli : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::temp_directory_path() /
               ("cratersim_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::create_directories(dir_);
        morphology::SyntheticCrater c;
        c.shape.q = 0.6;  // an ellipse
        c.base_level_m = -0.002;
        morphology::write_geotiff(morphology::render_synthetic(c), (dir_ / "dem.tif").string());
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

TEST_F(AnalyzeCli, JsonSummaryAndOutputs)
{
    const CliResult r = run("analyze --dem " + (dir_ / "dem.tif").string() +
                            " --grain-diameter 2.5e-3 --json --out-dir " + (dir_ / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (const char* key : {"\"shape_class\": \"ellipse\"", "\"area_m2\"", "\"perimeter_m\"", "\"d_eq_m\"", "\"l_x_m\"",
                            "\"l_z_m\"", "\"max_depth_m\"", "\"reference_level_m\": -0.00"})
        EXPECT_NE(r.out.find(key), std::string::npos) << key << "\n" << r.out;
    for (const char* f : {"elevation.tif", "elevation_16bit.png", "elevation_color.png", "analysis.json"})
        EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
    // The 16-bit PNG written there analyses to the same class.
    const CliResult png =
        run("analyze --dem " + (dir_ / "out" / "elevation_16bit.png").string() + " --grain-diameter 2.5e-3 --json");
    EXPECT_EQ(png.code, 0);
    EXPECT_NE(png.out.find("\"shape_class\": \"ellipse\""), std::string::npos);
}

TEST_F(AnalyzeCli, CenterAndRadiusMeasureOneCraterOfATile)
{
    // Two craters 60 mm apart on one map: each is measured alone by its centre and a window.
    morphology::SyntheticCrater a, b;
    a.length_m = b.length_m = 0.03;
    a.map_size_factor = b.map_size_factor = 5.0;  // 150 mm a side, both on the same grid
    a.centre_x_m = -0.03, b.centre_x_m = 0.03;
    b.shape.q = 0.6;  // the second an ellipse
    ElevationMap map = morphology::render_synthetic(a);
    const ElevationMap other = morphology::render_synthetic(b);
    for (std::size_t i = 0; i < map.elevation_m.size(); ++i) map.elevation_m[i] += other.elevation_m[i];
    morphology::write_geotiff(map, (dir_ / "tile.tif").string());
    const std::string dem = "analyze --dem " + (dir_ / "tile.tif").string() + " --grain-diameter 2.5e-3 --json";
    const CliResult left = run(dem + " --center -0.03,0 --radius 0.03");
    const CliResult right = run(dem + " --center 0.03,0 --radius 0.03");
    ASSERT_EQ(left.code, 0) << left.out;
    ASSERT_EQ(right.code, 0) << right.out;
    EXPECT_NE(left.out.find("\"shape_class\": \"circle\""), std::string::npos) << left.out;
    EXPECT_NE(right.out.find("\"shape_class\": \"ellipse\""), std::string::npos) << right.out;
    EXPECT_NE(left.out.find("\"pit_count\": 1"), std::string::npos) << left.out;
    // A window off the map: exit 2, nothing written; --center with --impact-x is refused too.
    EXPECT_EQ(run(dem + " --center 5,5 --radius 0.03 --out-dir " + (dir_ / "off").string()).code, 2);
    EXPECT_FALSE(fs::exists(dir_ / "off"));
    EXPECT_EQ(run(dem + " --center 0,0 --impact-x 0").code, 2);
    EXPECT_EQ(run(dem + " --radius -1").code, 2);
}

TEST_F(AnalyzeCli, BadInputExitsTwo)
{
    EXPECT_EQ(run("analyze").code, 2);  // neither run file nor --dem
    EXPECT_EQ(run("analyze --dem /no/such/file.tif").code, 2);  // CLI11 ExistingFile
    EXPECT_EQ(run("analyze --dem " + (dir_ / "dem.tif").string() + " --pixel-size -1").code, 2);
    EXPECT_EQ(run("analyze run.h5").code, 2);  // run files: not in this build yet
}

TEST(MorphologyReportCli, WritesTheTable)
{
    const fs::path csv = fs::temp_directory_path() / "cratersim_stability_test.csv";
    const CliResult r = run("morphology-report --variants 1 --json --out " + csv.string());
    ASSERT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("\"fraction_unchanged\""), std::string::npos);
    EXPECT_TRUE(fs::exists(csv));
    fs::remove(csv);
}

}  // namespace
}  // namespace cratersim
