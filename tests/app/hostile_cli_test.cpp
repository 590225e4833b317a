// SPDX-License-Identifier: MIT
// Hostile and careless input through the command line (issue 18): each refusal is exit 2 with one
// line naming the input, before any work and with nothing written; writes follow links, keep
// modes, refuse read-only files and leave no partial outputs or temporaries.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "io/run_file.h"
#include "morphology/dem_io.h"
#include "morphology/synthetic.h"
#include "tests/render/synthetic_bed.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

namespace fs = std::filesystem;
using testing::CommandResult;
using testing::run_cratersim;
using testing::TempDir;

std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Exit 2 and exactly one line, `cratersim: error: ` then `starts` (when given) and `contains`.
void expect_refusal(const CommandResult& r, const std::string& contains, const std::string& starts = "")
{
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("cratersim: error: " + starts, 0), 0u) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
    EXPECT_NE(r.err.find(contains), std::string::npos) << r.err;
}

io::RunFile small_run()
{
    io::RunFile run;
    run.scene = load_default_scene();
    run.grains = testing::synthetic_bed(0.03, 1.25e-3, 3, 0.012, 0.005);
    run.trajectory = testing::straight_trajectory(10, {-0.02, -0.0125, 0.0}, {-0.002, -0.0035, 0.0}, 9e-3);
    return run;
}

// analyze --dem ------------------------------------------------------------------------------

TEST(HostileAnalyze, EightBitImagesAndTextAreRefused)
{
    TempDir dir;
    cv::Mat img(32, 32, CV_8U, cv::Scalar(208));
    ASSERT_TRUE(cv::imwrite(dir.file("photo.jpg"), img));
    expect_refusal(run_cratersim({"analyze", "--dem", dir.file("photo.jpg"), "--pixel-size", "1e-3"}),
                   "an 8-bit image (counts 0 to 255, not metres)", dir.file("photo.jpg") + ": ");
    // With its vertical scale it is read (a flat map: no crater, exit 0).
    const auto scaled =
        run_cratersim({"analyze", "--dem", dir.file("photo.jpg"), "--pixel-size", "1e-3", "--z-scale", "1e-4"});
    EXPECT_EQ(scaled.exit_code, 0) << scaled.err;
    expect_refusal(run_cratersim({"analyze", "--dem", dir.write("text.tif", "hello\n")}),
                   "not a raster this program reads");
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"photo.jpg", "text.tif"}));
}

TEST(HostileAnalyze, NumbersFromFlagsAreFiniteAndInRange)
{
    TempDir dir;
    morphology::write_geotiff(morphology::render_synthetic({}), dir.file("dem.tif"));
    for (const std::vector<std::string>& flags : {std::vector<std::string>{"--impact-x", "nan"},
                                                  {"--impact-z", "inf"},
                                                  {"--pixel-size", "1e-300"},
                                                  {"--pixel-size", "inf"},
                                                  {"--grain-diameter", "nan"},
                                                  {"--threshold", "-1"},
                                                  {"--z-scale", "0"},
                                                  {"--max-cells", "0"}}) {
        std::vector<std::string> args{"analyze", "--dem", dir.file("dem.tif")};
        args.insert(args.end(), flags.begin(), flags.end());
        expect_refusal(run_cratersim(args), flags[0] + ": " + flags[1] + ": ");
    }
    expect_refusal(run_cratersim({"analyze", "--dem", dir.file("dem.tif"), "--z-offset", "1"}),
                   "--z-offset requires --z-scale");
}

TEST(HostileAnalyze, SymbolicLinkLoopIsNamedAsSuch)
{
    TempDir dir;
    fs::create_symlink("b", dir.file("a"));
    fs::create_symlink("a", dir.file("b"));
    expect_refusal(run_cratersim({"analyze", "--dem", dir.file("a")}), "a symbolic link loop");
    expect_refusal(run_cratersim({"info", dir.file("a")}), dir.file("a") + ": a symbolic link loop");
}

TEST(HostileAnalyze, OutDirIsWrittenWholeOrNotAtAll)
{
    TempDir dir;
    morphology::SyntheticCrater c;
    c.shape.q = 0.6;
    morphology::write_geotiff(morphology::render_synthetic(c), dir.file("dem.tif"));
    // One of the four names taken by a folder: refused before the analysis, nothing written.
    fs::create_directories(dir.file("out/elevation_color.png"));
    std::ofstream(dir.file("out/elevation.tif")) << "previous";
    expect_refusal(run_cratersim({"analyze", "--dem", dir.file("dem.tif"), "--out-dir", dir.file("out")}),
                   "elevation_color.png: is a folder");
    EXPECT_EQ(slurp(dir.file("out/elevation.tif")), "previous");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.file("out")), fs::directory_iterator()), 2);
    // A file in the folder's place: refused.
    std::ofstream(dir.file("file")) << "x";
    expect_refusal(run_cratersim({"analyze", "--dem", dir.file("dem.tif"), "--out-dir", dir.file("file")}),
                   "exists and is not a folder");
    // A new folder (and its parent) appears complete, with no staging folder left anywhere.
    const auto ok = run_cratersim({"analyze", "--dem", dir.file("dem.tif"), "--out-dir", dir.file("new/sub")});
    ASSERT_EQ(ok.exit_code, 0) << ok.err;
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir.file("new/sub"))) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"analysis.json", "elevation.tif", "elevation_16bit.png",
                                               "elevation_color.png"}));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.file("new")), fs::directory_iterator()), 1);
    // Into an existing folder: replaced in place, nothing else left there.
    fs::remove_all(dir.file("out/elevation_color.png"));
    ASSERT_EQ(run_cratersim({"analyze", "--dem", dir.file("dem.tif"), "--out-dir", dir.file("out")}).exit_code, 0);
    EXPECT_NE(slurp(dir.file("out/elevation.tif")), "previous");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir.file("out")), fs::directory_iterator()), 4);
}

// analyze RUN.h5: writing back ----------------------------------------------------------------

TEST(HostileAnalyze, RewriteFollowsTheLinkAndKeepsTheMode)
{
    TempDir dir;
    fs::create_directory(dir.file("data"));
    const std::string real = dir.file("data/run.h5");
    io::write_run_file(real, small_run());
    ::chmod(real.c_str(), 0600);
    fs::create_symlink("data/run.h5", dir.file("link.h5"));
    const auto r = run_cratersim({"analyze", dir.file("link.h5")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(fs::is_symlink(dir.file("link.h5")));
    EXPECT_TRUE(io::read_run_file(real).elevation.has_value());  // the target holds the results
    struct stat st {};
    ASSERT_EQ(::stat(real.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
    // The sidecar goes beside the file it describes, nothing beside the link.
    EXPECT_TRUE(fs::exists(dir.file("data/run.xmf")));
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"data", "link.h5"}));
}

TEST(HostileAnalyze, ReadOnlyRunFileIsRefusedAndUnchanged)
{
    TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run());
    ::chmod(path.c_str(), 0444);
    const std::string before = slurp(path);
    expect_refusal(run_cratersim({"analyze", path}), path + ": is read-only: not replaced");
    EXPECT_EQ(slurp(path), before);
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"run.h5", "run.xmf"}));
}

TEST(HostileAnalyze, HardLinksAreSaidToBeSplit)
{
    TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run());
    fs::create_hard_link(path, dir.file("backup.h5"));
    const auto r = run_cratersim({"analyze", path});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.err.find("has 2 hard links"), std::string::npos) << r.err;
}

// render ----------------------------------------------------------------------------------------

TEST(HostileRender, SizeIsParsedWholeAndCheckedFirst)
{
    TempDir dir;
    // Checked before the (missing) run file is even read.
    for (const std::string size : {"4294968320x1024", "1024x-16", "15x15", "8193x16", "16x16x16", "0x0"})
        expect_refusal(run_cratersim({"render", dir.file("none.h5"), "--size", size}), "--size " + size + ": ");
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run());
    for (const std::string size : {"16x16", "16x8192"}) {
        const auto r = run_cratersim({"render", path, "--size", size, "--out", dir.file("s.png")});
        EXPECT_EQ(r.exit_code, 0) << size << ": " << r.err;
    }
}

TEST(HostileRender, OutputPathsAreCheckedBeforeRendering)
{
    TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run());
    const auto before = dir.entries();
    expect_refusal(run_cratersim({"render", path, "--out", dir.path()}), "is a folder; give a file name", "--out ");
    expect_refusal(run_cratersim({"render", path, "--out", dir.file("missing/x.png")}),
                   "folder " + dir.file("missing") + " does not exist");
    expect_refusal(run_cratersim({"render", path, "--out", dir.file("x.jpg")}), "images are written as PNG only");
    expect_refusal(run_cratersim({"morphology-report", "--variants", "1", "--out", dir.file("missing/t.csv")}),
                   "does not exist", "--out ");
    EXPECT_EQ(dir.entries(), before);
}

TEST(HostileRender, EmptyGrainFieldIsBadInput)
{
    TempDir dir;
    io::RunFile run = small_run();
    run.grains = GrainField{};
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, run);
    expect_refusal(run_cratersim({"render", path, "--size", "64x64"}), "holds no grains: nothing to draw");
    EXPECT_FALSE(fs::exists(dir.file("run_top.png")));
}

TEST(HostileRender, StaleTemporaryOfADeadProcessIsRemoved)
{
    TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, small_run());
    const pid_t dead = ::fork();
    if (dead == 0) ::_exit(0);
    ::waitpid(dead, nullptr, 0);
    const std::string stale = dir.file("x.png.tmp-" + std::to_string(dead));
    std::ofstream(stale) << "partial";
    const auto r = run_cratersim({"render", path, "--size", "64x64", "--out", dir.file("x.png")});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_NE(r.err.find("a temporary left by process " + std::to_string(dead)), std::string::npos) << r.err;
}

// check -----------------------------------------------------------------------------------------

TEST(HostileCheck, AbsurdBedsAndIncludesAreRefused)
{
    TempDir dir;
    const std::string big = dir.write("big.toml", "[bed]\ndiameter_m = 1e9\n");
    expect_refusal(run_cratersim({"check", big}), "a grain index can count", big + ": bed.diameter_m = 1e+09");
    const std::string folder = dir.write("folder.toml", "include = \"/tmp\"\n");
    expect_refusal(run_cratersim({"check", folder}), "include = \"/tmp\": is a folder, not a file", folder + ":1: ");
    const std::string self = dir.write("self.toml", "include = \"./self.toml\"\n");
    const auto cycle = run_cratersim({"check", self});
    EXPECT_EQ(cycle.exit_code, 2);
    EXPECT_NE(cycle.err.find("includes itself (cycle)"), std::string::npos) << cycle.err;
    const std::string zero = dir.write("zero.toml", "include = \"/dev/zero\"\n");
    expect_refusal(run_cratersim({"check", zero}), "not a regular file");
    expect_refusal(run_cratersim({"check", "/dev/zero"}), "/dev/zero: not a regular file");
    expect_refusal(run_cratersim({"bed", big, "--cache-dir", dir.file("cache")}), "a grain index can count");
    EXPECT_FALSE(fs::exists(dir.file("cache")));
}

}  // namespace
}  // namespace cratersim
