// SPDX-License-Identifier: MIT
// `cratersim info` as users run it: the built binary on a good and on a bad run file.
#include <fstream>

#include <gtest/gtest.h>

#include "tests/io/support.h"

namespace cratersim {
namespace {

using testing::CommandResult;
using testing::run_cratersim;
using testing::TempDir;

TEST(InfoCli, SummarisesAGoodFile)
{
    const TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, test::sample_run());

    const CommandResult text = run_cratersim({"info", path});
    EXPECT_EQ(text.exit_code, 0) << text.err;
    EXPECT_EQ(text.err, "");
    EXPECT_EQ(text.out.rfind("# run file " + path + "\n", 0), 0u) << text.out;
    EXPECT_NE(text.out.find("grains:\n  count: 50\n"), std::string::npos) << text.out;

    const CommandResult json = run_cratersim({"info", "--json", path});
    EXPECT_EQ(json.exit_code, 0) << json.err;
    EXPECT_EQ(json.out.rfind("{\n  \"run_file\": \"" + path + "\",\n  \"schema\": \"cratersim-run\"", 0), 0u)
        << json.out;
    EXPECT_EQ(json.out.back(), '\n');
    EXPECT_EQ(json.out[json.out.size() - 2], '}');
}

TEST(InfoCli, BadFileIsOneErrorLineAndExitCode2)
{
    const TempDir dir;
    const std::string path = dir.file("notes.txt");
    std::ofstream(path) << "not a run file\n";
    const CommandResult r = run_cratersim({"info", path});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(r.err, "cratersim: error: " + path + ": not an HDF5 file (no HDF5 signature; is it a run file?)\n");

    const CommandResult missing = run_cratersim({"info", dir.file("absent.h5")});
    EXPECT_EQ(missing.exit_code, 2);
    EXPECT_EQ(missing.err, "cratersim: error: " + dir.file("absent.h5") + ": no such file\n");
}

}  // namespace
}  // namespace cratersim
