// SPDX-License-Identifier: MIT
// `cratersim info` as users run it: the built binary on a good and on a bad run file.
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "tests/io/support.h"

namespace cratersim {
namespace {

using test::ScratchDir;

struct Result {
    int exit_code = -1;
    std::string out, err;
};

/// Runs `cratersim ARGS` with stdout and stderr captured to files in `dir`.
Result run_cratersim(const ScratchDir& dir, const std::string& args)
{
    const std::string out = dir.file("stdout.txt"), err = dir.file("stderr.txt");
    const std::string command =
        std::string("'") + CRATERSIM_BINARY + "' " + args + " >'" + out + "' 2>'" + err + "'";
    const int status = std::system(command.c_str());
    Result r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = test::read_bytes(out);
    r.err = test::read_bytes(err);
    return r;
}

TEST(InfoCli, SummarisesAGoodFile)
{
    const ScratchDir dir;
    const std::string path = dir.file("run.h5");
    write_run_file(path, test::sample_run());

    const Result text = run_cratersim(dir, "info '" + path + "'");
    EXPECT_EQ(text.exit_code, 0) << text.err;
    EXPECT_EQ(text.err, "");
    EXPECT_EQ(text.out.rfind("# run file " + path + "\n", 0), 0u) << text.out;
    EXPECT_NE(text.out.find("grains:\n  count: 50\n"), std::string::npos) << text.out;

    const Result json = run_cratersim(dir, "info --json '" + path + "'");
    EXPECT_EQ(json.exit_code, 0) << json.err;
    EXPECT_EQ(json.out.rfind("{\n  \"run_file\": \"" + path + "\",\n  \"schema\": \"cratersim-run\"", 0), 0u) << json.out;
    EXPECT_EQ(json.out.back(), '\n');
    EXPECT_EQ(json.out[json.out.size() - 2], '}');
}

TEST(InfoCli, BadFileIsOneErrorLineAndExitCode2)
{
    const ScratchDir dir;
    const std::string path = dir.file("notes.txt");
    std::ofstream(path) << "not a run file\n";
    const Result r = run_cratersim(dir, "info '" + path + "'");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(r.err, "cratersim: error: " + path + ": not an HDF5 file (no HDF5 signature; is it a run file?)\n");

    const Result missing = run_cratersim(dir, "info '" + dir.file("absent.h5") + "'");
    EXPECT_EQ(missing.exit_code, 2);
    EXPECT_EQ(missing.err, "cratersim: error: " + dir.file("absent.h5") + ": no such file\n");
}

}  // namespace
}  // namespace cratersim
