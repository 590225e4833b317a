// SPDX-License-Identifier: MIT
// `cratersim run`: a whole run on a tiny bed, checkpoint and resume after SIGKILL ending bit for bit
// where an uninterrupted run ends, refused checkpoints, bad input. Prepares a tiny bed: physics.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "io/checkpoint.h"
#include "io/run_file.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::read_file;
using testing::run_cratersim;
using testing::spawn_cratersim;
using testing::TempDir;
namespace fs = std::filesystem;

const char* const kScene = testing::kTinyRunScene;

TEST(RunCli, KilledRunResumesToTheSameFinalStateBitForBit)
{
    TempDir dir;
    const std::string cache = dir.file("cache");
    const std::string scene = dir.write("tiny.toml", kScene);

    // Uninterrupted, no checkpoints (also prepares and caches the bed).
    const auto whole = run_cratersim({"run", scene, "--out", dir.file("whole.h5"), "--cache-dir", cache, "--no-render",
                                      "--checkpoint-every", "0", "--json"});
    ASSERT_EQ(whole.exit_code, 0) << whole.err;
    const io::RunFile a = io::read_run_file(dir.file("whole.h5"));
    ASSERT_TRUE(a.grains && a.trajectory && a.fate && a.crater_class);
    EXPECT_FALSE(fs::exists(io::checkpoint_path(dir.file("whole.h5"))));  // removed once complete

    // Checkpoints every 0.05 s of wall time; killed as soon as one exists.
    const std::string out = dir.file("killed.h5");
    const pid_t pid =
        spawn_cratersim({"run", scene, "--out", out, "--cache-dir", cache, "--no-render", "--checkpoint-every", "0.05"},
                        dir.file("killed"));
    const auto t0 = std::chrono::steady_clock::now();
    while (!fs::exists(io::checkpoint_path(out)) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed: make it longer";
    ASSERT_TRUE(fs::exists(io::checkpoint_path(out)));
    EXPECT_FALSE(fs::exists(out));  // nothing that looks finished

    // A damaged copy of the checkpoint is refused, and nothing is written.
    const std::string damaged_out = dir.file("damaged.h5");
    std::string bytes = read_file(io::checkpoint_path(out));
    ASSERT_GT(bytes.size(), 1000u);
    bytes[bytes.size() / 2] ^= 0x5A;
    std::ofstream(io::checkpoint_path(damaged_out), std::ios::binary) << bytes;
    const auto damaged =
        run_cratersim({"run", scene, "--out", damaged_out, "--cache-dir", cache, "--no-render", "--resume"});
    EXPECT_EQ(damaged.exit_code, 2) << damaged.err;
    EXPECT_NE(damaged.err.find("corrupt"), std::string::npos) << damaged.err;
    EXPECT_FALSE(fs::exists(damaged_out));

    // Resumed with another thread count: results do not depend on it.
    const auto resumed = run_cratersim({"run", scene, "--out", out, "--cache-dir", cache, "--no-render", "--resume",
                                        "--threads", "2", "--checkpoint-every", "0"});
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    EXPECT_NE(resumed.err.find("resumed from"), std::string::npos) << resumed.err;
    const io::RunFile b = io::read_run_file(out);
    ASSERT_TRUE(b.grains && b.trajectory);
    EXPECT_TRUE(*b.grains == *a.grains);
    EXPECT_TRUE(*b.trajectory == *a.trajectory);
    EXPECT_EQ(b.fate, a.fate);
    EXPECT_EQ(b.crater_metrics, a.crater_metrics);
    EXPECT_FALSE(fs::exists(io::checkpoint_path(out)));

    // SIGTERM (or Ctrl-C) mid-run, no periodic checkpoints: the run writes one, says how to go on,
    // exits 130; resumed, it ends where the uninterrupted run ended.
    const std::string term_out = dir.file("terminated.h5");
    const pid_t term = spawn_cratersim(
        {"run", scene, "--out", term_out, "--cache-dir", cache, "--no-render", "--checkpoint-every", "0"},
        dir.file("terminated"));
    const auto t1 = std::chrono::steady_clock::now();
    // The first progress line comes after the loop's signal handlers are in place.
    while (read_file(dir.file("terminated.err")).find("run: [") == std::string::npos &&
           std::chrono::steady_clock::now() - t1 < std::chrono::seconds(120))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(term, SIGTERM);
    ::waitpid(term, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 130);
    EXPECT_NE(read_file(dir.file("terminated.err")).find("--resume"), std::string::npos);
    ASSERT_TRUE(fs::exists(io::checkpoint_path(term_out)));
    EXPECT_FALSE(fs::exists(term_out));
    const auto term_resumed =
        run_cratersim({"run", scene, "--out", term_out, "--cache-dir", cache, "--no-render", "--resume"});
    ASSERT_EQ(term_resumed.exit_code, 0) << term_resumed.err;
    const io::RunFile c = io::read_run_file(term_out);
    EXPECT_TRUE(*c.grains == *a.grains);
    EXPECT_TRUE(*c.trajectory == *a.trajectory);
}

TEST(RunCli, SummaryAndRunFileHoldFateCraterAndEndReason)
{
    TempDir dir;
    const std::string scene = dir.write("tiny.toml", kScene);
    const auto r =
        run_cratersim({"run", scene, "--out", dir.file("r.h5"), "--cache-dir", dir.file("cache"), "--no-render"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const char* s : {"run file:", "ended:", "fate:", "crater:"})
        EXPECT_NE(r.out.find(s), std::string::npos) << r.out;
    EXPECT_NE(r.err.find("Fr = "), std::string::npos) << r.err;  // the resolved numbers are printed
    const io::RunFile f = io::read_run_file(dir.file("r.h5"));
    ASSERT_TRUE(f.bed && f.grains && f.trajectory && f.fate);
    EXPECT_EQ(f.grains->size(), f.bed->size());  // no grain lost
    EXPECT_EQ(io::run_note(f, "end_reason"), "time_cap");  // 40 ms is too short to come to rest
    EXPECT_NEAR(metric(f.run_metrics, "froude"), 1.0 / (9.81 * 0.009), 1e-9);  // NaN (fails) when missing
    // A 9 mm ball in a 30 mm container reaches its wall band (5 <d> = 12.5 mm): flagged, with the
    // diameter to use (at least the container plus twice the wall margin, 10 <d>).
    EXPECT_NE(r.err.find("reached the wall band"), std::string::npos) << r.err;
    EXPECT_GE(metric(f.run_metrics, "suggested_bed_diameter_m"), 0.03 + 2.0 * 10.0 * 0.0025 - 1e-9);
    EXPECT_LT(metric(f.run_metrics, "projectile_wall_clearance_m"), 0.0125);
    // The first sample is the launch, `gap` above the surface, with the speed that falling `gap`
    // turns into V_p: |v0|^2 + 2 g gap = V_p^2.
    const auto& t = *f.trajectory;
    const double gap = -(t.position_m(1, 0) + 0.0045);
    EXPECT_GT(gap, 0.0);
    EXPECT_NEAR(t.velocity_m_s.col(0).squaredNorm() + 2.0 * 9.81 * gap, 1.0, 1e-12);
}

TEST(RunCli, ResumeWithoutCheckpointOrForAnotherSceneIsRefused)
{
    TempDir dir;
    const std::string scene = dir.write("tiny.toml", kScene);
    const auto none = run_cratersim({"run", scene, "--out", dir.file("r.h5"), "--resume"});
    EXPECT_EQ(none.exit_code, 2);
    EXPECT_NE(none.err.find("no such checkpoint"), std::string::npos) << none.err;

    io::Checkpoint c;
    c.scene_toml = std::string(kScene);
    c.scene_toml.replace(c.scene_toml.find("1.0\n"), 4, "2.0\n");  // another speed
    io::write_checkpoint(io::checkpoint_path(dir.file("r.h5")), c);
    const auto other = run_cratersim({"run", scene, "--out", dir.file("r.h5"), "--resume"});
    EXPECT_EQ(other.exit_code, 2);
    EXPECT_NE(other.err.find("another scene"), std::string::npos) << other.err;
    EXPECT_FALSE(fs::exists(dir.file("r.h5")));
}

TEST(RunCli, OutputInAMissingFolderIsRefusedBeforeAnyWork)
{
    TempDir dir;
    const std::string scene = dir.write("tiny.toml", kScene);
    const auto r = run_cratersim({"run", scene, "--out", dir.file("no/such/folder/r.h5")});
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"tiny.toml"});
}

}  // namespace
}  // namespace cratersim
