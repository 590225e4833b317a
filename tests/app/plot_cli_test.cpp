// SPDX-License-Identifier: MIT
// `cratersim plot` as users run it: charts of a real sweep summary (tests/data/sweep/, 4
// cases of `cratersim sweep`), the default output beside the summary, --json, the command line in
// the file, refusals with exit code 2, and nothing to draw as a warning with exit code 0.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "render/chart.h"
#include "render/image.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::run_cratersim;
using testing::TempDir;

const std::string kSample = std::string(CRATERSIM_TEST_DATA_DIR) + "/sweep/summary.csv";

TEST(PlotCli, DrawsChartsOfARealSummary)
{
    TempDir dir;
    const std::string summary = dir.write("summary.csv", testing::read_file(kSample));
    // Every chart is drawn in-process by sweep_charts_test; here a map, a table, a law and a fit.
    for (const char* chart : {"alpha-fr", "shape-fate", "deq-h", "penetration"}) {
        const auto r = run_cratersim({"plot", summary, "--chart", chart, "--json"});
        EXPECT_EQ(r.exit_code, 0) << chart << ": " << r.err;
        EXPECT_NE(r.out.find("\"chart\": \"" + std::string(chart) + "\""), std::string::npos) << r.out;
        EXPECT_NE(r.out.find("\"cases\": "), std::string::npos) << r.out;
        EXPECT_NE(r.out.find("\"notes\": "), std::string::npos) << r.out;
        const std::string png = dir.file(std::string(chart) + ".png");  // default: beside the summary
        ASSERT_TRUE(std::filesystem::exists(png)) << chart;
        EXPECT_GT(render::read_png(png).width, 0);
        bool command = false;
        for (const auto& [k, v] : render::read_png_text(png))
            command = command || (k == "Comment" && v.find("cratersim plot") == 0 &&
                                  v.find("--chart " + std::string(chart)) != std::string::npos);
        EXPECT_TRUE(command) << chart;
    }
    const auto svg = run_cratersim({"plot", summary, "--chart", "shape-fate", "--out", dir.file("m.svg")});
    EXPECT_EQ(svg.exit_code, 0) << svg.err;
    const std::string text = testing::read_file(dir.file("m.svg"));
    EXPECT_NE(text.find("<desc>"), std::string::npos);
    EXPECT_NE(text.find("--chart shape-fate"), std::string::npos);
}

TEST(PlotCli, BadInputExitsTwoWithOneLine)
{
    TempDir dir;
    const std::string summary = dir.write("summary.csv", testing::read_file(kSample));
    const auto unknown = run_cratersim({"plot", summary, "--chart", "pie"});
    EXPECT_EQ(unknown.exit_code, 2);
    EXPECT_NE(unknown.err.find("--chart: 'pie': no such chart (allowed alpha-fr, "), std::string::npos) << unknown.err;
    const auto ext = run_cratersim({"plot", summary, "--chart", "deq-h", "--out", dir.file("x.jpg")});
    EXPECT_EQ(ext.exit_code, 2);
    EXPECT_NE(ext.err.find("allowed .png, .svg"), std::string::npos) << ext.err;
    const std::string no_fate = dir.write("nofate.csv", "case,status,froude\na,done,1\n");
    const auto missing = run_cratersim({"plot", no_fate, "--chart", "shape-fate"});
    EXPECT_EQ(missing.exit_code, 2);
    EXPECT_NE(missing.err.find(no_fate + ":1: fate: no such column"), std::string::npos) << missing.err;
    EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1);
    const auto absent = run_cratersim({"plot", dir.file("absent.csv"), "--chart", "deq-h"});
    EXPECT_EQ(absent.exit_code, 2);
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"nofate.csv", "summary.csv"}));  // nothing written
}

TEST(PlotCli, NothingToDrawIsAWarningNotAFailure)
{
    TempDir dir;
    const std::string summary = dir.write("summary.csv", "case,status,fate,crater_class\na,failed,,\nb,pending,,\n");
    const auto r = run_cratersim({"plot", summary, "--chart", "shape-fate", "--json"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("nothing to draw"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("needs done cases with fate and crater_class"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("\"written\": false"), std::string::npos) << r.out;
    EXPECT_FALSE(std::filesystem::exists(dir.file("shape-fate.png")));
}

}  // namespace
}  // namespace cratersim
