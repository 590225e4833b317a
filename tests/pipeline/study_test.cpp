// SPDX-License-Identifier: MIT
// Speed-accuracy studies (pipeline/study.h) without running anything: a study file makes the
// reference on each seed and every setting on its seeds, as one sweep; knobs past their range
// become refused settings named with the reason; bad study files are refused with file, line and
// key. The errors against a summary made for the test: tolerance = max(seed spread, 3 %), class and
// fate flips, failed runs, the wall band and the Pareto front.
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "pipeline/study.h"
#include "pipeline/sweep_charts.h"
#include "render/chart.h"
#include "tests/support/test_support.h"

namespace cratersim::pipeline {
namespace {

using testing::read_file;
using testing::run_cratersim;
using testing::TempDir;

const char* kBase =
    "[bed]\ndiameter_m = 0.03\nheight_m = 0.012\n[projectile]\ndiameter_m = 0.009\n[impact]\nalpha_deg = "
    "60.0\nspeed_m_s = 1.0\n[run]\nend_time_s = 0.02\n";

const char* kStudy =
    "scene = \"base.toml\"\nseeds = [1, 2, 3]\n[reference]\nname = \"faithful\"\n\"run.sleeping\" = false\n"
    "[[setting]]\nname = \"fast\"\n[vary]\n\"run.dt_s\" = [1e-6, 3e-6, 1e-4]\n";

std::string study_file(const TempDir& dir, const std::string& text = kStudy)
{
    dir.write("base.toml", kBase);
    return dir.write("study.toml", text);
}

std::string refusal(const TempDir& dir, const std::string& text)
{
    try {
        load_study(study_file(dir, text), dir.file("out"));
    } catch (const InputError& e) {
        return e.what();
    }
    return "(accepted)";
}

TEST(Study, CasesAreTheReferenceOnEachSeedThenEverySettingAndKnobsPastTheirRangeAreRefusedByName)
{
    TempDir dir;
    const StudyPlan plan = load_study(study_file(dir), dir.file("out"));
    ASSERT_EQ(plan.settings.size(), 5u);  // faithful, fast, dt 1e-6, 3e-6, 1e-4
    EXPECT_EQ(plan.settings[0].name, "faithful");
    EXPECT_TRUE(plan.settings[0].reference);
    EXPECT_EQ(plan.settings[2].name, "dt_s = 1e-06");
    EXPECT_EQ(plan.settings[4].refused.rfind("run.dt_s = ", 0), 0u) << plan.settings[4].refused;
    EXPECT_NE(plan.settings[4].refused.find("Rayleigh"), std::string::npos) << plan.settings[4].refused;
    ASSERT_EQ(plan.cases.size(), 6u);  // 3 reference seeds, then fast, dt 1e-6, dt 3e-6 on seed 1
    ASSERT_EQ(plan.sweep.cases.size(), 6u);
    for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_EQ(plan.cases[k].setting, 0u);
        EXPECT_EQ(plan.sweep.cases[k].scene.run.seed, k + 1);
        EXPECT_FALSE(plan.sweep.cases[k].scene.run.sleeping);
    }
    EXPECT_TRUE(plan.sweep.cases[3].scene.run.sleeping);  // the base scene's default
    EXPECT_EQ(plan.sweep.cases[3].scene.run.seed, 1u);
    EXPECT_DOUBLE_EQ(plan.sweep.cases[5].scene.run.dt_s, 3e-6);
    EXPECT_FALSE(std::filesystem::exists(dir.file("out")));  // nothing written
    prepare_study_folder(plan);
    EXPECT_EQ(read_file(plan.sweep_path), plan.sweep_text);
    // The written sweep is an ordinary sweep file: the same cases.
    EXPECT_EQ(load_sweep(plan.sweep_path, dir.file("out")).cases.size(), 6u);
}

TEST(Study, BadStudyFilesAreRefusedWithFileLineAndKey)
{
    TempDir dir;
    const std::string seeds = "scene = \"base.toml\"\nseeds = [1]\n";
    EXPECT_NE(refusal(dir, seeds + "[reference]\n[[setting]]\nname = \"a\"\nbogus = 1\n").find("study.toml:6"),
              std::string::npos);
    EXPECT_NE(refusal(dir, "scene = \"base.toml\"\n[reference]\n[vary]\n\"run.dt_s\" = [1e-6]\n").find("seeds"),
              std::string::npos);
    EXPECT_NE(refusal(dir, seeds + "[[setting]]\nname = \"a\"\n").find("[reference]"), std::string::npos);
    EXPECT_NE(refusal(dir, seeds + "[reference]\n").find("nothing to compare"), std::string::npos);
    EXPECT_NE(refusal(dir, seeds + "[reference]\n\"run.seed\" = 3\n[[setting]]\nname = \"a\"\n").find("run.seed"),
              std::string::npos);
    EXPECT_NE(refusal(dir, seeds + "[reference]\n[[setting]]\nname = \"a\"\n[[setting]]\nname = \"a\"\n")
                  .find("two settings are named \"a\""),
              std::string::npos);
    EXPECT_NE(refusal(dir, "scene = \"base.toml\"\nseeds = [1, 1]\n[reference]\n[[setting]]\nname = \"a\"\n")
                  .find("seed 1 twice"),
              std::string::npos);
    // A refused reference or named setting ends the study; so does a knob refused at every value.
    const std::string bad_ref = refusal(dir, seeds + "[reference]\n\"run.dt_s\" = 1e-3\n[[setting]]\nname = \"a\"\n");
    EXPECT_NE(bad_ref.find("study.toml: [reference]"), std::string::npos) << bad_ref;
    EXPECT_NE(bad_ref.find("Rayleigh"), std::string::npos) << bad_ref;
    EXPECT_NE(refusal(dir, seeds + "[reference]\n[[setting]]\nname = \"a\"\n\"impact.speed_m_s\" = -1\n")
                  .find("setting \"a\""),
              std::string::npos);
    EXPECT_NE(refusal(dir, seeds + "[reference]\n[vary]\n\"run.dt_s\" = [1e-3, 1e-4]\n").find("every value is refused"),
              std::string::npos);
    EXPECT_NE(refusal(dir, seeds + "[reference]\n[vary]\n\"run.nonsense\" = [1, 2]\n").find("every value is refused"),
              std::string::npos);
}

/// A summary as the sweep writes it, for the plan of kStudy (cases 1-6).
std::string summary_csv()
{
    // l_x: the reference spreads 0.040 .. 0.044 (spread 0.004); d_area identical (spread 0: 3 %).
    const std::string head =
        "case,status,fate,crater_class,wall_time_s,particle_steps,delta_x_over_dp,delta_y_over_dp,delta_z_over_dp,"
        "l_x_m,l_z_m,d_area_m,max_depth_m,volume_m3,rim_height_m,suggested_bed_diameter_m,map_cell_size_m,"
        "grain_diameter_m,end_reason,error\n";
    const std::string ref = ",partial_burying,circle,100,1e9,0.5,0.6,0,";
    return head +  //
           "case-0001,done" + ref + "0.040,0.040,0.040,0.010,1e-6,0.002,,6e-4,2.5e-3,rest,\n" + "case-0002,done" + ref +
           "0.044,0.040,0.040,0.010,1e-6,0.002,,6e-4,2.5e-3,rest,\n" + "case-0003,done" + ref +
           "0.042,0.040,0.040,0.010,1e-6,0.002,,6e-4,2.5e-3,rest,\n" +
           // fast: L_x off by 0.003 (inside the spread), D_area by 2 % (inside 3 %): free, 10x faster.
           "case-0004,done,partial_burying,circle,10,1e8,0.5,0.6,0.01,0.043,0.040,0.0408,0.010,1e-6,0.002,,6e-4,"
           "2.5e-3,rest,\n" +
           // dt 1e-6: D_area 10 % off and a class the reference never took.
           "case-0005,done,partial_burying,ellipse,50,5e8,0.5,0.6,0,0.040,0.040,0.044,0.010,1e-6,0.002,0.06,6e-4,"
           "2.5e-3,rest,\n" +
           "case-0006,failed,,,,,,,,,,,,,,,,,,\"numerically unstable at t = 0.01 s: halve run.dt_s\"\n";
}

TEST(Study, ErrorsAgainstTheReferenceOnTheSameSeedWithinTheSeedSpreadOrThreePercent)
{
    TempDir dir;
    const StudyPlan plan = load_study(study_file(dir), dir.file("out"));
    const StudyResult r = evaluate_study(plan, read_summary_csv(dir.write("summary.csv", summary_csv())));
    const auto metric = [](const std::string& name) {
        for (std::size_t k = 0; k < study_metrics().size(); ++k)
            if (study_metrics()[k].column == name) return k;
        ADD_FAILURE() << name;
        return std::size_t{0};
    };
    const std::size_t lx = metric("l_x_m"), da = metric("d_area_m"), dz = metric("delta_z_over_dp");
    EXPECT_NEAR(r.spread[lx], 0.004, 1e-12);
    EXPECT_NEAR(r.spread[da], 0.0, 1e-15);
    ASSERT_EQ(r.cases.size(), 6u);
    const StudyCaseResult& fast = r.cases[3];
    EXPECT_EQ(fast.status, "done");
    EXPECT_NEAR(fast.errors[lx].reference, 0.040, 1e-12);  // seed 1's reference, not the mean
    EXPECT_NEAR(fast.errors[lx].error, 0.003, 1e-12);
    EXPECT_NEAR(fast.errors[lx].tolerance, 0.004, 1e-12);
    EXPECT_NEAR(fast.errors[da].tolerance, 0.03 * 0.040, 1e-12);
    EXPECT_NEAR(fast.errors[da].relative, 0.02, 1e-9);
    EXPECT_NEAR(fast.errors[dz].tolerance, 0.03, 1e-12);  // 3 % of D_p where delta is ~0
    EXPECT_NEAR(fast.normalized_error, 0.75, 1e-9);  // L_x: 0.003 / 0.004
    EXPECT_TRUE(fast.failures.empty());
    const StudySettingResult& s_fast = r.settings[1];
    EXPECT_TRUE(s_fast.free);
    EXPECT_NEAR(s_fast.speedup, 10.0, 1e-9);
    EXPECT_TRUE(s_fast.pareto);
    EXPECT_TRUE(r.settings[0].pareto);  // the slowest, but exact
    const StudySettingResult& dt1 = r.settings[2];
    EXPECT_FALSE(dt1.free);
    EXPECT_FALSE(dt1.pareto);  // failed settings are off the front
    ASSERT_EQ(dt1.failures.size(), 2u);
    EXPECT_NE(dt1.failures[0].find("wall band"), std::string::npos);
    EXPECT_NE(dt1.failures[1].find("class flip: ellipse, reference: circle"), std::string::npos) << dt1.failures[1];
    EXPECT_NEAR(r.cases[4].errors[da].normalized, 0.004 / (0.03 * 0.040), 1e-9);
    const StudySettingResult& dt3 = r.settings[3];
    ASSERT_EQ(dt3.failures.size(), 1u);
    EXPECT_NE(dt3.failures[0].find("run failed: numerically unstable"), std::string::npos);
    EXPECT_TRUE(std::isnan(dt3.normalized_error));
    const StudySettingResult& refused = r.settings[4];
    EXPECT_TRUE(refused.cases.empty());
    ASSERT_EQ(refused.failures.size(), 1u);
    EXPECT_EQ(refused.failures[0].rfind("refused: ", 0), 0u);

    // The CSV: a row per case and per refused setting, every row as long as the header.
    const std::string csv = study_csv(r);
    const std::string path = dir.write("study.csv", csv);
    const SummaryTable t = read_summary_csv(path);
    EXPECT_EQ(t.rows.size(), 7u);
    EXPECT_EQ(t.text(t.rows[6], t.column("status", "test")), "refused");
    EXPECT_EQ(t.text(t.rows[3], t.column("setting_free", "test")), "1");
    EXPECT_NEAR(t.number(t.rows[3], t.column("l_x_m_tolerance", "test")), 0.004, 1e-12);
    // The chart, both formats, and the report.
    write_study_chart(r, dir.file("c.png"), "test");
    write_study_chart(r, dir.file("c.svg"), "test");
    EXPECT_GT(read_file(dir.file("c.png")).size(), 10000u);
    EXPECT_NE(read_file(dir.file("c.svg")).find("<svg"), std::string::npos);
    const std::string json = study_report(r).to_json();
    EXPECT_NE(json.find("\"fast\""), std::string::npos);
    EXPECT_NE(json.find("\"pareto\": true"), std::string::npos);
}

TEST(Study, ASettingOnSeveralSeedsIsJudgedByItsMeanAndATimeCapOnlyWhereItsSeedsReferenceRested)
{
    // Settings on the reference's three beds. "scattered": every seed's L_x 0.003-0.006 off its
    // pair (1.5x the tolerance on two of them) but its mean 0.001 off the reference's (0.25x): free.
    // "biased": 0.005 above on every seed, mean 0.005 (1.25x): outside. The reference on seed 3
    // ended at the time cap: its own case is flagged, a setting resting there is not; "biased" on
    // seed 2 at the time cap where the reference rested is.
    const std::string study =
        "scene = \"base.toml\"\nseeds = [1, 2, 3]\nsetting_seeds = [1, 2, 3]\n[reference]\n\"run.sleeping\" = false\n"
        "[[setting]]\nname = \"scattered\"\n[[setting]]\nname = \"biased\"\n\"run.dt_s\" = 3e-6\n";
    const std::string head =
        "case,status,fate,crater_class,wall_time_s,particle_steps,delta_x_over_dp,delta_y_over_dp,delta_z_over_dp,"
        "l_x_m,l_z_m,d_area_m,max_depth_m,volume_m3,rim_height_m,suggested_bed_diameter_m,map_cell_size_m,"
        "grain_diameter_m,end_reason,error\n";
    const auto row = [](int k, double wall, double lx, const char* end) {
        return "case-000" + std::to_string(k) + ",done,partial_burying,circle," + std::to_string(wall) +
               ",1e9,0.5,0.6,0," + std::to_string(lx) + ",0.040,0.040,0.010,1e-6,0.002,,6e-4,2.5e-3," + end + ",\n";
    };
    const std::string csv = head + row(1, 100, 0.040, "rest") + row(2, 100, 0.044, "rest") +
                            row(3, 100, 0.042, "time_cap") + row(4, 20, 0.046, "rest") + row(5, 20, 0.038, "rest") +
                            row(6, 20, 0.045, "rest") + row(7, 10, 0.045, "rest") + row(8, 10, 0.049, "time_cap") +
                            row(9, 10, 0.047, "rest");
    TempDir dir;
    const StudyPlan plan = load_study(study_file(dir, study), dir.file("out"));
    ASSERT_EQ(plan.cases.size(), 9u);
    const StudyResult r = evaluate_study(plan, read_summary_csv(dir.write("summary.csv", csv)));
    std::size_t lx = 0;
    while (study_metrics()[lx].column != "l_x_m") ++lx;
    ASSERT_EQ(r.settings.size(), 3u);
    // Each case against its seed's pair, as before.
    EXPECT_NEAR(r.cases[3].errors[lx].normalized, 1.5, 1e-9);
    EXPECT_NEAR(r.cases[4].errors[lx].normalized, 1.5, 1e-9);
    EXPECT_NEAR(r.cases[5].errors[lx].normalized, 0.75, 1e-9);
    // The setting by its mean.
    const StudySettingResult& scattered = r.settings[1];
    EXPECT_NEAR(scattered.errors[lx].value, 0.043, 1e-12);
    EXPECT_NEAR(scattered.errors[lx].reference, 0.042, 1e-12);
    EXPECT_NEAR(scattered.errors[lx].normalized, 0.25, 1e-9);
    EXPECT_NEAR(scattered.normalized_error, 0.25, 1e-9);
    EXPECT_TRUE(scattered.failures.empty()) << scattered.failures.front();
    EXPECT_TRUE(scattered.free);
    EXPECT_NEAR(scattered.speedup, 5.0, 1e-9);
    const StudySettingResult& biased = r.settings[2];
    EXPECT_NEAR(biased.errors[lx].normalized, 1.25, 1e-9);
    EXPECT_FALSE(biased.free);
    ASSERT_EQ(biased.failures.size(), 1u);
    EXPECT_NE(biased.failures[0].find("never came to rest"), std::string::npos) << biased.failures[0];
    EXPECT_NE(biased.failures[0].find("the reference on this seed: rest"), std::string::npos) << biased.failures[0];
    // The reference's own case at the time cap.
    ASSERT_EQ(r.cases[2].failures.size(), 1u);
    EXPECT_NE(r.cases[2].failures[0].find("never came to rest"), std::string::npos);
    EXPECT_TRUE(r.cases[0].failures.empty());
    EXPECT_NEAR(r.settings[0].normalized_error, 0.0, 1e-15);
    const std::string json = study_report(r).to_json();
    EXPECT_NE(json.find("mean_error_over_tolerance"), std::string::npos);
}

TEST(Study, ACaseAtTheHeldFarBedsBandFailsWithTheReasonNamed)
{
    // The summary above with a live_clearance_m column (after grain_diameter_m): the fast case
    // came within 4 mm of the live region's edge (the band is 5 d = 12.5 mm); the others are clear
    // (30 mm) or held nothing (empty).
    std::string csv;
    std::istringstream in(summary_csv());
    std::string line;
    int row = 0;
    while (std::getline(in, line)) {
        std::vector<std::string> f;
        std::string::size_type a = 0;
        for (std::string::size_type b; (b = line.find(',', a)) != std::string::npos; a = b + 1)
            f.push_back(line.substr(a, b - a));
        f.push_back(line.substr(a));
        const std::string v = row == 0 ? "live_clearance_m" : row == 4 ? "0.004" : row == 1 ? "" : "0.03";
        f.insert(f.begin() + 18, v);
        for (std::size_t k = 0; k < f.size(); ++k) csv += (k ? "," : "") + f[k];
        csv += "\n";
        ++row;
    }
    TempDir dir;
    const StudyPlan plan = load_study(study_file(dir), dir.file("out"));
    const StudyResult r = evaluate_study(plan, read_summary_csv(dir.write("summary.csv", csv)));
    ASSERT_EQ(r.cases.size(), 6u);
    ASSERT_EQ(r.cases[3].failures.size(), 1u);
    EXPECT_NE(r.cases[3].failures[0].find("held far bed"), std::string::npos) << r.cases[3].failures[0];
    EXPECT_FALSE(r.settings[1].free);
    for (const std::size_t k : {0u, 1u, 2u}) EXPECT_TRUE(r.cases[k].failures.empty()) << k;
}

TEST(Study, EveryShippedStudyLoads)
{
    const std::filesystem::path dir = std::string(CRATERSIM_TEST_DATA_DIR) + "/../../datasets/studies";
    int studies = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (e.path().extension() != ".toml" || name.ends_with("_base.toml")) continue;  // base scenes
        TempDir out;
        const StudyPlan plan = load_study(e.path().string(), out.file("o"));
        EXPECT_GE(plan.cases.size(), 4u) << name;
        ++studies;
    }
    EXPECT_GE(studies, 2);
}

TEST(Study, CommandRefusesABadStudyWithExitTwoAndWritesNothing)
{
    TempDir dir;
    const std::string bad = study_file(dir, "scene = \"base.toml\"\nseeds = [1]\n[reference]\n[vary]\nbogus = [1]\n");
    const auto r = run_cratersim({"study", "speed-accuracy", bad, "--out", dir.file("out")});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("study.toml:5"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.file("out")));
    const auto none = run_cratersim({"study", "speed-accuracy", dir.file("missing.toml")});
    EXPECT_EQ(none.exit_code, 2);
}

}  // namespace
}  // namespace cratersim::pipeline
