// SPDX-License-Identifier: MIT
// The shipped CI study (datasets/studies/ci_speed_accuracy.toml) end to end through the command:
// the reference on two seeds and eight settings on a ~2400-grain bed, about a minute on two
// cores. Every setting ends with a verdict, each failure named (the dt past the stability limit
// refused, the small beds at the wall band, the map of cell d too coarse); run again, nothing runs
// and study.csv is the same.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "pipeline/sweep_charts.h"
#include "render/chart.h"
#include "tests/support/test_support.h"

namespace cratersim::pipeline {
namespace {

namespace fs = std::filesystem;
using testing::read_file;
using testing::run_cratersim;
using testing::TempDir;

const std::string kStudies = std::string(CRATERSIM_TEST_DATA_DIR) + "/../../datasets/studies/";

TEST(StudyRun, ShippedCiStudyEndsWithEverySettingJudgedAndAResumeRunsNothing)
{
    TempDir dir;
    for (const char* f : {"ci_speed_accuracy.toml", "ci_base.toml"}) fs::copy_file(kStudies + f, dir.file(f));
    const std::vector<std::string> args{"study",
                                        "speed-accuracy",
                                        dir.file("ci_speed_accuracy.toml"),
                                        "--out",
                                        dir.file("out"),
                                        "--cache-dir",
                                        dir.file("beds"),
                                        "--jobs",
                                        "2",
                                        "--threads",
                                        "1"};
    const testing::CommandResult first = run_cratersim(args);
    ASSERT_EQ(first.exit_code, 0) << first.err;
    const SummaryTable t = read_summary_csv(dir.file("out/study.csv"));
    ASSERT_EQ(t.rows.size(), 11u);  // 2 reference seeds + 8 settings on seed 1 + 1 refused
    const std::size_t setting = t.column("setting", "test"), status = t.column("status", "test");
    const std::size_t failures = t.column("failures", "test"), err = t.column("normalized_error", "test");
    for (const auto& row : t.rows) {
        const std::string name = t.text(row, setting);
        if (name == "dt_s = 4e-06") {
            EXPECT_EQ(t.text(row, status), "refused");
            EXPECT_NE(t.text(row, failures).find("Rayleigh"), std::string::npos);
            continue;
        }
        EXPECT_EQ(t.text(row, status), "done") << name;
        if (name == "faithful") {
            EXPECT_EQ(t.number(row, err), 0.0);
        } else if (name == "diameter_m = 0.03") {
            EXPECT_NE(t.text(row, failures).find("wall band"), std::string::npos);
        } else if (name == "map_cell_diameters = 1") {
            EXPECT_NE(t.text(row, failures).find("map too coarse"), std::string::npos);
        } else if (name == "map_cell_diameters = 0.125") {
            EXPECT_EQ(t.text(row, failures).find("map too coarse"), std::string::npos);  // d/8 is fine
        }
    }
    EXPECT_EQ(render::read_png_text(dir.file("out/speed_accuracy.png")).size(), 2u);  // title, command
    EXPECT_TRUE(fs::is_regular_file(dir.file("out/speed_accuracy.svg")));
    const std::string csv = read_file(dir.file("out/study.csv"));

    const testing::CommandResult again = run_cratersim(args);
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_EQ(again.err.find("sweep: case-"), std::string::npos) << again.err;  // no case started
    EXPECT_EQ(read_file(dir.file("out/study.csv")), csv);
}

}  // namespace
}  // namespace cratersim::pipeline
