// SPDX-License-Identifier: MIT
// `cratersim bed`: --json report, the bed cache (reused for the same scene, a new bed for a changed
// parameter, key inputs and the bed's contacts stored in the file). Prepares two tiny beds: labelled physics.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "io/run_file.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::run_cratersim;
using testing::TempDir;

/// The raw text of a top-level JSON value (up to the next comma or newline).
std::string json_value(const std::string& json, const std::string& key)
{
    const std::string k = "\"" + key + "\": ";
    const auto p = json.find(k);
    if (p == std::string::npos) return {};
    const auto b = p + k.size();
    return json.substr(b, json.find_first_of(",\n", b) - b);
}

const char* kTinyScene =
    "[bed]\ndiameter_m = 0.012\nheight_m = 0.01\nsettling_friction = 0.5\n[projectile]\ndiameter_m = 0.009\n"
    "[output]\npath = \"x.h5\"\n";

TEST(BedCli, PreparesCachesReusesAndRebuildsOnAChangedParameter)
{
    TempDir dir;
    const std::string cache = dir.file("cache");
    const std::string scene = dir.write("tiny.toml", kTinyScene);
    const auto first = run_cratersim({"bed", scene, "--json", "--cache-dir", cache});
    ASSERT_EQ(first.exit_code, 0) << first.err;
    EXPECT_EQ(json_value(first.out, "cached"), "false");
    const std::string file = json_value(first.out, "bed_file");
    ASSERT_GT(file.size(), 2u);
    EXPECT_TRUE(std::filesystem::exists(file.substr(1, file.size() - 2)));
    EXPECT_NE(first.err.find("bed: settle"), std::string::npos) << first.err;  // progress on stderr
    for (const char* key : {"phi", "grain_count", "wall_s", "phi_profile", "surface_std_m", "solver_bytes_per_grain"})
        EXPECT_NE(first.out.find(std::string("\"") + key + "\":"), std::string::npos) << key;

    const auto second = run_cratersim({"bed", scene, "--json", "--cache-dir", cache, "--threads", "1"});
    ASSERT_EQ(second.exit_code, 0) << second.err;
    EXPECT_EQ(json_value(second.out, "cached"), "true");
    EXPECT_EQ(json_value(second.out, "bed_file"), file);
    EXPECT_EQ(json_value(second.out, "grain_count"), json_value(first.out, "grain_count"));
    EXPECT_EQ(json_value(second.out, "phi"), json_value(first.out, "phi"));

    // The file holds the bed and the key's inputs.
    const io::RunFile f = io::read_run_file(file.substr(1, file.size() - 2));
    ASSERT_TRUE(f.bed.has_value());
    EXPECT_EQ(std::to_string(f.bed->size()), json_value(first.out, "grain_count"));
    EXPECT_NE(io::run_note(f, "bed_key").find("run.seed = 1\n"), std::string::npos);
    // ...and its contacts with their history, for the impact run to start from (every grain of a
    // settled bed touches another).
    ASSERT_TRUE(f.bed_contacts.has_value());
    EXPECT_EQ(f.bed_contacts->width, 6);  // the paper's EPSD2 rolling model: tangential + rolling
    EXPECT_GT(f.bed_contacts->pair_count(), f.bed->size() / 2);
    EXPECT_GT(f.bed_contacts->wall_count(), 0u);

    const std::string changed = dir.write("seed2.toml", std::string(kTinyScene) + "[run]\nseed = 2\n");
    const auto third = run_cratersim({"bed", changed, "--json", "--cache-dir", cache});
    ASSERT_EQ(third.exit_code, 0) << third.err;
    EXPECT_EQ(json_value(third.out, "cached"), "false");
    EXPECT_NE(json_value(third.out, "bed_file"), file);
}

}  // namespace
}  // namespace cratersim
