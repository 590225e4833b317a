// SPDX-License-Identifier: MIT
// `cratersim analyze` (run files, --dem) and `cratersim morphology-report` end to end: JSON keys,
// output files, exit codes for bad input.
#include <sys/wait.h>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/run_file.h"
#include "morphology/analyze.h"
#include "morphology/dem_io.h"
#include "morphology/elevation.h"
#include "morphology/synthetic.h"
#include "tests/render/synthetic_bed.h"

namespace cratersim {
namespace {

namespace fs = std::filesystem;

struct CliResult {
    int code;
    std::string out;
};

CliResult run(const std::string& args)
{
    const std::string cmd = std::string(CRATERSIM_BINARY) + " " + args + " 2>/dev/null";
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
    std::string out;
    std::array<char, 4096> buf;
    while (pipe && std::fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
    const int status = pclose(pipe.release());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class AnalyzeCli : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = fs::temp_directory_path() /
               ("cratersim_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
        fs::create_directories(dir_);
        morphology::SyntheticCrater c;
        c.shape.q = 0.6;  // an ellipse
        c.base_level_m = -0.002;
        morphology::write_geotiff(morphology::render_synthetic(c), (dir_ / "dem.tif").string());
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

TEST_F(AnalyzeCli, JsonSummaryAndOutputs)
{
    const CliResult r = run("analyze --dem " + (dir_ / "dem.tif").string() +
                            " --grain-diameter 2.5e-3 --json --out-dir " + (dir_ / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (const char* key : {"\"shape_class\": \"ellipse\"", "\"area_m2\"", "\"perimeter_m\"", "\"d_eq_m\"", "\"l_x_m\"",
                            "\"l_z_m\"", "\"max_depth_m\"", "\"reference_level_m\": -0.00"})
        EXPECT_NE(r.out.find(key), std::string::npos) << key << "\n" << r.out;
    for (const char* f : {"elevation.tif", "elevation_16bit.png", "elevation_color.png", "analysis.json"})
        EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
    // The 16-bit PNG written there analyses to the same class.
    const CliResult png =
        run("analyze --dem " + (dir_ / "out" / "elevation_16bit.png").string() + " --grain-diameter 2.5e-3 --json");
    EXPECT_EQ(png.code, 0);
    EXPECT_NE(png.out.find("\"shape_class\": \"ellipse\""), std::string::npos);
}

TEST_F(AnalyzeCli, ARunFileGetsTheFateOfTheCurrentRules)
{
    // A run file as an earlier build wrote it: a projectile that sank to 0.05 D_p above the surface
    // (centre) while running 3.7 D_p from where it touched, and stopped, labelled partial burying by
    // the rule of that build (no climb); analyze re-derives the fate from the trajectory and the
    // run's end_reason: a retained ricochet.
    io::RunFile rf;
    rf.scene = load_default_scene();
    const double dp = rf.scene.projectile.diameter_m, r = 0.5 * dp;
    rf.grains = testing::synthetic_bed(0.03, 1.25e-3, 3, 0.012, 0.005);
    rf.trajectory = testing::straight_trajectory(60, {-0.3 * dp, -r - 0.002, 0.0}, {4.0 * dp, -0.05 * dp, 0.0}, 0.02);
    rf.fate = Classification{"partial_burying", 0.3, {}};
    rf.run_notes = {{"end_reason", "rest"}};
    const std::string path = (dir_ / "run.h5").string();
    io::write_run_file(path, rf);

    const CliResult a = run("analyze " + path + " --json");
    ASSERT_EQ(a.code, 0) << a.out;
    EXPECT_NE(a.out.find("\"fate\": \"retained_ricochet\""), std::string::npos) << a.out;
    const io::RunFile back = io::read_run_file(path);
    ASSERT_TRUE(back.fate.has_value());
    EXPECT_EQ(back.fate->label, "retained_ricochet");
    // The clearance: its bottom never rose above the surface (the first contact sample, just under it).
    EXPECT_NEAR(back.fate->margin, 2.0, 0.01);
    EXPECT_TRUE(back.crater_class.has_value());

    // Without a trajectory there is no fate to derive: the one stored stays.
    rf.trajectory.reset();
    io::write_run_file(path, rf);
    ASSERT_EQ(run("analyze " + path).code, 0);
    EXPECT_EQ(io::read_run_file(path).fate->label, "partial_burying");
}

TEST_F(AnalyzeCli, CenterAndRadiusMeasureOneCraterOfATile)
{
    // Two craters 60 mm apart on one map: each is measured alone by its centre and a window.
    morphology::SyntheticCrater a, b;
    a.length_m = b.length_m = 0.03;
    a.map_size_factor = b.map_size_factor = 5.0;  // 150 mm a side, both on the same grid
    a.centre_x_m = -0.03, b.centre_x_m = 0.03;
    b.shape.q = 0.6;  // the second an ellipse
    ElevationMap map = morphology::render_synthetic(a);
    const ElevationMap other = morphology::render_synthetic(b);
    for (std::size_t i = 0; i < map.elevation_m.size(); ++i) map.elevation_m[i] += other.elevation_m[i];
    morphology::write_geotiff(map, (dir_ / "tile.tif").string());
    const std::string dem = "analyze --dem " + (dir_ / "tile.tif").string() + " --grain-diameter 2.5e-3 --json";
    const CliResult left = run(dem + " --center -0.03,0 --radius 0.03");
    const CliResult right = run(dem + " --center 0.03,0 --radius 0.03");
    ASSERT_EQ(left.code, 0) << left.out;
    ASSERT_EQ(right.code, 0) << right.out;
    EXPECT_NE(left.out.find("\"shape_class\": \"circle\""), std::string::npos) << left.out;
    EXPECT_NE(right.out.find("\"shape_class\": \"ellipse\""), std::string::npos) << right.out;
    EXPECT_NE(left.out.find("\"pit_count\": 1"), std::string::npos) << left.out;
    // A window off the map: exit 2, nothing written; --center with --impact-x is refused too.
    EXPECT_EQ(run(dem + " --center 5,5 --radius 0.03 --out-dir " + (dir_ / "off").string()).code, 2);
    EXPECT_FALSE(fs::exists(dir_ / "off"));
    EXPECT_EQ(run(dem + " --center 0,0 --impact-x 0").code, 2);
    EXPECT_EQ(run(dem + " --radius -1").code, 2);
}

TEST_F(AnalyzeCli, CompareRanksTheSimulatedCraterItWasMadeFromFirst)
{
    // A small summary made of four known craters (their measured metrics, as a sweep writes them),
    // each with made-up impact conditions; the ellipse exported as GeoTIFF is the query.
    struct Known {
        const char* name;
        morphology::OutlineShape shape;
        double alpha;
    };
    std::vector<Known> known(4);
    known[0] = {"case-0001", {}, 90};
    known[1] = {"case-0002", {}, 30};
    known[1].shape.q = 0.6;
    known[2] = {"case-0003", {}, 45};
    known[2].shape.family = morphology::OutlineFamily::Drop, known[2].shape.q = 0.8;
    known[3] = {"case-0004", {}, 15};
    known[3].shape.family = morphology::OutlineFamily::Tadpole;
    std::string csv =
        "case,status,alpha_deg,froude,packing_fraction,spin_nu,crater_class,fate,ellipticity,feret_max_m,"
        "d_area_m,max_depth_m,rim_height_m,volume_m3,hu_1\n";
    for (const Known& k : known) {
        morphology::SyntheticCrater c;
        c.shape = k.shape;
        morphology::AnalysisOptions o;
        o.crater.grain_diameter_m = 2.5e-3;
        const morphology::CraterAnalysis a = morphology::analyze(morphology::render_synthetic(c), o);
        ASSERT_EQ(a.crater.status, morphology::CraterStatus::Found);
        const morphology::CraterMetrics& m = a.crater.metrics;
        char row[512];
        std::snprintf(row, sizeof row,
                      "%s,done,%g,2,0.559,0,%s,penetration,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", k.name,
                      k.alpha, a.classification().label.c_str(), m.ellipticity, m.feret_max_m, m.d_area_m,
                      m.max_depth_m, m.rim_height_m, m.volume_m3, m.hu_moments[0]);
        csv += row;
    }
    csv += "case-0005,failed,10,2,0.559,0,,,,,,,,,\n";  // not a candidate
    fs::create_directories(dir_ / "sweep");
    {
        std::FILE* f = std::fopen((dir_ / "sweep" / "summary.csv").c_str(), "w");
        std::fputs(csv.c_str(), f);
        std::fclose(f);
    }
    // The query: the ellipse at another size (twice as large: the descriptors are scale-free),
    // turned by 1 rad (and orientation-free).
    morphology::SyntheticCrater q;
    q.shape = known[1].shape;
    q.length_m = 0.12;
    q.depth_m = 0.024;
    q.rim_height_m = 0.004;
    q.rotation_rad = 1.0;
    q.grain_diameter_m = 5e-3;
    morphology::write_geotiff(morphology::render_synthetic(q), (dir_ / "query.tif").string());
    const std::string cmd = "compare " + (dir_ / "query.tif").string() + " --sweep " +
                            (dir_ / "sweep" / "summary.csv").string() + " --grain-diameter 5e-3 --top 2";
    const CliResult r = run(cmd + " --json --figure " + (dir_ / "match.png").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const std::size_t first = r.out.find("\"case\": ");
    ASSERT_NE(first, std::string::npos) << r.out;
    EXPECT_EQ(r.out.substr(first, 19), "\"case\": \"case-0002\"") << r.out;
    EXPECT_NE(r.out.find("\"candidates\": 4"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(dir_ / "match.png"));  // the run files are missing: their panels say so
    // Bad input: one line, exit 2, no figure.
    EXPECT_EQ(run(cmd + " --figure " + (dir_ / "m.jpg").string()).code, 2);
    EXPECT_EQ(run("compare " + (dir_ / "query.tif").string() + " --sweep " + (dir_ / "query.tif").string() +
                  " --figure " + (dir_ / "bad.png").string())
                  .code,
              2);
    EXPECT_FALSE(fs::exists(dir_ / "bad.png"));
    EXPECT_EQ(run(cmd + " --center 9,9 --radius 0.05 --figure " + (dir_ / "off.png").string()).code, 2);
    EXPECT_FALSE(fs::exists(dir_ / "off.png"));
}

TEST_F(AnalyzeCli, OutlineFromAGisFileHasItsPlanformAndClass)
{
    // An ellipse 60 m x 36 m in a GeoJSON whose CRS is a projected one in metres (EPSG:3857).
    std::string ring;
    for (int k = 0; k <= 360; ++k) {
        const double t = 2 * M_PI * (k % 360) / 360;
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s[%.6f, %.6f]", k ? ", " : "", 30 * std::cos(t), 18 * std::sin(t));
        ring += buf;
    }
    const std::string path = (dir_ / "outline.geojson").string();
    {
        std::FILE* f = std::fopen(path.c_str(), "w");
        std::fprintf(f,
                     "{\"type\": \"FeatureCollection\", \"crs\": {\"type\": \"name\", \"properties\": {\"name\": "
                     "\"urn:ogc:def:crs:EPSG::3857\"}}, \"features\": [{\"type\": \"Feature\", \"properties\": {}, "
                     "\"geometry\": {\"type\": \"Polygon\", \"coordinates\": [[%s]]}}]}",
                     ring.c_str());
        std::fclose(f);
    }
    const CliResult r = run("analyze --outline " + path + " --json");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("\"shape_class\": \"ellipse\""), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"l_x_m\": 60"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"kind\": \"vector\""), std::string::npos) << r.out;
    EXPECT_EQ(run("analyze --outline " + path + " --out-dir " + (dir_ / "o").string()).code, 2);
    EXPECT_EQ(run("analyze --outline " + path + " --dem " + path).code, 2);
    EXPECT_EQ(run("analyze --outline " + path + " --feature 7").code, 2);
}

/// The number after `"key": ` in a JSON text (the first such key), NaN when absent.
double json_number(const std::string& json, const std::string& key)
{
    const std::size_t at = json.find("\"" + key + "\": ");
    return at == std::string::npos ? std::nan("") : std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

TEST_F(AnalyzeCli, AGrainFieldMapOfUnknownGrainSizeIsMeasuredAtItsOwnGrainScale)
{
    // A grain field from "another code": a bowl 40 mm across in a bed of 2.5 mm spheres, a GeoTIFF
    // with no grain size. By default (auto) d is read from the caps and the crater measured as with
    // the true d; `none` is a terrain's roughness threshold (a tiny crater); a terrain stays one.
    morphology::DepositedBed b;
    b.bowl_diameter_m = 0.04;
    b.bowl_depth_m = 0.01;
    morphology::RasterOptions ro;
    ro.cell_size_m = 2.5e-3 / 4;
    morphology::write_geotiff(morphology::rasterize_top_surface(morphology::deposit_grains(b), ro),
                              (dir_ / "grains.tif").string());
    const std::string dem = "analyze --json --dem " + (dir_ / "grains.tif").string();
    const CliResult given = run(dem + " --grain-diameter 2.5e-3"), found = run(dem),
                    none = run(dem + " --grain-diameter none");
    ASSERT_EQ(given.code, 0) << given.out;
    ASSERT_EQ(found.code, 0) << found.out;
    EXPECT_NE(found.out.find("\"source\": \"estimated\""), std::string::npos) << found.out;
    EXPECT_NE(found.out.find("\"reference_surface\": \"level\""), std::string::npos) << found.out;
    EXPECT_NEAR(json_number(found.out, "diameter_m") / 2.5e-3, 1.0, 0.08) << found.out;
    EXPECT_NEAR(json_number(found.out, "area_m2") / json_number(given.out, "area_m2"), 1.0, 0.03);
    EXPECT_NE(none.out.find("\"source\": \"unknown\""), std::string::npos) << none.out;
    EXPECT_EQ(none.out.find("\"estimated_m\""), std::string::npos) << none.out;
    if (none.code == 0 && !std::isnan(json_number(none.out, "area_m2"))) {
        EXPECT_LT(json_number(none.out, "area_m2"), 0.8 * json_number(given.out, "area_m2"));
    }
    // The smooth synthetic crater of the fixture: not a grain field, its plane fitted as before.
    const CliResult terrain = run("analyze --json --dem " + (dir_ / "dem.tif").string());
    ASSERT_EQ(terrain.code, 0) << terrain.out;
    EXPECT_NE(terrain.out.find("\"source\": \"unknown\""), std::string::npos) << terrain.out;
    EXPECT_NE(terrain.out.find("\"grain_field\": false"), std::string::npos) << terrain.out;
    EXPECT_NE(terrain.out.find("\"reference_surface\": \"plane\""), std::string::npos) << terrain.out;
    // Anything else is bad input, named.
    for (const char* bad : {"big", "0", "-1", "autoo"}) EXPECT_EQ(run(dem + " --grain-diameter " + bad).code, 2) << bad;
}

TEST_F(AnalyzeCli, BadInputExitsTwo)
{
    EXPECT_EQ(run("analyze").code, 2);  // neither run file nor --dem
    EXPECT_EQ(run("analyze --dem /no/such/file.tif").code, 2);  // CLI11 ExistingFile
    EXPECT_EQ(run("analyze --dem " + (dir_ / "dem.tif").string() + " --pixel-size -1").code, 2);
    EXPECT_EQ(run("analyze run.h5").code, 2);  // run files: not in this build yet
}

TEST(MorphologyReportCli, WritesTheTable)
{
    const fs::path csv = fs::temp_directory_path() / "cratersim_stability_test.csv";
    const CliResult r = run("morphology-report --variants 1 --json --out " + csv.string());
    ASSERT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("\"fraction_unchanged\""), std::string::npos);
    EXPECT_TRUE(fs::exists(csv));
    fs::remove(csv);
}

}  // namespace
}  // namespace cratersim
