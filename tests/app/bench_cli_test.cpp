// SPDX-License-Identifier: MIT
// `cratersim bench --impact`: the scene's impact timed at two thread counts (the same impact: its
// projectile ends bit-identical) and exported for LIGGGHTS (bench/impact.in); `--checkpoint`: the
// same from where an interrupted run stood. Prepares a tiny bed.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include "io/checkpoint.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::read_file;
using testing::run_cratersim;
using testing::spawn_cratersim;
using testing::TempDir;

/// The text of the JSON object under `key` (up to its closing brace; our reports nest one level).
std::string child(const std::string& json, const std::string& key)
{
    const std::size_t at = json.find("\"" + key + "\"");
    if (at == std::string::npos) return "";
    return json.substr(at, json.find('}', at) - at);
}

double number(const std::string& text, const std::string& key)
{
    std::smatch m;
    if (!std::regex_search(text, m, std::regex("\"" + key + "\": ([-0-9.eE+]+)"))) return std::nan("");
    return std::stod(m[1]);
}

TEST(BenchCli, ImpactIsTimedAtEachThreadCountAndExportedForLiggghts)
{
    TempDir dir;
    const std::string scene = dir.write("tiny.toml", testing::kTinyRunScene);
    const auto r = run_cratersim({"bench", "--json", "--impact", scene, "--cache-dir", dir.file("cache"), "--steps",
                                  "200", "--threads-list", "1,2", "--write-liggghts-data", dir.path()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const double grains = number(r.out, "grains");
    EXPECT_GT(grains, 300.0) << r.out;
    EXPECT_EQ(number(r.out, "steps"), 200.0) << r.out;  // a multiple of the 50-step trajectory interval
    const std::string rate = child(r.out, "particle_steps_per_s");
    EXPECT_GT(number(rate, "threads_1"), 0.0) << r.out;
    EXPECT_GT(number(rate, "threads_2"), 0.0) << r.out;
    // The same impact at both thread counts, bit for bit (17 digits printed), and slowed by the bed.
    const std::string speed = child(r.out, "projectile_speed_end_m_s");
    const double v1 = number(speed, "threads_1"), v2 = number(speed, "threads_2");
    EXPECT_EQ(v1, v2) << r.out;
    EXPECT_GT(v1, 0.0);
    EXPECT_LT(v1, 1.0);
    // Its speed along the run: after the warm-up interval and each of the four timed ones, steps
    // counted from the launch; the last is the end's.
    const std::string series = child(r.out, "projectile_speed_series");
    const auto values = [&series](const std::string& key) {
        std::smatch m;
        std::vector<double> out;
        if (!std::regex_search(series, m, std::regex("\"" + key + "\": \\[([^\\]]*)\\]"))) return out;
        std::stringstream in(m[1].str());
        for (std::string item; std::getline(in, item, ',');) out.push_back(std::stod(item));
        return out;
    };
    EXPECT_EQ(values("steps"), (std::vector<double>{50, 100, 150, 200, 250})) << series;
    const std::vector<double> along = values("speed_m_s");
    ASSERT_EQ(along.size(), 5u) << series;
    EXPECT_EQ(along.back(), v1);
    for (const double v : along) {
        EXPECT_GT(v, 0.0);
        EXPECT_LT(v, 1.0);  // V_p, reached as it meets the surface
    }
    EXPECT_NE(along.front(), along.back());  // a speed per sample, not the end's repeated
    // Every body, the projectile as type 2 with its launch position and velocity.
    const std::string data = read_file(dir.file("impact.data"));
    EXPECT_NE(data.find(std::to_string(static_cast<long>(grains) + 1) + " atoms\n3 atom types"), std::string::npos);
    const std::string vars = read_file(dir.file("impact.vars"));
    const std::string projectile = std::to_string(static_cast<long>(grains) + 1);
    EXPECT_NE(vars.find("variable projectile equal " + projectile + "\n"), std::string::npos) << vars;
    std::smatch radius;
    ASSERT_TRUE(std::regex_search(vars, radius, std::regex("variable radius equal ([0-9.e-]+)\n"))) << vars;
    EXPECT_DOUBLE_EQ(std::stod(radius[1]), 0.015);  // the container's, 30 mm across
    std::smatch atom, velocity;
    ASSERT_TRUE(std::regex_search(data, atom,
                                  std::regex("\n" + projectile + " 2 ([0-9.e-]+) [0-9.e-]+ [-0-9.e]+ ([-0-9.e]+) ")));
    EXPECT_NEAR(std::stod(atom[1]), 0.009, 1e-15);
    const std::string velocities = data.substr(data.find("Velocities"));
    ASSERT_TRUE(std::regex_search(velocities, velocity,
                                  std::regex("\n" + projectile + " ([-0-9.e]+) ([-0-9.e]+) ([-0-9.e]+) ")));
    const double vx = std::stod(velocity[1]), vy = std::stod(velocity[2]), vz = std::stod(velocity[3]);
    // Launched `gap` above the surface with the speed that falling `gap` turns into V_p.
    const double gap = -(std::stod(atom[2]) + 0.0045);
    EXPECT_GT(gap, 0.0);
    EXPECT_NEAR(vx * vx + vy * vy + vz * vz + 2.0 * 9.81 * gap, 1.0, 1e-12);
    EXPECT_GT(vy, 0.0);  // downwards (+y)
}

TEST(BenchCli, ImpactWithTheMovingFractionIsBadInput)
{
    TempDir dir;
    const std::string scene = dir.write("tiny.toml", testing::kTinyRunScene);
    const auto r = run_cratersim({"bench", "--impact", scene, "--moving-fraction", "0.1"}, dir.path());
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--impact and --moving-fraction"), std::string::npos) << r.err;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"tiny.toml"});
}

// A run stopped by SIGTERM leaves its checkpoint; the bench times it from there: the state loaded
// (its time, not the launch), the same steps at both thread counts with the same projectile at the
// end, and the run's own scene (no scene argument). A damaged checkpoint, or one with --impact, is
// refused with exit 2.
TEST(BenchCli, ACheckpointIsTimedFromWhereItsRunStood)
{
    TempDir dir;
    const std::string scene = dir.write("tiny.toml", testing::kTinyRunScene);
    const std::string out = dir.file("stopped.h5"), cache = dir.file("cache");
    const int pid = spawn_cratersim(
        {"run", scene, "--out", out, "--cache-dir", cache, "--no-render", "--checkpoint-every", "0"}, dir.file("run"));
    const auto t0 = std::chrono::steady_clock::now();
    // The first progress line comes after the loop's signal handlers are in place.
    while (read_file(dir.file("run.err")).find("run: [") == std::string::npos &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(pid, SIGTERM);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 130) << read_file(dir.file("run.err"));
    const std::string ckpt = io::checkpoint_path(out);
    ASSERT_TRUE(std::filesystem::exists(ckpt));

    const auto r = run_cratersim(
        {"bench", "--json", "--checkpoint", ckpt, "--cache-dir", cache, "--steps", "100", "--threads-list", "1,2"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_GT(number(r.out, "start_time_s"), 0.0) << r.out;  // not the launch
    EXPECT_EQ(number(r.out, "steps"), 100.0) << r.out;
    EXPECT_GT(number(child(r.out, "steps_per_s"), "threads_2"), 0.0) << r.out;
    // What a step costs: the listed grains (the awake ones and the sleepers around them), rebuilds.
    const double awake = number(child(r.out, "awake_fraction_mean"), "threads_1");
    const double listed = number(child(r.out, "listed_fraction_mean"), "threads_1");
    EXPECT_GT(awake, 0.0) << r.out;
    EXPECT_GE(listed, awake) << r.out;
    EXPECT_LE(listed, 1.0) << r.out;
    EXPECT_GE(number(child(r.out, "full_rebuilds"), "threads_1"), 0.0) << r.out;
    const std::string speed = child(r.out, "projectile_speed_end_m_s");
    EXPECT_EQ(number(speed, "threads_1"), number(speed, "threads_2")) << r.out;
    EXPECT_GT(number(speed, "threads_1"), 0.0) << r.out;

    std::string bytes = read_file(ckpt);
    bytes[bytes.size() / 2] ^= 0x5A;
    std::ofstream(dir.file("damaged.checkpoint"), std::ios::binary) << bytes;
    const auto damaged = run_cratersim({"bench", "--checkpoint", dir.file("damaged.checkpoint"), "--cache-dir", cache});
    EXPECT_EQ(damaged.exit_code, 2) << damaged.err;
    EXPECT_NE(damaged.err.find("corrupt"), std::string::npos) << damaged.err;
    const auto both = run_cratersim({"bench", "--checkpoint", ckpt, "--impact", scene});
    EXPECT_EQ(both.exit_code, 2) << both.err;
    EXPECT_NE(both.err.find("--impact and --checkpoint"), std::string::npos) << both.err;
}

}  // namespace
}  // namespace cratersim
