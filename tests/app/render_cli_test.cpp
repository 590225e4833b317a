// SPDX-License-Identifier: MIT
// `cratersim render` as users run it: PNGs of the requested size beside the run file, exit code 2
// and nothing written for bad input.
#include <filesystem>

#include <gtest/gtest.h>

#include "io/run_file.h"
#include "render/image.h"
#include "tests/render/synthetic_bed.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::run_cratersim;
using testing::TempDir;

io::RunFile small_run(bool with_trajectory)
{
    io::RunFile run;
    run.scene = load_default_scene();
    run.grains = testing::synthetic_bed(0.03, 1.25e-3, 3, 0.012, 0.005);
    if (with_trajectory) {
        const Trajectory t = testing::straight_trajectory(10, {-0.02, -0.0125, 0.0}, {-0.002, -0.0035, 0.0}, 9e-3);
        run.trajectory = t;
    }
    return run;
}

TEST(RenderCli, WritesEachViewAtTheRequestedSize)
{
    TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run(true));
    for (const std::vector<std::string>& extra : {std::vector<std::string>{"--view", "top"},
                                                  {"--view", "oblique"},
                                                  {"--view", "trajectory", "--plane", "side"}}) {
        std::vector<std::string> args{"render", path, "--size", "320x240"};
        args.insert(args.end(), extra.begin(), extra.end());
        const auto r = run_cratersim(args);
        EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    for (const char* name : {"run_top.png", "run_oblique.png", "run_trajectory_side.png"}) {
        const render::Image img = render::read_png(dir.file(name));
        EXPECT_EQ(img.width, 320) << name;
        EXPECT_EQ(img.height, 240) << name;
    }
    const auto j = run_cratersim({"render", path, "--json", "--out", dir.file("x.png")});
    EXPECT_EQ(j.exit_code, 0) << j.err;
    EXPECT_NE(j.out.find("\"width_px\": 1024"), std::string::npos) << j.out;
    EXPECT_TRUE(std::filesystem::exists(dir.file("x.png")));
}

TEST(RenderCli, BadInputExitsTwoAndWritesNothing)
{
    TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run(false));
    const auto before = dir.entries();

    const auto size = run_cratersim({"render", path, "--size", "10x5000000"});
    EXPECT_EQ(size.exit_code, 2);
    EXPECT_EQ(size.err,
              "cratersim: error: --size 10x5000000: image size is not supported: allowed 16 to 8192 pixels a side\n");

    const auto malformed = run_cratersim({"render", path, "--size", "big"});
    EXPECT_EQ(malformed.exit_code, 2);
    EXPECT_EQ(malformed.err, "cratersim: error: --size big: expected WIDTHxHEIGHT in pixels, e.g. 1024x768\n");

    const auto traj = run_cratersim({"render", path, "--view", "trajectory"});
    EXPECT_EQ(traj.exit_code, 2);
    EXPECT_EQ(traj.err,
              "cratersim: error: " + path + ": holds no projectile trajectory (/trajectory): nothing to draw\n");

    EXPECT_EQ(run_cratersim({"render", path, "--view", "sideways"}).exit_code, 2);
    EXPECT_EQ(dir.entries(), before);
}

}  // namespace
}  // namespace cratersim

namespace cratersim {
namespace {

TEST(AnalyzeRunCli, WritesMapMetricsAndClassIntoTheRunFile)
{
    TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run(true));
    const auto r = run_cratersim({"analyze", path, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("\"shape_class\": \"circle\""), std::string::npos) << r.out;
    const io::RunFile back = io::read_run_file(path);
    ASSERT_TRUE(back.elevation.has_value());
    ASSERT_TRUE(back.crater_class.has_value());
    EXPECT_EQ(back.crater_class->label, "circle");
    EXPECT_FALSE(back.crater_metrics.empty());
    EXPECT_TRUE(back.grains.has_value());  // the rest of the run is kept

    const auto outline = run_cratersim({"render", path, "--view", "outline", "--size", "400x400"});
    EXPECT_EQ(outline.exit_code, 0) << outline.err;
    EXPECT_TRUE(std::filesystem::exists(dir.file("run_outline.png")));
}

TEST(AnalyzeRunCli, RunWithoutGrainsIsBadInput)
{
    TempDir dir;
    const std::string path = dir.file("empty.h5");
    io::RunFile run;
    run.scene = load_default_scene();
    io::write_run_file(path, run);
    const auto r = run_cratersim({"analyze", path});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "cratersim: error: " + path + ": holds no grain field (neither /grains nor /bed)\n");
}

}  // namespace
}  // namespace cratersim
