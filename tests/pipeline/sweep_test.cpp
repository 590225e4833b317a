// SPDX-License-Identifier: MIT
// Sweeps: a sweep file's axes make the cross product (first axis slowest), each case a validated
// scene; a finished sweep run again runs nothing and writes the same summary; a sweep stopped (in
// process) or killed (SIGKILL, through the command) mid-case and run again loses only that case's
// unsaved steps and ends with the same summary, wall times aside; bad sweep files are refused with
// the file, line and key, and nothing written.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "io/checkpoint.h"
#include "pipeline/sweep.h"
#include "tests/support/test_support.h"

namespace cratersim::pipeline {
namespace {

namespace fs = std::filesystem;
using testing::read_file;
using testing::spawn_cratersim;
using testing::TempDir;

// The shipped CI sweep (four cases on the tiny bed of the run tests, 20 ms each).
const std::string kShipped = std::string(CRATERSIM_TEST_DATA_DIR) + "/../../datasets/sweeps/";

/// A copy of the shipped sweep and its base scene in `dir`; returns the sweep file.
std::string shipped_sweep(const TempDir& dir)
{
    for (const char* f : {"ci.toml", "ci_base.toml"}) fs::copy_file(kShipped + f, dir.file(f));
    return dir.file("ci.toml");
}

/// The base scene, for the refusal tests.
const char* kBase =
    "[bed]\ndiameter_m = 0.03\nheight_m = 0.012\n[projectile]\ndiameter_m = 0.009\n[impact]\nalpha_deg = "
    "60.0\nspeed_m_s = 1.0\n";

/// The summary without its wall_time_s column (the only one a resumed case changes).
std::string without_wall_time(const std::string& csv)
{
    std::istringstream in(csv);
    std::string line, out;
    int column = -1;
    while (std::getline(in, line)) {
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
        if (column < 0)
            for (std::size_t k = 0; k < f.size(); ++k)
                if (f[k] == "wall_time_s") column = static_cast<int>(k);
        for (std::size_t k = 0; k < f.size(); ++k)
            if (static_cast<int>(k) != column) out += f[k] + ",";
        out += "\n";
    }
    EXPECT_GE(column, 0) << "no wall_time_s column";
    return out;
}

/// Counts cases and impact starts; asks to stop once `stop_after` samples of case `stop_case` ran.
class Recorder : public SweepObserver {
public:
    Recorder(std::size_t stop_case = 0, int stop_after = 0) : stop_case_(stop_case), stop_after_(stop_after) {}
    void case_started(const SweepCase& c, std::size_t, std::size_t) override
    {
        current_ = c.index;
        samples_ = 0;
        ++started;
    }
    void case_ended(const SweepCase&, const std::string& status, const std::string&, double) override
    {
        if (status == "done") ++done;
    }
    void impact_advanced(const sim::ImpactRun&) override { ++samples_; }
    bool stop_requested() override { return current_ == stop_case_ && samples_ >= stop_after_; }
    int started = 0, done = 0;

private:
    std::size_t stop_case_, current_ = 0;
    int stop_after_, samples_ = 0;
};

TEST(Sweep, AxesMakeTheCrossProductOfValidatedScenes)
{
    TempDir dir;
    dir.write("base.toml", kBase);
    const SweepPlan plan = load_sweep(shipped_sweep(dir), dir.file("out"));
    ASSERT_EQ(plan.cases.size(), 4u);
    EXPECT_EQ(plan.keys, (std::vector<std::string>{"impact.alpha_deg", "impact.speed_m_s"}));
    // The first axis varies slowest; a range includes both ends.
    EXPECT_EQ(plan.cases[0].scene.impact.alpha_deg, 45.0);
    EXPECT_EQ(*plan.cases[0].scene.impact.speed_m_s, 0.5);
    EXPECT_EQ(*plan.cases[1].scene.impact.speed_m_s, 1.0);
    EXPECT_EQ(plan.cases[2].scene.impact.alpha_deg, 60.0);
    EXPECT_EQ(plan.cases[3].label(), "alpha_deg = 60, speed_m_s = 1");
    EXPECT_EQ(plan.cases[3].scene.bed.diameter_m, 0.03);  // the base scene's
    EXPECT_EQ(plan.cases[3].scene.run.end_time_s, 0.02);
    EXPECT_FALSE(fs::exists(dir.file("out")));  // nothing written yet

    // A case table instead.
    const SweepPlan table = load_sweep(
        dir.write("t.toml", "scene = \"base.toml\"\n[[case]]\n\"impact.alpha_deg\" = 30\n[[case]]\n\"run.seed\" = 2\n"),
        dir.file("out"));
    ASSERT_EQ(table.cases.size(), 2u);
    EXPECT_EQ(table.cases[0].scene.impact.alpha_deg, 30.0);
    EXPECT_EQ(table.cases[1].scene.run.seed, 2u);
    EXPECT_EQ(table.cases[1].scene.impact.alpha_deg, 60.0);
}

TEST(Sweep, BadSweepFilesAreRefusedWithFileLineAndKey)
{
    TempDir dir;
    dir.write("base.toml", kBase);
    const auto refused = [&](const std::string& text, const std::string& expect) {
        try {
            load_sweep(dir.write("bad.toml", text), dir.file("out"));
            ADD_FAILURE() << "accepted: " << text;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("bad.toml"), std::string::npos) << e.what();
        }
    };
    refused("scene = \"base.toml\"\n[axes]\n\"impact.alpha_dge\" = [45]\n", "alpha_dge");
    refused("scene = \"base.toml\"\n[axes]\n\"impact.alpha_deg\" = [45, 120]\n", "out of range");
    refused("scene = \"base.toml\"\n[axes]\nalpha = [45]\n", "bad.toml:3");
    refused("scene = \"base.toml\"\n[axes]\n\"impact.alpha_deg\" = []\n", "empty");
    refused("scene = \"base.toml\"\n[axes]\n\"impact.speed_m_s\" = { from = 1, to = 2, count = 1 }\n", "count");
    refused("scene = \"nope.toml\"\n[axes]\n\"impact.alpha_deg\" = [45]\n", "no such file");
    refused("scene = \"base.toml\"\n", "nothing to vary");
    refused("scene = \"base.toml\"\n[axes]\n\"output.path\" = [\"x.h5\"]\n", "output.path");
    refused("scene = \"base.toml\"\nfoo = 1\n[axes]\n\"impact.alpha_deg\" = [45]\n", "unknown key \"foo\"");
    EXPECT_FALSE(fs::exists(dir.file("out")));
}

TEST(Sweep, RunsOnceStopsAndResumesToTheSameSummary)
{
    TempDir dir;
    const std::string sweep = shipped_sweep(dir);
    SweepOptions o;
    o.cache_dir = dir.file("cache");

    const SweepPlan whole = load_sweep(sweep, dir.file("whole"));
    Recorder a;
    const SweepResult ra = run_sweep(whole, o, a);
    EXPECT_EQ(ra.total, 4u);
    EXPECT_EQ(ra.done, 4u);
    EXPECT_EQ(ra.ran, 4u);
    EXPECT_FALSE(ra.interrupted);
    const std::string summary = read_file(ra.summary_path);
    EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 5);  // a header and a row per case
    EXPECT_NE(summary.find("case-0004,done,60,1,"), std::string::npos) << summary;
    EXPECT_TRUE(fs::is_regular_file(dir.file("whole/cases/case-0002.toml")));

    // Run again: nothing to do, the same summary.
    Recorder again;
    const SweepResult rb = run_sweep(load_sweep(sweep, dir.file("whole")), o, again);
    EXPECT_EQ(again.started, 0);
    EXPECT_EQ(rb.done, 4u);
    EXPECT_EQ(read_file(rb.summary_path), summary);

    // Stopped in case 3: a checkpoint for it, cases 1-2 complete; run again: case 3 resumes, 4 runs.
    const SweepPlan part = load_sweep(sweep, dir.file("part"));
    Recorder stop(3, 40);
    const SweepResult rs = run_sweep(part, o, stop);
    EXPECT_TRUE(rs.interrupted);
    EXPECT_EQ(rs.done, 2u);
    EXPECT_TRUE(fs::exists(io::checkpoint_path(part.cases[2].run_path)));
    EXPECT_NE(read_file(rs.summary_path).find("case-0003,pending"), std::string::npos);
    // A checkpoint of another scene (an edited sweep file) is not resumed: that case starts afresh.
    fs::copy_file(io::checkpoint_path(part.cases[2].run_path), io::checkpoint_path(part.cases[3].run_path));
    Recorder rest;
    const SweepResult rr = run_sweep(part, o, rest);
    EXPECT_EQ(rest.started, 2);
    EXPECT_EQ(rr.done, 4u);
    EXPECT_FALSE(fs::exists(io::checkpoint_path(part.cases[2].run_path)));
    EXPECT_EQ(without_wall_time(read_file(rr.summary_path)), without_wall_time(summary));
}

TEST(Sweep, KilledSweepRestartedEndsWithTheSameSummary)
{
    TempDir dir;
    const std::string sweep = shipped_sweep(dir);
    const std::string cache = dir.file("cache");
    const auto whole = testing::run_cratersim({"sweep", sweep, "--out", dir.file("whole"), "--cache-dir", cache});
    ASSERT_EQ(whole.exit_code, 0) << whole.err;

    // Killed as soon as the first case's run file is there (the second case is then in flight,
    // without a checkpoint: it runs again from its start).
    const std::string killed = dir.file("killed");
    const pid_t pid =
        spawn_cratersim({"sweep", sweep, "--out", killed, "--cache-dir", cache, "--threads", "1"}, dir.file("killed"));
    const auto t0 = std::chrono::steady_clock::now();
    while (!fs::exists(killed + "/runs/case-0001.h5") &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep ended before it could be killed";
    EXPECT_FALSE(fs::exists(killed + "/runs/case-0004.h5"));
    const auto restarted = testing::run_cratersim({"sweep", sweep, "--out", killed, "--cache-dir", cache, "--json"});
    ASSERT_EQ(restarted.exit_code, 0) << restarted.err;
    EXPECT_NE(restarted.out.find("\"done\": 4"), std::string::npos) << restarted.out;
    EXPECT_EQ(without_wall_time(read_file(killed + "/summary.csv")),
              without_wall_time(read_file(dir.file("whole/summary.csv"))));
}

}  // namespace
}  // namespace cratersim::pipeline
