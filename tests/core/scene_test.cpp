// SPDX-License-Identifier: MIT
// Scene files: defaults from the paper, every rejection with its message, includes, round trips,
// and the derived numbers.
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "core/format.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::TempDir;

// Loads `text` as scene file `scene.toml` in a fresh folder; returns the one-line diagnostics
// joined, or "" when the scene is valid.
std::string rejection(const std::string& text)
{
    TempDir dir;
    const std::string path = dir.write("scene.toml", text);
    try {
        load_scene(path);
    } catch (const InputError& e) {
        std::string out;
        for (const auto& d : e.diagnostics()) {
            std::string line = d.to_string();
            // Messages name the file by its full path; tests compare from the file name on.
            const auto pos = line.find("scene.toml");
            if (pos != std::string::npos) line = line.substr(pos);
            out += (out.empty() ? "" : "\n") + line;
        }
        return out;
    }
    return "";
}

TEST(Scene, DefaultsAreThePapersTables)
{
    const Scene s = load_scene_text("", "empty.toml");
    EXPECT_EQ(s.grain_material().youngs_modulus_pa, 1.0e8);
    EXPECT_EQ(s.grain_material().density_kg_m3, 2600.0);
    EXPECT_EQ(s.projectile_material().youngs_modulus_pa, 2.0e10);
    EXPECT_EQ(s.projectile_material().density_kg_m3, 7865.0);
    EXPECT_EQ(s.wall_material().youngs_modulus_pa, 2.0e11);
    EXPECT_EQ(s.projectile.diameter_m, 0.025);
    EXPECT_EQ(s.grain_grain, (ContactCoefficients{0.6, 0.52, 0.3}));
    EXPECT_EQ(s.grain_projectile, (ContactCoefficients{0.6, 0.5, 0.05}));
    EXPECT_EQ(s.grain_wall, (ContactCoefficients{0.6, 0.5, 0.05}));
    EXPECT_EQ(s.run.dt_s, 2e-6);
    EXPECT_EQ(s.bed.diameter_m, 0.4);
    EXPECT_EQ(s.bed.packing_fraction, 0.559);
    ASSERT_EQ(s.grains.diameters_m.size(), 5u);
    // Table I: 2.5 mm is 68 % of the grains; the number-mean diameter is 2.5 mm by symmetry.
    EXPECT_NEAR(s.grains.number_fractions()[2], 750128.0 / 1098702.0, 1e-15);
    EXPECT_NEAR(s.grains.mean_diameter_m(), 2.5e-3, 2e-6);
}

TEST(Scene, SceneOverridesDefaults)
{
    const Scene s =
        load_scene_text("[impact]\nalpha_deg = 15\nspeed_m_s = 5.0\n[bed]\npacking_fraction = 0.638\n", "s.toml");
    EXPECT_EQ(s.impact.alpha_deg, 15.0);  // an integer is accepted for a number
    EXPECT_EQ(s.bed.packing_fraction, 0.638);
    EXPECT_EQ(s.bed.diameter_m, 0.4);  // untouched default
}

TEST(SceneRejects, UnknownKeyWithSuggestion)
{
    EXPECT_EQ(rejection("[impact]\nalpah_deg = 30\n"),
              "scene.toml:2: impact.alpah_deg: unknown key (did you mean 'alpha_deg'?)");
}

TEST(SceneRejects, UnknownSectionWithSuggestion)
{
    EXPECT_EQ(rejection("[impcat]\nalpha_deg = 30\n"), "scene.toml:1: impcat: unknown key (did you mean 'impact'?)");
}

TEST(SceneRejects, UnknownKeyInMaterial)
{
    EXPECT_EQ(rejection("[materials.sand]\ndensity = 2500.0\n"),
              "scene.toml:2: materials.sand.density: unknown key (did you mean 'density_kg_m3'?)");
}

TEST(SceneRejects, WrongType)
{
    EXPECT_EQ(rejection("[impact]\nalpha_deg = \"thirty\"\n"),
              "scene.toml:2: impact.alpha_deg = \"thirty\": wrong type: expected a number in degrees");
    EXPECT_EQ(rejection("[run]\nthreads = 2.5\n"), "scene.toml:2: run.threads = 2.5: wrong type: expected an integer");
    EXPECT_EQ(rejection("[grains]\ndiameters_m = 0.0025\n"),
              "scene.toml:2: grains.diameters_m = 0.0025: wrong type: expected an array of numbers");
}

TEST(SceneRejects, NonPositiveSizes)
{
    EXPECT_EQ(rejection("[projectile]\ndiameter_m = -0.01\n"),
              "scene.toml:2: projectile.diameter_m = -0.01: out of range: allowed (0, 10] m");
    EXPECT_EQ(rejection("[grains]\ndiameters_m = [0.0021, 0.0]\nnumber_weights = [1.0, 1.0]\n"),
              "scene.toml:2: grains.diameters_m[1] = 0.0: out of range: allowed (0, 0.1] m");
    EXPECT_EQ(rejection("[bed]\nheight_m = 0\n"), "scene.toml:2: bed.height_m = 0: out of range: allowed (0, inf) m");
}

// The contact law's own limits (core/material.h, LIGGGHTS's checks), refused here with file:line
// rather than by the solver when the run starts.
TEST(SceneRejects, RestitutionOutsideTheContactLawsRange)
{
    EXPECT_EQ(rejection("[contact.grain_grain]\nrestitution = 0.0\n"),
              "scene.toml:2: contact.grain_grain.restitution = 0.0: out of range: allowed (0.05, 1]");
    EXPECT_EQ(rejection("[contact.grain_grain]\nrestitution = 0.05\n"),
              "scene.toml:2: contact.grain_grain.restitution = 0.05: out of range: allowed (0.05, 1]");
    EXPECT_EQ(rejection("[contact.grain_wall]\nrestitution = 1.2\n"),
              "scene.toml:2: contact.grain_wall.restitution = 1.2: out of range: allowed (0.05, 1]");
    EXPECT_EQ(rejection("[contact.grain_wall]\nrestitution = 1.0\n"), "");
    EXPECT_EQ(rejection("[contact.grain_wall]\nrestitution = 0.06\n"), "");
}

TEST(SceneRejects, ImplausibleValuesWithTheirRange)
{
    EXPECT_EQ(rejection("[impact]\nspeed_m_s = 1e308\n"),
              "scene.toml:2: impact.speed_m_s = 1e308: out of range: allowed (0, 1000] m/s");
    EXPECT_EQ(rejection("[contact.grain_grain]\nrolling_friction = 1e308\n"),
              "scene.toml:2: contact.grain_grain.rolling_friction = 1e308: out of range: allowed [0, 1]");
    EXPECT_EQ(rejection("[materials.sand]\ndensity_kg_m3 = 2.6e6\n"),
              "scene.toml:2: materials.sand.density_kg_m3 = 2.6e6: out of range: allowed (0, 30000] kg/m^3");
    EXPECT_EQ(rejection("[impact.spin]\naxis = \"transverse\"\nnu = 1e9\n"),
              "scene.toml:3: impact.spin.nu = 1e9: out of range: allowed [-100, 100]");
    EXPECT_EQ(rejection("[impact]\nspeed_m_s = 1000\n"), "");
    EXPECT_EQ(rejection("[output]\nmap_cell_diameters = 8\n"),
              "scene.toml:2: output.map_cell_diameters = 8: out of range: allowed [0.0625, 4] grain diameters");
    EXPECT_EQ(rejection("[output]\nmap_cell_diameters = 4\n"), "");
}

TEST(SceneRejects, NegativeFriction)
{
    EXPECT_EQ(rejection("[contact.grain_projectile]\nfriction = -0.1\n"),
              "scene.toml:2: contact.grain_projectile.friction = -0.1: out of range: allowed [0, 10]");
    EXPECT_EQ(rejection("[contact.grain_grain]\nrolling_friction = -1e-3\n"),
              "scene.toml:2: contact.grain_grain.rolling_friction = -1e-3: out of range: allowed [0, 1]");
    EXPECT_EQ(rejection("[contact.grain_grain]\nfriction = 0.0\n"), "");
}

TEST(SceneRejects, AlphaOutsideZeroNinety)
{
    EXPECT_EQ(rejection("[impact]\nalpha_deg = 0.0\n"),
              "scene.toml:2: impact.alpha_deg = 0.0: out of range: allowed (0, 90] degrees");
    EXPECT_EQ(rejection("[impact]\nalpha_deg = 95.0\n"),
              "scene.toml:2: impact.alpha_deg = 95.0: out of range: allowed (0, 90] degrees");
    EXPECT_EQ(rejection("[impact]\nalpha_deg = 90.0\n"), "");
}

TEST(SceneRejects, QuotesValuesAsTheFileWritesThem)
{
    // Not as a double prints them (9.5e1 -> 95.0, 2.6e6 -> 2600000.0, 0.551 -> 0.55100000000000005).
    EXPECT_EQ(rejection("[impact]\nalpha_deg = 9.5e1\n"),
              "scene.toml:2: impact.alpha_deg = 9.5e1: out of range: allowed (0, 90] degrees");
    EXPECT_EQ(rejection("[materials.sand]\nyoungs_modulus_pa = 2.6e6   # too soft\n"),
              "scene.toml:2: materials.sand.youngs_modulus_pa = 2.6e6: out of range: allowed [5e+06, inf) Pa");
    EXPECT_EQ(rejection("[contact.grain_grain]\nfriction = -0.551\n"),
              "scene.toml:2: contact.grain_grain.friction = -0.551: out of range: allowed [0, 10]");
    EXPECT_EQ(rejection("impact = { alpha_deg = 1_000.0 }\n"),
              "scene.toml:1: impact.alpha_deg = 1_000.0: out of range: allowed (0, 90] degrees");
    EXPECT_EQ(rejection("[run]\nthreads = -1_0\n"),
              "scene.toml:2: run.threads = -1_0: out of range: allowed [0, 1024]");
}

TEST(SceneRejects, PackingFractionOutsideRange)
{
    EXPECT_EQ(rejection("[bed]\npacking_fraction = 0.50\n"),
              "scene.toml:2: bed.packing_fraction = 0.50: out of range: allowed (0.5, 0.66)");
    EXPECT_EQ(rejection("[bed]\npacking_fraction = 0.66\n"),
              "scene.toml:2: bed.packing_fraction = 0.66: out of range: allowed (0.5, 0.66)");
    EXPECT_EQ(rejection("[bed]\npacking_fraction = 0.638\n"), "");
}

TEST(SceneRejects, TimeStepAboveTwentyPercentOfRayleighTime)
{
    // The critical Rayleigh time is the smallest sand grain's (R = 1.05 mm): 2.93e-5 s.
    const double tr = rayleigh_time(Material{"sand", 1.0e8, 0.3, 2600.0}, 1.05e-3);
    const std::string msg = rejection("[run]\ndt_s = 1e-5\n");
    EXPECT_EQ(msg.rfind("scene.toml:2: run.dt_s = 1e-5: above 20 % of the Rayleigh time ", 0), 0u) << msg;
    EXPECT_NE(msg.find("allowed (0, " + format_number(0.2 * tr) + "] s"), std::string::npos) << msg;
    EXPECT_EQ(rejection("[run]\ndt_s = " + format_number(0.19 * tr) + "\n"), "");
}

TEST(SceneRejects, BedSmallerThanProjectile)
{
    EXPECT_EQ(rejection("[bed]\ndiameter_m = 0.02\n"),
              "scene.toml:2: bed.diameter_m = 0.02: bed smaller than the projectile: allowed (0.025, inf) m "
              "(projectile.diameter_m)");
    EXPECT_EQ(rejection("[bed]\nheight_m = 0.02\n"),
              "scene.toml:2: bed.height_m = 0.02: bed shallower than the projectile: allowed (0.025, inf) m "
              "(projectile.diameter_m)");
}

TEST(SceneRejects, PoissonRatioAndModulus)
{
    EXPECT_EQ(rejection("[materials.sand]\npoisson_ratio = 0.5\n"),
              "scene.toml:2: materials.sand.poisson_ratio = 0.5: out of range: allowed [0, 0.5)");
    EXPECT_EQ(rejection("[materials.sand]\nyoungs_modulus_pa = 0.0\n"),
              "scene.toml:2: materials.sand.youngs_modulus_pa = 0.0: out of range: allowed [5e+06, inf) Pa");
    EXPECT_EQ(rejection("[materials.sand]\nyoungs_modulus_pa = 1e6\n"),
              "scene.toml:2: materials.sand.youngs_modulus_pa = 1e6: out of range: allowed [5e+06, inf) Pa");
    EXPECT_EQ(rejection("[materials.sand]\nyoungs_modulus_pa = 5e6\n"), "");
}

TEST(SceneRejects, EveryProblemOnItsOwnLine)
{
    EXPECT_EQ(rejection("[impact]\nalpha_deg = 120.0\n[contact.grain_grain]\nfriction = -1.0\nfrcition = 0.3\n"),
              "scene.toml:2: impact.alpha_deg = 120.0: out of range: allowed (0, 90] degrees\n"
              "scene.toml:4: contact.grain_grain.friction = -1.0: out of range: allowed [0, 10]\n"
              "scene.toml:5: contact.grain_grain.frcition: unknown key (did you mean 'friction'?)");
}

TEST(SceneRejects, SyntaxError)
{
    const std::string msg = rejection("[impact]\nalpha_deg = = 3\n");
    EXPECT_EQ(msg.rfind("scene.toml:2: TOML syntax error: ", 0), 0u) << msg;
}

TEST(SceneRejects, UnknownMaterialWithSuggestion)
{
    EXPECT_EQ(rejection("[grains]\nmaterial = \"snad\"\n"),
              "scene.toml:2: grains.material = \"snad\": no material named \"snad\" in [materials] (did you mean "
              "'sand'?)");
}

TEST(SceneRejects, UnknownEnumValue)
{
    EXPECT_EQ(rejection("[contact]\nrolling_model = \"epsd\"\n"),
              "scene.toml:2: contact.rolling_model = \"epsd\": unknown value: allowed \"none\", \"cdt\", \"epsd2\"");
    // The allowed values come from the slot tables (core/contact_models.h).
    EXPECT_EQ(rejection("[contact]\nnormal_model = \"hook\"\n"),
              "scene.toml:2: contact.normal_model = \"hook\": unknown value: allowed \"hertz\", \"hooke\"");
}

TEST(SceneRejects, HookeNeedsItsCharacteristicVelocityAndHertzDoesNotReadIt)
{
    EXPECT_EQ(
        rejection("[contact]\nnormal_model = \"hooke\"\n"),
        "scene.toml:2: contact.characteristic_velocity_m_s: missing: normal_model = \"hooke\" needs it (the speed "
        "its stiffness is set for, in (0, 1000] m/s; usually the impact speed)");
    EXPECT_EQ(rejection("[contact]\ncharacteristic_velocity_m_s = 3.0\n"),
              "scene.toml:2: contact.characteristic_velocity_m_s: only read by normal_model = \"hooke\": remove it, or "
              "set contact.normal_model = \"hooke\"");
    EXPECT_EQ(rejection("[contact]\nnormal_model = \"hooke\"\ncharacteristic_velocity_m_s = 0.0\n"),
              "scene.toml:3: contact.characteristic_velocity_m_s = 0.0: out of range: allowed (0, 1000] m/s");
    EXPECT_EQ(rejection("[contact]\nnormal_model = \"hooke\"\ncharacteristic_velocity_m_s = 3.0\n"), "");
}

TEST(SceneRejects, WeightsDoNotMatchDiameters)
{
    EXPECT_EQ(rejection("[grains]\ndiameters_m = [0.002, 0.003]\n"),
              "<datasets>/defaults/paper.toml:54: grains.number_weights: has 5 entries for 2 diameters: give one "
              "weight per diameter");
}

TEST(SceneImpact, SpeedOrFallHeight)
{
    EXPECT_EQ(rejection("[impact]\nspeed_m_s = 2.0\nfall_height_m = 0.3\n"),
              "scene.toml:3: impact.fall_height_m: given together with impact.speed_m_s: give one of the two");
    // A fall height in the scene replaces the defaults' speed: V = sqrt(2 g h).
    const Scene s = load_scene_text("[impact]\nfall_height_m = 0.5\n", "h.toml");
    EXPECT_FALSE(s.impact.speed_m_s.has_value());
    EXPECT_DOUBLE_EQ(s.impact_speed_m_s(), std::sqrt(2.0 * 9.81 * 0.5));
}

TEST(SceneImpact, NamedSpinNeedsOneRate)
{
    EXPECT_EQ(rejection("[impact.spin]\naxis = \"vertical\"\n"),
              "scene.toml:2: impact.spin.axis = \"vertical\": needs impact.spin.rate_rad_s or impact.spin.nu");
    EXPECT_EQ(rejection("[impact.spin]\nrate_rad_s = 900.0\n"),
              "scene.toml:2: impact.spin.rate_rad_s: needs a named axis: set impact.spin.axis to \"transverse\", "
              "\"vertical\" or \"impact_direction\"");
    EXPECT_EQ(rejection("[impact.spin]\naxis = \"vertical\"\nrate_rad_s = 900.0\nnu = 0.4\n"),
              "scene.toml:4: impact.spin.nu: given together with impact.spin.rate_rad_s: give one of the two");
}

TEST(SceneIncludes, RelativeAndEmbedded)
{
    TempDir dir;
    dir.write("glass.toml",
              "[materials.glass]\nyoungs_modulus_pa = 6.3e10\npoisson_ratio = 0.22\n"
              "density_kg_m3 = 2500.0\n[grains]\nmaterial = \"glass\"\n"
              "[run]\ndt_s = 2e-7\n");  // stiff glass: T_R is 1.1e-6 s
    const std::string path =
        dir.write("scene.toml", "include = [\"scenes/default.toml\", \"glass.toml\"]\n[impact]\nalpha_deg = 45.0\n");
    const Scene s = load_scene(path);
    EXPECT_EQ(s.grains.material, "glass");
    EXPECT_EQ(s.grain_material().poisson_ratio, 0.22);
    EXPECT_EQ(s.bed.diameter_m, 0.10);  // from the embedded default scene
    EXPECT_EQ(s.impact.alpha_deg, 45.0);  // the scene itself wins
    ASSERT_EQ(s.sources.size(), 4u);
    EXPECT_EQ(s.sources.front(), "<datasets>/defaults/paper.toml");
    EXPECT_EQ(s.sources.back(), path);
}

TEST(SceneIncludes, MissingIncludeNamesTheFile)
{
    const std::string msg = rejection("include = \"nothere.toml\"\n");
    EXPECT_EQ(msg.rfind("scene.toml:1: include = \"nothere.toml\": no such file", 0), 0u) << msg;
}

TEST(SceneIncludes, CycleIsRefused)
{
    TempDir dir;
    dir.write("a.toml", "include = \"b.toml\"\n");
    dir.write("b.toml", "include = \"a.toml\"\n");
    EXPECT_THROW(load_scene(dir.path() + "/a.toml"), InputError);
}

TEST(SceneIo, MissingFileIsBadInput)
{
    try {
        load_scene("/nonexistent/scene.toml");
        ADD_FAILURE() << "loaded";
    } catch (const InputError& e) {
        EXPECT_STREQ(e.what(), "/nonexistent/scene.toml: no such file");
    }
}

TEST(SceneIncludes, CycleSpelledDifferentlyIsRefused)
{
    // `./self.toml` names the including file itself: compared by canonical path, not by spelling.
    const std::string msg = rejection("include = \"./scene.toml\"\n");
    EXPECT_NE(msg.find("includes itself (cycle)"), std::string::npos) << msg;
    TempDir dir;
    dir.write("a.toml", "include = \"sub/../b.toml\"\n");
    dir.write("b.toml", "include = \"./a.toml\"\n");
    std::filesystem::create_directory(dir.file("sub"));
    EXPECT_THROW(load_scene(dir.file("a.toml")), InputError);
}

TEST(SceneIncludes, FolderDeviceAndLoopAreRefusedWithTheirReason)
{
    TempDir dir;
    std::filesystem::create_directory(dir.file("folder"));
    std::filesystem::create_symlink("loop2", dir.file("loop1"));
    std::filesystem::create_symlink("loop1", dir.file("loop2"));
    for (const auto& [include, reason] : {std::pair<std::string, std::string>{"/tmp", "is a folder, not a file"},
                                          {"folder", "is a folder, not a file"},
                                          {"/dev/zero", "not a regular file (a device, pipe or socket)"},
                                          {"loop1", "a symbolic link loop (too many levels of symbolic links)"}}) {
        const std::string path = dir.write("scene.toml", "include = \"" + include + "\"\n");
        try {
            load_scene(path);
            ADD_FAILURE() << include << " was accepted";
        } catch (const InputError& e) {
            ASSERT_EQ(e.diagnostics().size(), 1u);
            EXPECT_EQ(e.diagnostics()[0].to_string(), path + ":1: include = \"" + include + "\": " + reason);
        }
    }
}

TEST(SceneIo, OversizedOrSpecialSceneFilesAreRefusedBeforeReading)
{
    TempDir dir;
    const std::string big = dir.file("big.toml");
    std::filesystem::resize_file(dir.write("big.toml", ""), kMaxSceneFileBytes + 1);
    try {
        load_scene(big);
        ADD_FAILURE() << "read";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("larger than the 16 MiB"), std::string::npos) << e.what();
    }
    EXPECT_THROW(load_scene("/dev/zero"), InputError);
    EXPECT_THROW(load_scene(dir.path()), InputError);
}

TEST(SceneRoundTrip, ResolveWriteReadGivesTheSameScene)
{
    for (const std::string& text : {
             std::string(""),
             std::string("[impact]\nalpha_deg = 15.0\nfall_height_m = 1.2742\npoint_m = [0.01, -0.02]\n"
                         "[impact.spin]\naxis = \"vertical\"\nrate_rad_s = -900.0\n"),
             std::string("[impact.spin]\naxis = \"impact_direction\"\nnu = 0.3\n[bed]\nsettling_friction = 0.1\n"
                         "[contact]\nrolling_model = \"cdt\"\n[run]\nseed = 123456789012\ndt_s = 1.7e-6\n"
                         "[output]\npath = \"a \\\"quoted\\\" name.h5\"\n"),
             std::string("[contact]\nnormal_model = \"hooke\"\ncharacteristic_velocity_m_s = 3.13\n"),
         }) {
        const Scene a = load_scene_text(text, "a.toml");
        const std::string written = to_toml(a);
        const Scene b = load_scene_text(written, "b.toml");
        EXPECT_EQ(a, b) << written;
        EXPECT_EQ(written, to_toml(b));
    }
    const Scene d = load_default_scene();
    EXPECT_EQ(d, load_scene_text(to_toml(d), "d.toml"));
}

TEST(SceneDerived, DimensionlessGroups)
{
    const Scene s = load_scene_text(
        "[impact]\nalpha_deg = 15.0\nspeed_m_s = 5.0\n"
        "[impact.spin]\naxis = \"vertical\"\nrate_rad_s = 900.0\n",
        "s.toml");
    const SceneDerived d = derive(s);
    EXPECT_DOUBLE_EQ(d.froude, 25.0 / (9.81 * 0.025));  // the paper's Fr = 102 for 5 m/s
    EXPECT_NEAR(d.froude, 102.0, 0.5);
    EXPECT_DOUBLE_EQ(d.fall_height_m, 25.0 / (2 * 9.81));
    EXPECT_NEAR(d.spin_nu, 900.0 * s.grains.mean_diameter_m() / 5.0, 1e-12);
    EXPECT_EQ(d.spin_rad_s, (Vec3{0.0, 900.0, 0.0}));
    EXPECT_EQ(d.spin_sense.rfind("clockwise seen from above", 0), 0u) << d.spin_sense;
    EXPECT_NEAR(d.dt_over_rayleigh, 2e-6 / d.rayleigh_time_grain_s, 1e-15);
    // Uehara et al. with mu_rep = tan(the scene's angle of repose) and H = h.
    const double mu = std::tan(s.bed.repose_angle_deg * std::numbers::pi / 180.0);
    EXPECT_NEAR(
        d.uehara_crater_diameter_m,
        0.9 * std::pow(7865.0 / (2600.0 * mu * mu), 0.25) * std::pow(0.025, 0.75) * std::pow(25.0 / (2 * 9.81), 0.25),
        1e-15);
    // phi V_bed / <V_grain>: about 8e5 grains in the paper's 400 mm x 120 mm bed at phi = 0.559.
    EXPECT_NEAR(d.expected_grain_count, 0.559 * M_PI * 0.2 * 0.2 * 0.12 / s.grains.mean_volume_m3(), 1e-6);
}

TEST(SceneSizing, LiveRegionIsTheAutoContainerPlacedAroundTheImpact)
{
    // The paper's 400 mm x 120 mm bed hit at 60 deg and 4 m/s (fig4b), and the same impact on the
    // container bed.diameter_m = height_m = "auto" chooses: the live region is that container,
    // moved with the impact point (auto centres the capsule by moving the point upstream).
    const std::string impact = "[impact]\nalpha_deg = 60.0\nspeed_m_s = 4.0\n";
    const Scene paper = load_scene_text(impact, "paper.toml");
    const Scene sized = load_scene_text("[bed]\ndiameter_m = \"auto\"\nheight_m = \"auto\"\n" + impact, "sized.toml");
    ASSERT_EQ(paper.bed.diameter_m, 0.4);
    const LiveRegion z = live_region(paper);
    EXPECT_TRUE(z.radial && z.floor && z.holds());
    EXPECT_EQ(z.diameter_m, sized.bed.diameter_m);
    EXPECT_EQ(z.height_m, sized.bed.height_m);
    EXPECT_DOUBLE_EQ(z.center_m[0] - paper.impact.point_m[0], -sized.impact.point_m[0]);
    EXPECT_EQ(z.center_m[1], 0.0);
    EXPECT_GT(z.center_m[0], 0.0);  // downrange of the impact point
    // Held: centres beyond the circle or below the live depth; the surface over the crater is live.
    const double r = 0.5 * z.diameter_m;
    EXPECT_FALSE(z.held(z.center_m[0] + r - 1e-4, 0.001, 0.0));
    EXPECT_TRUE(z.held(z.center_m[0] + r + 1e-4, 0.001, 0.0));
    EXPECT_TRUE(z.held(z.center_m[0], 0.0, r + 1e-4));
    EXPECT_FALSE(z.held(0.0, z.height_m - 1e-4, 0.0));
    EXPECT_TRUE(z.held(0.0, z.height_m + 1e-4, 0.0));
    // An impact point off centre moves the region with it and does not widen it.
    const Scene up = load_scene_text(impact + "point_m = [-0.1, 0.02]\n", "up.toml");
    const LiveRegion zu = live_region(up);
    EXPECT_EQ(zu.diameter_m, z.diameter_m);
    EXPECT_EQ(zu.height_m, z.height_m);
    EXPECT_DOUBLE_EQ(zu.center_m[0], z.center_m[0] - 0.1);
    EXPECT_DOUBLE_EQ(zu.center_m[1], 0.02);
    // A bed reaching beyond it by no more than the wall band (5 <d>) is all live: the default
    // scene's 100 mm x 30 mm bed (auto would choose 95 mm x 40 mm), and a bed of the live size.
    EXPECT_FALSE(live_region(load_default_scene()).holds());
    EXPECT_FALSE(live_region(sized).holds());
    // Deeper only: the floor is held, the side not.
    const Scene deep =
        load_scene_text("[bed]\ndiameter_m = " + std::to_string(sized.bed.diameter_m) + "\nheight_m = 0.12\n" + impact +
                            "point_m = [" + std::to_string(sized.impact.point_m[0]) + ", 0.0]\n",
                        "deep.toml");
    const LiveRegion zd = live_region(deep);
    EXPECT_FALSE(zd.radial);
    EXPECT_TRUE(zd.floor);
    // On by default (datasets/defaults/paper.toml), written back and read again.
    EXPECT_TRUE(paper.run.hold_far_bed);
    const Scene off = load_scene_text(impact + "[run]\nhold_far_bed = false\n", "off.toml");
    EXPECT_FALSE(off.run.hold_far_bed);
    EXPECT_EQ(off, load_scene_text(to_toml(off), "again.toml"));
    // The grains it may move: the live cylinder's share of the bed's expected grains (the bed's
    // when nothing is held: hold_far_bed or sleeping off, or a bed no larger than the region).
    EXPECT_TRUE(holds_far_bed(paper));
    const double all = derive(paper).expected_grain_count;
    EXPECT_NEAR(live_grain_estimate(paper),
                all * (z.diameter_m / 0.4) * (z.diameter_m / 0.4) * (z.height_m / paper.bed.height_m), 1e-6 * all);
    EXPECT_LT(live_grain_estimate(paper), 0.2 * all);
    EXPECT_FALSE(holds_far_bed(off));
    EXPECT_EQ(live_grain_estimate(off), derive(off).expected_grain_count);
    const Scene awake = load_scene_text(impact + "[run]\nsleeping = false\n", "awake.toml");
    EXPECT_FALSE(holds_far_bed(awake));
    EXPECT_EQ(live_grain_estimate(sized), derive(sized).expected_grain_count);
}

TEST(SceneSizing, AContainerThatCannotHoldTheImpactSaysWhereToPutItAndWhatSizeToUse)
{
    // The paper's 400 mm bed hit at its centre at 15 deg and 8 m/s (fig4f): the estimated travel
    // carries the crater past the wall; at 60 deg and 4 m/s (fig4b) it fits.
    const Scene grazing = load_scene_text("[impact]\nalpha_deg = 15.0\nspeed_m_s = 8.0\n", "fig4f.toml");
    const ContainerFit f = container_fit(grazing);
    const BedSizing b = estimate_bed_size(grazing);
    EXPECT_FALSE(f.fits);
    EXPECT_EQ(f.wall_radius_m, 0.2);
    EXPECT_DOUBLE_EQ(f.reach_m, b.travel_m + b.crater_capsule_radius_m);  // from the centre to the travel's end
    EXPECT_GT(f.reach_m, f.wall_radius_m);
    EXPECT_DOUBLE_EQ(f.centred_point_m[0], -0.5 * b.travel_m);
    EXPECT_DOUBLE_EQ(f.centred_reach_m, 0.5 * b.travel_m + b.crater_capsule_radius_m);
    const std::string w = container_fit_warning(grazing, "fig4f.toml");
    EXPECT_NE(w.find("fig4f.toml"), std::string::npos) << w;
    EXPECT_NE(w.find("impact.point_m = ["), std::string::npos) << w;  // centred, it fits
    EXPECT_NE(w.find("bed.diameter_m >= " + format_number(f.diameter_m)), std::string::npos) << w;
    // Moved to the suggested point, it fits; so does the suggested diameter at the centre, and
    // one step (5 mm) less does not.
    const auto with = [](const std::string& extra) {
        return load_scene_text("[impact]\nalpha_deg = 15.0\nspeed_m_s = 8.0\n" + extra, "s.toml");
    };
    const ContainerFit moved = container_fit(with("point_m = [" + format_number(f.centred_point_m[0]) + ", 0.0]\n"));
    EXPECT_TRUE(moved.fits);
    EXPECT_TRUE(
        container_fit_warning(with("point_m = [" + format_number(f.centred_point_m[0]) + ", 0.0]\n"), "s").empty());
    const std::string wider = "[bed]\ndiameter_m = " + format_number(f.diameter_m) + "\n";
    EXPECT_TRUE(container_fit(with(wider)).fits);
    EXPECT_FALSE(
        container_fit(with("[bed]\ndiameter_m = " + format_number(f.diameter_m - kBedSizeStep_m) + "\n")).fits);
    // Where even the centred estimate is wider than the bed, only a larger bed is offered.
    const Scene narrow = with("[bed]\ndiameter_m = 0.2\n");
    const std::string wn = container_fit_warning(narrow, "narrow.toml");
    EXPECT_EQ(wn.find("set impact.point_m"), std::string::npos) << wn;
    EXPECT_NE(wn.find("use bed.diameter_m >= "), std::string::npos) << wn;
    // fig4b fits at the centre; an auto container holds its impact by construction.
    EXPECT_TRUE(container_fit(load_scene_text("[impact]\nalpha_deg = 60.0\nspeed_m_s = 4.0\n", "fig4b.toml")).fits);
    EXPECT_TRUE(container_fit(with("[bed]\ndiameter_m = \"auto\"\n")).fits);
    EXPECT_TRUE(container_fit(load_default_scene()).fits);

    // The grains it may move where the live circle reaches past the wall: the lens inside the
    // container, counted here on a grid.
    const LiveRegion z = live_region(grazing);
    ASSERT_TRUE(z.radial && z.floor);
    ASSERT_GT(std::hypot(z.center_m[0], z.center_m[1]) + 0.5 * z.diameter_m, 0.2);
    const int n = 800;
    long inside_bed = 0, inside_both = 0;
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < n; ++k) {
            const double x = -0.2 + 0.4 * (i + 0.5) / n, zz = -0.2 + 0.4 * (k + 0.5) / n;
            if (std::hypot(x, zz) > 0.2) continue;
            ++inside_bed;
            if (!z.held(x, 0.0, zz)) ++inside_both;
        }
    const double share = static_cast<double>(inside_both) / static_cast<double>(inside_bed);
    const double all = derive(grazing).expected_grain_count;
    EXPECT_NEAR(live_grain_estimate(grazing), all * share * z.height_m / grazing.bed.height_m, 2e-3 * all);
    EXPECT_LT(share, 0.9 * (z.diameter_m / 0.4) * (z.diameter_m / 0.4));  // not the whole circle's area
}

TEST(SceneSizing, AGrownLiveRegionIsTheSmallestCircleAroundTheOldOneAndTheDisk)
{
    // fig4b's live region on the paper's bed (run.grow_live_region on by default), and a
    // projectile whose crater disk reaches out of it downrange.
    const Scene paper = load_scene_text("[impact]\nalpha_deg = 60.0\nspeed_m_s = 4.0\n", "paper.toml");
    EXPECT_TRUE(paper.run.grow_live_region);
    const LiveRegion z = live_region(paper);
    const double big_r = 0.5 * z.diameter_m, rho = 0.06;
    // Inside already (the disk and the depth): the region itself.
    const LiveRegion same = grown_live_region(paper, z, z.center_m, big_r - 1e-3, 0.5 * z.height_m);
    EXPECT_EQ(same.center_m, z.center_m);
    EXPECT_EQ(same.diameter_m, z.diameter_m);
    EXPECT_EQ(same.height_m, z.height_m);
    // Out by 30 mm downrange and 10 mm sideways: the circle tangent to both, holding both.
    const std::array<double, 2> q{z.center_m[0] + big_r - rho + 0.03, z.center_m[1] + 0.01};
    const LiveRegion g = grown_live_region(paper, z, q, rho, 0.0);
    const double dist = std::hypot(q[0] - z.center_m[0], q[1] - z.center_m[1]);
    const double r_new = 0.5 * g.diameter_m;
    EXPECT_NEAR(r_new, 0.5 * (dist + big_r + rho), 1e-15);
    EXPECT_NEAR(std::hypot(g.center_m[0] - z.center_m[0], g.center_m[1] - z.center_m[1]) + big_r, r_new, 1e-15);
    EXPECT_NEAR(std::hypot(g.center_m[0] - q[0], g.center_m[1] - q[1]) + rho, r_new, 1e-15);
    EXPECT_EQ(g.height_m, z.height_m);
    EXPECT_TRUE(g.radial && g.floor);
    // Nothing that was live is held now, and the disk is live.
    for (int k = 0; k < 72; ++k) {
        const double a = k * std::numbers::pi / 36.0, c = std::cos(a), sn = std::sin(a);
        const double x0 = z.center_m[0] + (big_r - 1e-9) * c, z0 = z.center_m[1] + (big_r - 1e-9) * sn;
        EXPECT_FALSE(g.held(x0, 0.001, z0)) << k;
        EXPECT_FALSE(g.held(q[0] + (rho - 1e-9) * c, 0.001, q[1] + (rho - 1e-9) * sn)) << k;
    }
    // Deeper: only the floor moves.
    const LiveRegion d = grown_live_region(paper, z, z.center_m, 0.0, z.height_m + 0.01);
    EXPECT_EQ(d.diameter_m, z.diameter_m);
    EXPECT_EQ(d.height_m, z.height_m + 0.01);
    EXPECT_TRUE(d.held(0.0, z.height_m + 0.011, 0.0));
    EXPECT_FALSE(d.held(0.0, z.height_m + 0.009, 0.0));
    // Grown past the bed (within the wall band of its wall, and its floor): nothing held there.
    const LiveRegion all = grown_live_region(paper, z, {0.0, 0.0}, 0.2, paper.bed.height_m);
    EXPECT_FALSE(all.radial);
    EXPECT_FALSE(all.floor);
    EXPECT_FALSE(all.holds());
    // A disk that holds the old circle replaces it.
    const LiveRegion over = grown_live_region(paper, z, z.center_m, big_r + 0.01, 0.0);
    EXPECT_EQ(over.center_m, z.center_m);
    EXPECT_EQ(over.diameter_m, 2.0 * (big_r + 0.01));
    // Off, written back and read again.
    const Scene off =
        load_scene_text("[impact]\nalpha_deg = 60.0\nspeed_m_s = 4.0\n[run]\ngrow_live_region = false\n", "off.toml");
    EXPECT_FALSE(off.run.grow_live_region);
    EXPECT_EQ(off, load_scene_text(to_toml(off), "again.toml"));
}

TEST(SceneSizing, AutoHoldsTheEstimatedCraterAndTravel)
{
    const auto sized = [](double alpha, const std::string& extra = "") {
        return load_scene_text("[bed]\ndiameter_m = \"auto\"\nheight_m = \"auto\"\n[impact]\nalpha_deg = " +
                                   std::to_string(alpha) + "\nspeed_m_s = 4.0\n" + extra,
                               "auto.toml");
    };
    // Uehara et al. (2003) depth, solved by hand for H = h + d: d = k (h + d)^(1/3).
    const Scene v = sized(90.0);
    const BedSizing z = estimate_bed_size(v);
    const double mu = std::tan(v.bed.repose_angle_deg * std::numbers::pi / 180.0);
    const double k = 0.14 / mu * std::sqrt(7865.0 / (0.559 * 2600.0)) * std::pow(0.025, 2.0 / 3.0);
    const double h = 16.0 / (2 * 9.81);
    EXPECT_NEAR(z.penetration_m, k * std::cbrt(h + z.penetration_m), 1e-12);
    EXPECT_NEAR(z.penetration_m, 0.0366, 5e-4);  // 1.5 D_p for the paper's 4 m/s ball
    EXPECT_DOUBLE_EQ(z.crater_diameter_m, derive(v).uehara_crater_diameter_m);
    EXPECT_EQ(z.travel_m, 0.0);
    // Normal impact: centred, the crater plus 10 <d> each side and at least 3 D_p from the ball's
    // path (bed.wall_distance_projectile_diameters; here 10 <d> past this crater's edge is 2.7 D_p,
    // so the D_p floor sets it), rounded up to 5 mm.
    EXPECT_EQ(v.impact.point_m, (std::array<double, 2>{0.0, 0.0}));
    const double by_crater = 0.5 * z.crater_diameter_m + 10.0 * v.grains.mean_diameter_m();
    EXPECT_LT(by_crater, 3.0 * 0.025);
    const double rho = 3.0 * 0.025;
    EXPECT_DOUBLE_EQ(z.capsule_radius_m, rho);
    EXPECT_GE(v.bed.diameter_m, 2.0 * rho - 1e-12);
    EXPECT_LT(v.bed.diameter_m, 2.0 * rho + kBedSizeStep_m);
    EXPECT_NEAR(std::remainder(v.bed.diameter_m, kBedSizeStep_m), 0.0, 1e-12);
    EXPECT_GE(v.bed.height_m, z.penetration_m + 10.0 * v.grains.mean_diameter_m());
    EXPECT_LT(v.bed.height_m, z.penetration_m + 10.0 * v.grains.mean_diameter_m() + kBedSizeStep_m);
    EXPECT_TRUE(v.bed.diameter_auto && v.bed.height_auto);

    // 15 deg: the travel d / tan(alpha) downrange; the impact point moves upstream by half of it.
    const Scene l = sized(15.0);
    const BedSizing zl = estimate_bed_size(l);
    EXPECT_NEAR(zl.travel_m, zl.penetration_m / std::tan(15.0 * std::numbers::pi / 180.0), 1e-15);
    EXPECT_DOUBLE_EQ(l.impact.point_m[0], -0.5 * zl.travel_m);
    EXPECT_GE(l.bed.diameter_m, zl.travel_m + 2.0 * rho);
    EXPECT_LT(l.bed.diameter_m, zl.travel_m + 2.0 * rho + kBedSizeStep_m);
    EXPECT_GT(l.bed.diameter_m, v.bed.diameter_m + 0.1);
    // A given impact point is kept and the container sized around it.
    const Scene p = sized(15.0, "point_m = [0.02, 0.01]\n");
    EXPECT_EQ(p.impact.point_m, (std::array<double, 2>{0.02, 0.01}));
    EXPECT_GE(0.5 * p.bed.diameter_m, std::hypot(0.02 + zl.travel_m, 0.01) + rho);
    // Wider margins, a larger bed (the crater's margin now past the D_p floor); a given height stays.
    const Scene m = load_scene_text(
        "[bed]\ndiameter_m = \"auto\"\nheight_m = 0.05\nwall_margin_diameters = 30.0\n"
        "[impact]\nalpha_deg = 90.0\nspeed_m_s = 4.0\n",
        "margin.toml");
    const double rho_m = 0.5 * z.crater_diameter_m + 30.0 * v.grains.mean_diameter_m();
    EXPECT_GT(rho_m, rho);
    EXPECT_GE(m.bed.diameter_m, 2.0 * rho_m);
    EXPECT_LT(m.bed.diameter_m, 2.0 * rho_m + kBedSizeStep_m);
    EXPECT_EQ(m.bed.height_m, 0.05);
    EXPECT_FALSE(m.bed.height_auto);
    // Written back as "auto", it resolves to the same scene.
    for (const Scene* s : {&v, &l, &p}) EXPECT_EQ(*s, load_scene_text(to_toml(*s), "again.toml")) << to_toml(*s);
}

TEST(SceneSizing, TheWallStaysThreeProjectileDiametersFromTheBallWhateverTheCrater)
{
    const auto sized = [](double speed, const std::string& extra = "") {
        return load_scene_text("[bed]\ndiameter_m = \"auto\"\nheight_m = \"auto\"\n" + extra +
                                   "[impact]\nalpha_deg = 90.0\nspeed_m_s = " + std::to_string(speed) + "\n",
                               "auto.toml");
    };
    const double dp = 0.025;
    // A slow impact (fig4a's 0.5 m/s): its 30 mm crater with 10 <d> of margin would put the wall
    // 1.6 D_p from the ball; the floor of 3 D_p (the paper defaults) sets the container instead.
    const Scene slow = sized(0.5);
    const BedSizing zs = estimate_bed_size(slow);
    const double by_crater = 0.5 * std::max(zs.crater_diameter_m, dp) + 10.0 * slow.grains.mean_diameter_m();
    EXPECT_LT(by_crater, 2.0 * dp);
    EXPECT_DOUBLE_EQ(zs.capsule_radius_m, 3.0 * dp);
    EXPECT_GE(slow.bed.diameter_m, 6.0 * dp - 1e-12);
    EXPECT_LT(slow.bed.diameter_m, 6.0 * dp + kBedSizeStep_m);
    // Off (0), the crater's margin alone, as before the floor.
    const Scene off = sized(0.5, "wall_distance_projectile_diameters = 0.0\n");
    EXPECT_DOUBLE_EQ(estimate_bed_size(off).capsule_radius_m, by_crater);
    EXPECT_LT(off.bed.diameter_m, slow.bed.diameter_m - 0.03);
    // A fast impact's crater (9 m/s) reaches past the floor: the floor changes nothing there.
    const Scene fast = sized(9.0), fast_off = sized(9.0, "wall_distance_projectile_diameters = 0.0\n");
    EXPECT_GT(estimate_bed_size(fast).capsule_radius_m, 3.0 * dp);
    EXPECT_EQ(fast.bed.diameter_m, fast_off.bed.diameter_m);
    // The live region on the paper's 400 mm bed follows it: the slow impact's region is its container.
    Scene held = load_scene_text("[impact]\nalpha_deg = 90.0\nspeed_m_s = 0.5\n", "held.toml");
    const LiveRegion live = live_region(held);
    EXPECT_TRUE(live.radial);
    EXPECT_DOUBLE_EQ(live.diameter_m, slow.bed.diameter_m);
    EXPECT_EQ(slow, load_scene_text(to_toml(slow), "again.toml"));
}

TEST(SceneRejects, SizeThatIsNeitherANumberNorAuto)
{
    EXPECT_EQ(rejection("[bed]\ndiameter_m = \"big\"\n"),
              "scene.toml:2: bed.diameter_m = \"big\": expected a number in m or \"auto\"");
    EXPECT_EQ(rejection("[bed]\nwall_margin_diameters = -1.0\n"),
              "scene.toml:2: bed.wall_margin_diameters = -1.0: out of range: allowed [0, 1000] grain diameters");
    EXPECT_EQ(rejection("[bed]\nwall_distance_projectile_diameters = 200.0\n"),
              "scene.toml:2: bed.wall_distance_projectile_diameters = 200.0: out of range: allowed [0, 100] "
              "projectile diameters");
}

TEST(SceneDerived, TransverseSpinSense)
{
    const Scene top = load_scene_text("[impact.spin]\naxis = \"transverse\"\nrate_rad_s = 300.0\n", "s.toml");
    EXPECT_EQ(derive(top).spin_sense.rfind("topspin", 0), 0u);
    EXPECT_EQ(top.spin_rad_s(), (Vec3{0.0, 0.0, 300.0}));
    const Scene back = load_scene_text("[impact.spin]\naxis = \"transverse\"\nnu = -0.5\n", "s.toml");
    EXPECT_EQ(derive(back).spin_sense.rfind("backspin", 0), 0u);
    EXPECT_NEAR(derive(back).spin_nu, -0.5, 1e-12);
}

TEST(SceneDerived, ImpactDirectionSpinIsAlongTheVelocity)
{
    const Scene s = load_scene_text(
        "[impact]\nalpha_deg = 30.0\n[impact.spin]\naxis = \"impact_direction\"\n"
        "rate_rad_s = 100.0\n",
        "s.toml");
    const Vec3 w = s.spin_rad_s();
    const Vec3 v = s.impact_velocity_m_s();
    EXPECT_NEAR(w[0] * v[1] - w[1] * v[0], 0.0, 1e-9);  // parallel
    EXPECT_NEAR(std::hypot(w[0], w[1]), 100.0, 1e-12);
    EXPECT_GT(derive(s).spin_nu, 0.0);
}

}  // namespace
}  // namespace cratersim
