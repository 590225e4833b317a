// SPDX-License-Identifier: MIT
// End-to-end checks of the `cratersim` binary: exit codes 0/2, `cratersim: error:` lines on stderr,
// nothing written on bad input, --help on every command, --json output.
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::run_cratersim;
using testing::TempDir;

TEST(Cli, NoArgumentsRunsTheMainJobOnTheDefaultScene)
{
    // The whole default run takes minutes (scripts/setup runs it); here the bed cache is made
    // impossible (a file where the folder should be), so the job stops at once, after saying
    // what it runs, with a failure that names the folder, and writes nothing.
    TempDir dir;
    const std::string blocker = dir.write("not_a_folder", "");
    ::setenv("CRATERSIM_BED_CACHE", blocker.c_str(), 1);
    const auto r = run_cratersim({}, dir.path());
    ::unsetenv("CRATERSIM_BED_CACHE");
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("run: <default scene>: alpha = 60 deg, V_p = 0.7 m/s"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cannot create the folder " + blocker), std::string::npos) << r.err;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"not_a_folder"});
}

TEST(Cli, CheckValidSceneExitsZero)
{
    TempDir dir;
    const std::string scene = dir.write("ok.toml", "[impact]\nalpha_deg = 30.0\n");
    const auto r = run_cratersim({"check", scene});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("alpha_deg = 30.0"), std::string::npos);
    EXPECT_NE(r.out.find("dt_over_rayleigh"), std::string::npos);
    EXPECT_NE(r.out.find("uehara_crater_diameter_m"), std::string::npos);
}

TEST(Cli, CheckSaysWhatTheFarBedDoes)
{
    // The paper's 400 mm bed hit at 60 deg and 4 m/s: the far bed held outside the live region, and
    // with sleeping off nothing held, said rather than left to the reader.
    TempDir dir;
    const std::string held = dir.write("held.toml", "[impact]\nalpha_deg = 60.0\nspeed_m_s = 4.0\n");
    const std::string live =
        dir.write("live.toml", "[impact]\nalpha_deg = 60.0\nspeed_m_s = 4.0\n[run]\nsleeping = false\n");
    const auto h = run_cratersim({"check", held}), l = run_cratersim({"check", live});
    ASSERT_EQ(h.exit_code, 0) << h.err;
    ASSERT_EQ(l.exit_code, 0) << l.err;
    EXPECT_NE(h.out.find("# live region (run.hold_far_bed"), std::string::npos) << h.out;
    EXPECT_NE(h.out.find("holds_side: yes"), std::string::npos) << h.out;
    EXPECT_EQ(l.out.find("holds_side"), std::string::npos) << l.out;
    EXPECT_NE(l.out.find("# live region: none (run.hold_far_bed holds the far bed asleep, so it needs "
                         "run.sleeping = true: every grain is live)"),
              std::string::npos)
        << l.out;
}

TEST(Cli, CheckBadSceneExitsTwoWritesNothing)
{
    TempDir dir;
    const std::string scene = dir.write("bad.toml", "[impact]\nalpha_deg = 120.0\n[output]\npath = \"x.h5\"\n");
    const auto r = run_cratersim({"check", scene}, dir.path());
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err,
              "cratersim: error: " + scene + ":2: impact.alpha_deg = 120.0: out of range: allowed (0, 90] degrees\n");
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"bad.toml"});
}

TEST(Cli, CheckJsonIsOneObject)
{
    const auto r = run_cratersim({"check", "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_FALSE(r.out.empty());
    EXPECT_EQ(r.out.front(), '{');
    EXPECT_EQ(r.out.substr(r.out.size() - 2), "}\n");
    for (const char* key : {"\"froude\":", "\"rayleigh_time_critical_s\":", "\"expected_grain_count\":",
                            "\"uehara_crater_diameter_m\":", "\"alpha_deg\":", "\"scene\": {"})
        EXPECT_NE(r.out.find(key), std::string::npos) << key;
}

TEST(Cli, MissingSceneFileIsBadInput)
{
    const auto r = run_cratersim({"check", "/nonexistent/scene.toml"});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err.rfind("cratersim: error: ", 0), 0u) << r.err;
}

TEST(Cli, UnknownSubcommandOrFlagIsBadInput)
{
    EXPECT_EQ(run_cratersim({"frobnicate"}).exit_code, 2);
    const auto r = run_cratersim({"check", "--nope"});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err.rfind("cratersim: error: ", 0), 0u) << r.err;
}

TEST(Cli, HelpOnEveryCommand)
{
    const auto top = run_cratersim({"--help"});
    EXPECT_EQ(top.exit_code, 0);
    // Every subcommand listed in the top-level help answers --help with exit 0.
    const auto pos = top.out.find("Subcommands:");
    ASSERT_NE(pos, std::string::npos);
    std::size_t line_start = top.out.find('\n', pos) + 1;
    int count = 0;
    while (line_start < top.out.size()) {
        const std::size_t end = top.out.find('\n', line_start);
        const std::string line = top.out.substr(line_start, end - line_start);
        line_start = end == std::string::npos ? top.out.size() : end + 1;
        const auto first = line.find_first_not_of(' ');
        if (first != 2) continue;  // subcommand rows are indented by two spaces
        const std::string name = line.substr(first, line.find(' ', first) - first);
        const auto r = run_cratersim({name, "--help"});
        EXPECT_EQ(r.exit_code, 0) << name;
        EXPECT_NE(r.out.find("Usage:"), std::string::npos) << name;
        ++count;
    }
    EXPECT_GE(count, 1);
    EXPECT_EQ(run_cratersim({"--version"}).exit_code, 0);
}

}  // namespace
}  // namespace cratersim
