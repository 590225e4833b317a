// SPDX-License-Identifier: MIT
// Sweeps: a sweep file's axes make the cross product (first axis slowest), each case a validated
// scene; a finished sweep run again runs nothing and writes the same summary; a sweep stopped (in
// process) or killed (SIGKILL, through the command) mid-case and run again loses only that case's
// unsaved steps and ends with the same summary, wall times aside; bad sweep files are refused with
// the file, line and key, and nothing written.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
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
#include "io/table.h"
#include "pipeline/bed_cache.h"
#include "pipeline/sweep.h"
#include "pipeline/sweep_charts.h"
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

/// Polls `ready` every 2 ms until it holds or 120 s have passed; returns whether it held.
bool wait_until(const std::function<bool()>& ready)
{
    const auto t0 = std::chrono::steady_clock::now();
    while (!ready()) {
        if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(120)) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return true;
}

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

    // A case may name its own scene file (relative to the sweep file) in place of the base, and
    // set keys over it; the other cases keep the base.
    fs::create_directories(dir.file("scenes"));
    dir.write("scenes/grazing.toml", std::string(kBase) + "point_m = [-0.005, 0.001]\n[run]\nseed = 7\n");
    const SweepPlan own = load_sweep(dir.write("own.toml",
                                               "scene = \"base.toml\"\n[[case]]\nscene = "
                                               "\"scenes/grazing.toml\"\n\"impact.alpha_deg\" = "
                                               "15\n[[case]]\n\"impact.alpha_deg\" = 30\n"),
                                     dir.file("out"));
    ASSERT_EQ(own.cases.size(), 2u);
    EXPECT_EQ(own.cases[0].scene.impact.point_m[0], -0.005);  // the case's scene file
    EXPECT_EQ(own.cases[0].scene.run.seed, 7u);
    EXPECT_EQ(own.cases[0].scene.impact.alpha_deg, 15.0);  // with the case's key over it
    EXPECT_EQ(own.cases[0].scene.output.path, own.cases[0].run_path);  // the sweep names the run file
    EXPECT_EQ(own.cases[1].scene.impact.point_m[0], 0.0);  // the base
    EXPECT_EQ(own.cases[1].scene.impact.alpha_deg, 30.0);
    EXPECT_EQ(own.keys, (std::vector<std::string>{"scene", "impact.alpha_deg"}));
    EXPECT_EQ(own.cases[0].label(), "scene = \"scenes/grazing.toml\", alpha_deg = 15");
    // Without a base scene at all: each case's file, or the embedded default scene.
    const SweepPlan no_base =
        load_sweep(dir.write("nb.toml", "[[case]]\nscene = \"scenes/grazing.toml\"\n[[case]]\n\"run.seed\" = 3\n"),
                   dir.file("out"));
    EXPECT_EQ(no_base.cases[0].scene.bed.diameter_m, 0.03);
    EXPECT_EQ(no_base.cases[1].scene.run.seed, 3u);
    // A label is free text for the summary, not a scene key.
    const SweepPlan labelled = load_sweep(
        dir.write("lb.toml", "[[case]]\nlabel = \"fig4e: retained ricochet\"\n\"run.seed\" = 3\n"), dir.file("out"));
    EXPECT_EQ(labelled.keys, (std::vector<std::string>{"label", "run.seed"}));
    EXPECT_EQ(labelled.cases[0].scene.run.seed, 3u);
    EXPECT_EQ(labelled.cases[0].scene_text.find("\nlabel"), std::string::npos) << labelled.cases[0].scene_text;
    EXPECT_FALSE(fs::exists(dir.file("out")));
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
    refused("[[case]]\nscene = \"nope.toml\"\n", "bad.toml:2: [[case]] scene = \"nope.toml\": no such file");
    refused("[[case]]\nscene = 3\n", "bad.toml:2: [[case]] scene: give the case's scene's file name");
    refused("[[case]]\nlabel = 3\n", "bad.toml:2: [[case]] \"label\": give the label as a string");
    dir.write("wrong.toml", "[impact]\nalpha_deg = 120.0\n");
    refused("[[case]]\nscene = \"wrong.toml\"\n", "alpha_deg");  // the case's scene is validated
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
    const pid_t pid = spawn_cratersim(
        {"sweep", sweep, "--out", killed, "--cache-dir", cache, "--threads", "1", "--jobs", "1"}, dir.file("killed"));
    wait_until([&] { return fs::exists(killed + "/runs/case-0001.h5"); });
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

TEST(Sweep, EveryShippedSweepLoadsAndValidatesEveryCase)
{
    TempDir dir;
    int sweeps = 0;
    for (const auto& e : fs::directory_iterator(kShipped)) {
        const std::string name = e.path().filename().string();
        if (e.path().extension() != ".toml" || name.find("_base") != std::string::npos) continue;
        ++sweeps;
        SweepPlan plan;
        ASSERT_NO_THROW(plan = load_sweep(e.path().string(), dir.file(name))) << name;
        EXPECT_GE(plan.cases.size(), 4u) << name;
    }
    EXPECT_GE(sweeps, 5);  // ci, the README's map, the three paper maps
}

TEST(Sweep, QueueHoldsBackACaseWhoseBedAnotherCaseInFlightPrepares)
{
    TempDir dir;
    dir.write("base.toml", kBase);
    const SweepPlan plan = load_sweep(
        dir.write("s.toml", "scene = \"base.toml\"\n[axes]\n\"run.seed\" = [1, 2]\n\"impact.alpha_deg\" = [45, 60]\n"),
        dir.file("out"));
    ASSERT_EQ(plan.cases.size(), 4u);  // (seed 1: 45, 60), (seed 2: 45, 60): two beds
    const std::string cache = dir.file("cache");
    CaseQueue q(plan, {0, 1, 2, 3}, cache);
    EXPECT_EQ(q.next(), 0u);  // prepares bed 1
    EXPECT_EQ(q.next(), 2u);  // case 1 waits for bed 1; case 2 prepares bed 2
    EXPECT_EQ(q.next(), std::nullopt);
    EXPECT_EQ(q.in_flight(), 2u);
    q.finished(0);  // (its preparation failed: nobody prepares bed 1 now)
    EXPECT_EQ(q.next(), 1u);
    fs::create_directories(cache);
    std::ofstream(bed_cache_file(plan.cases[3].scene, cache)) << "bed 2";  // bed 2 is in the cache
    EXPECT_EQ(q.next(), 3u);  // it no longer waits for case 2
    EXPECT_TRUE(q.empty());
}

TEST(Sweep, JobsAreChosenFromTheCoresUnlessGiven)
{
    const int cores = available_cores();
    ASSERT_GE(cores, 1);
    SweepOptions o;
    o.jobs = 0;
    SweepOptions r = resolve_jobs(o, 100);  // threads unset: a job per core, the cores shared
    EXPECT_EQ(r.jobs, cores);
    EXPECT_EQ(r.threads, cores > 1 ? 1 : -1);
    EXPECT_EQ(resolve_jobs(o, 1).jobs, 1);  // never more jobs than pending cases
    EXPECT_EQ(resolve_jobs(o, 1).threads, -1);  // one job: the scene's threads
    o.threads = 0;  // every core for each case: one at a time
    EXPECT_EQ(resolve_jobs(o, 100).jobs, 1);
    o.threads = 1;
    EXPECT_EQ(resolve_jobs(o, 100).jobs, cores);
    o.jobs = 3;  // given: kept
    EXPECT_EQ(resolve_jobs(o, 100).jobs, 3);
    EXPECT_EQ(resolve_jobs(o, 100).threads, 1);
}

/// Runs a program (found on PATH) with `args`, its output in `log`; returns its exit code.
int run_program(const std::vector<std::string>& args, const std::string& log)
{
    const pid_t pid = ::fork();
    if (pid == 0) {
        if (!std::freopen(log.c_str(), "w", stdout) || !std::freopen(log.c_str(), "a", stderr)) _exit(127);
        std::vector<char*> argv;
        for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        ::execvp(argv[0], argv.data());
        _exit(127);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// The summary's rows split into fields (the CI sweep's fields hold no commas or quotes).
std::vector<std::vector<std::string>> csv_rows(const std::string& csv)
{
    std::vector<std::vector<std::string>> rows;
    std::istringstream in(csv);
    for (std::string line; std::getline(in, line);) {
        std::vector<std::string> f;
        std::size_t a = 0;
        for (std::size_t b; (b = line.find(',', a)) != std::string::npos; a = b + 1) f.push_back(line.substr(a, b - a));
        f.push_back(line.substr(a));
        rows.push_back(std::move(f));
    }
    return rows;
}

TEST(Sweep, JobsAndMpiRanksWriteTheSameSummaryAsOneProcess)
{
    TempDir dir;
    const std::string sweep = shipped_sweep(dir);
    const std::string cache = dir.file("cache");
    const auto one =
        testing::run_cratersim({"sweep", sweep, "--out", dir.file("one"), "--cache-dir", cache, "--jobs", "1"});
    ASSERT_EQ(one.exit_code, 0) << one.err;
    const std::string reference = without_wall_time(read_file(dir.file("one/summary.csv")));

    // The HDF5 table holds the CSV's fields.
    const io::TextTable table = io::read_table_h5(dir.file("one/summary.h5"), "summary");
    const auto rows = csv_rows(read_file(dir.file("one/summary.csv")));
    ASSERT_EQ(table.rows.size() + 1, rows.size());
    EXPECT_EQ(table.columns, rows[0]);
    for (std::size_t r = 0; r < table.rows.size(); ++r) EXPECT_EQ(table.rows[r], rows[r + 1]) << "row " << r + 1;

    // --summary writes the same summary from the run files, running nothing.
    fs::remove(dir.file("one/summary.csv"));
    fs::remove(dir.file("one/summary.h5"));
    const auto again = testing::run_cratersim({"sweep", sweep, "--out", dir.file("one"), "--summary"});
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_EQ(without_wall_time(read_file(dir.file("one/summary.csv"))), reference);
    EXPECT_TRUE(fs::exists(dir.file("one/summary.h5")));

    // Every chart of the CI sweep's own summary: drawn, or (too few cases for it) said so; never a failure.
    for (const std::string& chart : sweep_chart_names()) {
        const std::string png = dir.file("one/" + chart + ".png");
        const auto p = testing::run_cratersim({"plot", dir.file("one/summary.csv"), "--chart", chart, "--out", png});
        EXPECT_EQ(p.exit_code, 0) << chart << ": " << p.err;
        EXPECT_TRUE(fs::exists(png) || p.err.find("nothing to draw") != std::string::npos) << chart << ": " << p.err;
    }

    const auto jobs = testing::run_cratersim(
        {"sweep", sweep, "--out", dir.file("jobs"), "--cache-dir", cache, "--jobs", "2", "--threads", "1", "--json"});
    ASSERT_EQ(jobs.exit_code, 0) << jobs.err;
    EXPECT_NE(jobs.out.find("\"ran\": 4"), std::string::npos) << jobs.out;
    EXPECT_EQ(without_wall_time(read_file(dir.file("jobs/summary.csv"))), reference);
    for (int c = 1; c <= 4; ++c)  // each job's own output
        EXPECT_NE(read_file(dir.file("jobs/runs/case-000" + std::to_string(c) + ".log")).find("done"),
                  std::string::npos);

    // Open MPI refuses root unless told; ranks may share the cores here.
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    for (const char* np : {"2", "3"}) {
        const std::string out = dir.file(std::string("mpi") + np), log = out + ".log";
        const int code = run_program({"mpirun", "-np", np, "--oversubscribe", CRATERSIM_BINARY, "sweep", sweep, "--out",
                                      out, "--cache-dir", cache, "--threads", "1"},
                                     log);
        ASSERT_EQ(code, 0) << "mpirun -np " << np << ": " << read_file(log);
        EXPECT_EQ(without_wall_time(read_file(out + "/summary.csv")), reference) << "mpirun -np " << np;
        EXPECT_NE(
            read_file(log).find(std::string("sweep: ") + (np[0] == '2' ? "1 ranks" : "2 ranks") + " ran the cases"),
            std::string::npos)
            << read_file(log);
    }
}

/// The pid of the MPI rank `rank` of a cratersim sweep writing into `out`, or -1.
pid_t rank_pid(const std::string& out, int rank)
{
    for (const auto& e : fs::directory_iterator("/proc")) {
        const std::string pid = e.path().filename().string();
        if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
        std::string cmd = read_file(e.path().string() + "/cmdline");
        std::replace(cmd.begin(), cmd.end(), '\0', ' ');
        if (cmd.find("sweep") == std::string::npos || cmd.find(out) == std::string::npos ||
            cmd.find("mpirun") != std::string::npos)
            continue;
        std::string env = read_file(e.path().string() + "/environ");
        std::replace(env.begin(), env.end(), '\0', '\n');
        if (env.find("\nOMPI_COMM_WORLD_RANK=" + std::to_string(rank) + "\n") != std::string::npos)
            return static_cast<pid_t>(std::stol(pid));
    }
    return -1;
}

TEST(Sweep, AnMpiRankThatDiesLosesOnlyItsCaseAndTheRerunPicksItUp)
{
    TempDir dir;
    const std::string sweep = shipped_sweep(dir);
    const std::string cache = dir.file("cache");
    const auto whole =
        testing::run_cratersim({"sweep", sweep, "--out", dir.file("whole"), "--cache-dir", cache, "--jobs", "1"});
    ASSERT_EQ(whole.exit_code, 0) << whole.err;

    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
    const std::string out = dir.file("mpi");
    const std::vector<std::string> args{
        "mpirun", "-np",       "3", "--oversubscribe", CRATERSIM_BINARY, "sweep", sweep, "--out", out, "--cache-dir",
        cache,    "--threads", "1"};
    const pid_t mpirun = ::fork();
    if (mpirun == 0) {
        if (!std::freopen(dir.file("killed.log").c_str(), "w", stdout) ||
            !std::freopen(dir.file("killed.log").c_str(), "a", stderr))
            _exit(127);
        std::vector<char*> argv;
        for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        ::execvp(argv[0], argv.data());
        _exit(127);
    }
    // Rank 1 killed as soon as the first case is done (it or rank 2 then has a case in flight).
    pid_t victim = -1;
    wait_until([&] { return fs::exists(out + "/runs/case-0001.h5") && (victim = rank_pid(out, 1)) > 0; });
    ASSERT_GT(victim, 0) << read_file(dir.file("killed.log"));
    ::kill(victim, SIGKILL);
    int status = 0;
    ::waitpid(mpirun, &status, 0);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && fs::exists(out + "/runs/case-0004.h5"))
        GTEST_SKIP() << "the sweep finished before its rank could be killed";
    EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "mpirun did not notice its rank's death";

    const std::string log = dir.file("rerun.log");
    const int code = run_program(args, log);
    ASSERT_EQ(code, 0) << read_file(log);
    EXPECT_EQ(without_wall_time(read_file(out + "/summary.csv")),
              without_wall_time(read_file(dir.file("whole/summary.csv"))));
}

TEST(Sweep, KilledParallelSweepRestartedEndsWithTheSameSummary)
{
    TempDir dir;
    const std::string sweep = shipped_sweep(dir);
    const std::string cache = dir.file("cache");
    const auto whole = testing::run_cratersim({"sweep", sweep, "--out", dir.file("whole"), "--cache-dir", cache});
    ASSERT_EQ(whole.exit_code, 0) << whole.err;

    const std::string killed = dir.file("killed");
    const pid_t pid = spawn_cratersim(
        {"sweep", sweep, "--out", killed, "--cache-dir", cache, "--threads", "1", "--jobs", "2"}, dir.file("killed"));
    // Killed as soon as the third case has started (its log is there): it is then in flight.
    wait_until([&] { return fs::exists(killed + "/runs/case-0003.log"); });
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep ended before it could be killed";
    // Its jobs die with it: no case in flight goes on to write its run file (a restarted sweep
    // never meets a case still running from before).
    const auto run_files = [&killed] {
        int n = 0;
        for (const auto& e : fs::directory_iterator(killed + "/runs")) n += e.path().extension() == ".h5";
        return n;
    };
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const int at_kill = run_files();
    EXPECT_LT(at_kill, 4);
    std::this_thread::sleep_for(std::chrono::seconds(3));  // longer than a case takes
    EXPECT_EQ(run_files(), at_kill) << "a job outlived its sweep";
    const auto restarted =
        testing::run_cratersim({"sweep", sweep, "--out", killed, "--cache-dir", cache, "--jobs", "2", "--json"});
    ASSERT_EQ(restarted.exit_code, 0) << restarted.err;
    EXPECT_NE(restarted.out.find("\"done\": 4"), std::string::npos) << restarted.out;
    EXPECT_EQ(without_wall_time(read_file(killed + "/summary.csv")),
              without_wall_time(read_file(dir.file("whole/summary.csv"))));
}

}  // namespace
}  // namespace cratersim::pipeline
