// SPDX-License-Identifier: MIT
// `cratersim bed` on bad input: exit 2, nothing written.
#include <string>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::run_cratersim;
using testing::TempDir;

TEST(BedCli, BadSceneExitsTwoAndWritesNothing)
{
    TempDir dir;
    const std::string scene = dir.write("bad.toml", "[bed]\npacking_fraction = 0.9\n[output]\npath = \"x.h5\"\n");
    const auto r = run_cratersim({"bed", scene, "--cache-dir", dir.file("cache")}, dir.path());
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err.rfind("cratersim: error: ", 0), 0u) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"bad.toml"});
}

TEST(BedCli, PackingFractionOutsideTheCalibrationIsBadInput)
{
    TempDir dir;
    const std::string scene = dir.write("low.toml", "[bed]\npacking_fraction = 0.505\n[output]\npath = \"x.h5\"\n");
    const auto r = run_cratersim({"bed", scene, "--cache-dir", dir.file("cache")}, dir.path());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("calibrated range"), std::string::npos) << r.err;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"low.toml"});
}

}  // namespace
}  // namespace cratersim
