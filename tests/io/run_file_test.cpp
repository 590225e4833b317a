// SPDX-License-Identifier: MIT
// Run file round trips (bit for bit), layout seen through raw HDF5, write failures, the
// progress hook, the XDMF sidecar and the summary.
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "tests/io/support.h"

namespace cratersim {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

/// Metrics compared bit for bit, so that NaN equals itself and -0.0 differs from 0.0.
void expect_same_bits(const Metrics& a, const Metrics& b)
{
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].first, b[i].first);
        EXPECT_EQ(std::memcmp(&a[i].second, &b[i].second, sizeof(double)), 0) << a[i].first;
    }
}

void expect_same_run(const io::RunFile& a, const io::RunFile& b)
{
    EXPECT_TRUE(a.scene == b.scene);
    EXPECT_EQ(a.program_version, b.program_version);
    EXPECT_EQ(a.git_hash, b.git_hash);
    EXPECT_EQ(a.created_utc, b.created_utc);
    EXPECT_EQ(a.schema_version, b.schema_version);
    EXPECT_EQ(a.bed, b.bed);
    EXPECT_EQ(a.grains, b.grains);
    EXPECT_EQ(a.snapshots, b.snapshots);
    EXPECT_EQ(a.trajectory, b.trajectory);
    EXPECT_EQ(a.elevation, b.elevation);
    expect_same_bits(a.crater_metrics, b.crater_metrics);
    EXPECT_EQ(a.crater_class, b.crater_class);
    EXPECT_EQ(a.fate, b.fate);
    expect_same_bits(a.run_metrics, b.run_metrics);
    EXPECT_EQ(a.run_notes, b.run_notes);
}

TEST(RunFile, RoundTripsEveryPartBitForBit)
{
    const TempDir dir;
    const io::RunFile run = test::sample_run();
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, run);
    const io::RunFile back = io::read_run_file(path);
    expect_same_run(run, back);
    // The NaN no-data cells, negative zeros and subnormals survived as themselves.
    EXPECT_TRUE(std::isnan(back.elevation->elevation_m[0]));
    EXPECT_TRUE(std::signbit(back.elevation->elevation_m[13]));
    EXPECT_TRUE(std::signbit(back.grains->velocity_m_s(1, 0)));
    EXPECT_EQ(back.scene.output.path, "out/run \"quoted\" \\ name.h5");
    EXPECT_EQ(back.grains->material_names[1], "glass \"beads\" \\ fine");
}

TEST(RunFile, RoundTripsWithoutCompressionToo)
{
    const TempDir dir;
    const io::RunFile run = test::sample_run();
    io::write_run_file(dir.file("run.h5"), run, io::WriteOptions{0, {}});
    expect_same_run(run, io::read_run_file(dir.file("run.h5")));
    const auto storage = test::dataset_storage(dir.file("run.h5"), "/grains/position_m");
    EXPECT_FALSE(storage.deflate);
    EXPECT_TRUE(storage.checksum);
}

TEST(RunFile, AbsentOptionalsStayAbsent)
{
    const TempDir dir;
    io::RunFile run;
    run.scene = load_default_scene();
    run.created_utc = "2026-03-01T12:00:00Z";
    io::write_run_file(dir.file("bare.h5"), run);
    const io::RunFile back = io::read_run_file(dir.file("bare.h5"));
    expect_same_run(run, back);
    EXPECT_FALSE(back.bed || back.grains || back.trajectory || back.elevation || back.crater_class || back.fate);
    EXPECT_TRUE(back.snapshots.empty() && back.crater_metrics.empty() && back.run_notes.empty());
}

TEST(RunFile, EmptyFieldsRoundTrip)
{
    const TempDir dir;
    io::RunFile run;
    run.scene = load_default_scene();
    run.created_utc = "2026-03-01T12:00:00Z";
    run.grains = GrainField{};  // no grains, no material names
    run.trajectory = Trajectory{};  // no samples
    run.elevation = ElevationMap{};  // 0 x 0
    run.crater_class = Classification{};  // empty label, no features
    io::write_run_file(dir.file("empty.h5"), run);
    const io::RunFile back = io::read_run_file(dir.file("empty.h5"));
    expect_same_run(run, back);
    ASSERT_TRUE(back.grains);
    EXPECT_EQ(back.grains->size(), 0u);
}

TEST(RunFile, StampsCreationTimeAndProvenanceWhenNotGiven)
{
    const TempDir dir;
    io::RunFile run;
    run.scene = load_default_scene();
    io::write_run_file(dir.file("run.h5"), run);
    const io::RunFile back = io::read_run_file(dir.file("run.h5"));
    EXPECT_EQ(back.program_version, kVersion);
    EXPECT_EQ(back.git_hash, kGitHash);
    EXPECT_EQ(back.schema_version, io::kRunSchemaVersion);
    ASSERT_EQ(back.created_utc.size(), 20u) << back.created_utc;  // 2026-03-01T12:00:00Z
    EXPECT_EQ(back.created_utc[10], 'T');
    EXPECT_EQ(back.created_utc.back(), 'Z');
}

TEST(RunFile, SceneIsFlattenedIntoAttributesAndDatasetsAreCompressed)
{
    const TempDir dir;
    const io::RunFile run = test::sample_run();
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, run);
    EXPECT_EQ(test::read_double_attribute_raw(path, "/scene", "impact.alpha_deg"), run.scene.impact.alpha_deg);
    EXPECT_EQ(test::read_double_attribute_raw(path, "/scene", "materials.sand.density_kg_m3"),
              run.scene.materials.at("sand").density_kg_m3);
    EXPECT_EQ(test::read_double_attribute_raw(path, "/elevation", "cell_size_m"), 2.5e-3);
    EXPECT_EQ(test::read_double_attribute_raw(path, "/crater", "area_m2"), 5.9e-4);
    for (const char* dataset : {"/grains/position_m", "/grains/material_id", "/snapshots/000002/radius_m",
                                "/trajectory/position_m", "/elevation/elevation_m"}) {
        const auto storage = test::dataset_storage(path, dataset);
        EXPECT_TRUE(storage.chunked && storage.shuffle && storage.deflate && storage.checksum) << dataset;
    }
}

TEST(RunFile, OverwritesAnExistingFile)
{
    const TempDir dir;
    io::RunFile run = test::sample_run();
    io::write_run_file(dir.file("run.h5"), run);
    run.grains = test::sample_grains(9, 1.0, 7);
    io::write_run_file(dir.file("run.h5"), run);
    EXPECT_EQ(io::read_run_file(dir.file("run.h5")).grains, run.grains);
    EXPECT_EQ(dir.entries().size(), 2u);  // run.h5 and run.xmf, no temporaries
}

TEST(RunFile, ProgressHookSeesEveryDatasetInOrder)
{
    const TempDir dir;
    std::vector<std::string> seen;
    io::WriteOptions options;
    options.progress = [&](std::string_view object) { seen.emplace_back(object); };
    io::write_run_file(dir.file("run.h5"), test::sample_run(), options);
    ASSERT_FALSE(seen.empty());
    EXPECT_EQ(seen.front(), "/");
    EXPECT_EQ(seen.back(), "/run");
    for (const char* object :
         {"/scene", "/bed/position_m", "/grains/angular_velocity_rad_s", "/grains/material_id",
          "/snapshots/000001/radius_m", "/trajectory/time_s", "/elevation/elevation_m", "/crater", "/fate"})
        EXPECT_NE(std::find(seen.begin(), seen.end(), object), seen.end()) << object;
}

TEST(RunFile, ExceptionFromTheHookLeavesNothingBehind)
{
    const TempDir dir;
    io::WriteOptions options;
    options.progress = [](std::string_view object) {
        if (object == "/grains/velocity_m_s") throw std::runtime_error("cancelled");
    };
    EXPECT_THROW(io::write_run_file(dir.file("run.h5"), test::sample_run(), options), std::runtime_error);
    EXPECT_EQ(dir.entries().size(), 0u);
}

TEST(RunFile, InconsistentSizesAreRefusedWithoutWritingAnything)
{
    const TempDir dir;
    io::RunFile run = test::sample_run();
    run.grains->velocity_m_s.resize(3, 4);
    try {
        io::write_run_file(dir.file("run.h5"), run);
        FAIL() << "expected IoError";
    } catch (const IoError& e) {
        EXPECT_EQ(std::string(e.what()), dir.file("run.h5") + ": /grains: velocity_m_s has 4 columns for 50 grains");
    }
    run = test::sample_run();
    run.bed->material_id[3] = 2;
    EXPECT_THROW(io::write_run_file(dir.file("run.h5"), run), IoError);
    run = test::sample_run();
    run.elevation->elevation_m.pop_back();
    EXPECT_THROW(io::write_run_file(dir.file("run.h5"), run), IoError);
    EXPECT_EQ(dir.entries().size(), 0u);
}

/// Contacts of the sample run's 40-grain bed: 5 pairs and 2 wall contacts, 6 values each.
ContactField sample_contacts()
{
    ContactField c;
    c.width = 6;
    for (GrainIndex k = 0; k < 5; ++k) {
        c.pair_grains.push_back(3 * k + 1);
        c.pair_grains.push_back(39 - k);
        for (int q = 0; q < 6; ++q) c.pair_history.push_back(static_cast<float>(-1e-6 * (k + 1) + 3e-7 * q));
    }
    c.pair_history[7] = -0.0f;
    c.pair_history[8] = 1e-40f;  // subnormal
    c.wall_grains = {0, 17};
    c.wall_index = {0, 1};
    for (int q = 0; q < 12; ++q) c.wall_history.push_back(2.5e-7 * (q - 6));
    return c;
}

TEST(RunFile, BedContactsRoundTripBitForBitAndBadOnesAreRefused)
{
    const TempDir dir;
    io::RunFile run = test::sample_run();
    run.bed_contacts = sample_contacts();
    io::write_run_file(dir.file("bed.h5"), run);
    const io::RunFile back = io::read_run_file(dir.file("bed.h5"));
    ASSERT_TRUE(back.bed_contacts);
    EXPECT_TRUE(*back.bed_contacts == *run.bed_contacts);
    EXPECT_TRUE(std::signbit(back.bed_contacts->pair_history[7]));
    EXPECT_EQ(back.bed_contacts->pair_history[8], 1e-40f);
    // A run file without them reads without them.
    io::write_run_file(dir.file("run.h5"), test::sample_run());
    EXPECT_FALSE(io::read_run_file(dir.file("run.h5")).bed_contacts);
    // A grain beyond the bed, a pair of one grain, lengths that disagree: refused, nothing written.
    const TempDir bad;
    run.bed_contacts->pair_grains[3] = 40;
    try {
        io::write_run_file(bad.file("bed.h5"), run);
        FAIL() << "expected IoError";
    } catch (const IoError& e) {
        EXPECT_EQ(
            std::string(e.what()),
            bad.file("bed.h5") + ": /bed_contacts: contact 1 joins grains 4 and 40 of a bed of 40 (corrupt file)");
    }
    run.bed_contacts = sample_contacts();
    run.bed_contacts->pair_grains[1] = run.bed_contacts->pair_grains[0];
    EXPECT_THROW(io::write_run_file(bad.file("bed.h5"), run), IoError);
    run.bed_contacts = sample_contacts();
    run.bed_contacts->wall_history.pop_back();
    EXPECT_THROW(io::write_run_file(bad.file("bed.h5"), run), IoError);
    EXPECT_EQ(bad.entries().size(), 0u);
}

TEST(RunFile, DuplicateKeysAreRefused)
{
    const TempDir dir;
    io::RunFile run = test::sample_run();
    run.crater_metrics.emplace_back("area_m2", 1.0);
    try {
        io::write_run_file(dir.file("run.h5"), run);
        FAIL() << "expected IoError";
    } catch (const IoError& e) {
        // Ours up to the colon; HDF5's own words after it ("attribute already exists" in 1.10).
        const std::string message = e.what();
        EXPECT_EQ(message.rfind(dir.file("run.h5") + ": /crater: cannot create attribute area_m2: ", 0), 0u) << message;
        EXPECT_NE(message.find("exists"), std::string::npos) << message;
    }
    run = test::sample_run();
    run.run_notes.emplace_back("wall_time_s", "a note named like a metric");
    EXPECT_THROW(io::write_run_file(dir.file("run.h5"), run), IoError);
    EXPECT_EQ(dir.entries().size(), 0u);
}

TEST(RunFile, UnwritableFolderIsAnIoErrorNamingThePath)
{
    const TempDir dir;
    const std::string path = dir.file("no/such/folder/run.h5");
    try {
        io::write_run_file(path, test::sample_run());
        FAIL() << "expected IoError";
    } catch (const IoError& e) {
        const std::string message = e.what();
        EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
    EXPECT_THROW(io::write_run_file(dir.file("run.h5"), test::sample_run(), io::WriteOptions{10, {}}), IoError);
}

// XDMF sidecar ------------------------------------------------------------------------------------

/// Checks that every element is closed in order (enough of XML well-formedness to catch a
/// broken generator); returns the first problem, or "" when well formed.
std::string xml_problem(const std::string& xml)
{
    std::vector<std::string> open;
    for (std::size_t at = xml.find('<'); at != std::string::npos; at = xml.find('<', at + 1)) {
        const std::size_t end = xml.find('>', at);
        if (end == std::string::npos) return "unterminated tag";
        const std::string tag = xml.substr(at + 1, end - at - 1);
        if (tag.empty() || tag[0] == '?' || tag[0] == '!') continue;
        if (tag.back() == '/') continue;
        const std::string name = tag.substr(tag[0] == '/' ? 1 : 0, tag.find_first_of(" \t\n/", 1) - (tag[0] == '/'));
        if (tag[0] != '/') {
            open.push_back(name);
        } else {
            if (open.empty() || open.back() != name)
                return "</" + name + "> closes " + (open.empty() ? "nothing" : open.back());
            open.pop_back();
        }
    }
    return open.empty() ? "" : "<" + open.back() + "> not closed";
}

TEST(Xdmf, SidecarDescribesTheGrainFieldsByRelativeName)
{
    const TempDir dir;
    const io::RunFile run = test::sample_run();
    io::write_run_file(dir.file("crater run.h5"), run);
    ASSERT_EQ(io::xdmf_path(dir.file("crater run.h5")), dir.file("crater run.xmf"));
    const std::string xml = test::read_bytes(dir.file("crater run.xmf"));
    EXPECT_EQ(xml_problem(xml), "");
    EXPECT_EQ(xml.find(dir.path()), std::string::npos) << "absolute path in the sidecar";
    for (const char* dataset : {"position_m", "velocity_m_s", "angular_velocity_rad_s", "radius_m", "material_id"}) {
        EXPECT_NE(xml.find(std::string(">crater run.h5:/grains/") + dataset + "<"), std::string::npos) << dataset;
        EXPECT_NE(xml.find(std::string(">crater run.h5:/bed/") + dataset + "<"), std::string::npos) << dataset;
    }
    EXPECT_NE(xml.find("TopologyType=\"Polyvertex\" NumberOfElements=\"50\""), std::string::npos);
    EXPECT_NE(xml.find("Dimensions=\"50 3\""), std::string::npos);
    EXPECT_NE(xml.find("Dimensions=\"50\" NumberType=\"UChar\" Precision=\"1\""), std::string::npos);
    EXPECT_NE(xml.find("<Time Value=\"0.25\"/>"), std::string::npos);
    // Snapshots form a time series; the empty one is left out (readers refuse zero-sized items).
    EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
    EXPECT_NE(xml.find(":/snapshots/000000/position_m<"), std::string::npos);
    EXPECT_EQ(xml.find(":/snapshots/000001/"), std::string::npos);
    EXPECT_NE(xml.find(":/snapshots/000002/position_m<"), std::string::npos);
}

TEST(Xdmf, RunWithoutGrainsGivesAnEmptyButWellFormedDomain)
{
    const TempDir dir;
    io::RunFile run;
    run.scene = load_default_scene();
    io::write_run_file(dir.file("bare.h5"), run);
    const std::string xml = test::read_bytes(dir.file("bare.xmf"));
    EXPECT_EQ(xml_problem(xml), "");
    EXPECT_NE(xml.find("<Domain>"), std::string::npos);
    EXPECT_EQ(xml.find("<Grid"), std::string::npos);
}

TEST(Xdmf, PathReplacesTheExtension)
{
    EXPECT_EQ(io::xdmf_path("out/run.h5"), "out/run.xmf");
    EXPECT_EQ(io::xdmf_path("run"), "run.xmf");
    EXPECT_EQ(io::xdmf_path("a.b/run.hdf5"), "a.b/run.xmf");
}

// Summary -----------------------------------------------------------------------------------------

TEST(Summary, NamesCountsTimesAndClasses)
{
    const io::RunFile run = test::sample_run();
    const std::string json = io::summarize(run).to_json();
    for (const char* expected :
         {"\"schema\": \"cratersim-run\"", "\"alpha_deg\": 60", "\"bed\": {\n    \"count\": 40",
          "\"grains\": {\n    \"count\": 50", "\"time_s\": 0.25", "\"snapshots\": {\n    \"count\": 3",
          "\"samples\": 7", "\"end_time_s\": 0.06", "\"rows\": 4", "\"cols\": 5", "\"no_data_cells\": 2",
          "\"rim_height_m\": null", "\"label\": \"tadpole-like \\\"tail\\\" \\\\ left\"", "\"label\": \"penetration\"",
          "\"wall_time_s\": 12.5", "\"end_reason\": "})
        EXPECT_NE(json.find(expected), std::string::npos) << expected << "\nin\n" << json;
    const std::string text = io::summarize(run).to_text();
    EXPECT_NE(text.find("projectile_final_position_m: 0.045 0.058 6e-07"), std::string::npos) << text;
}

TEST(Summary, LeavesAbsentPartsOut)
{
    io::RunFile run;
    run.scene = load_default_scene();
    const std::string json = io::summarize(run).to_json();
    for (const char* absent : {"\"bed\"", "\"grains\"", "\"snapshots\"", "\"trajectory\"", "\"elevation\"",
                               "\"crater\"", "\"fate\"", "\"run\""})
        EXPECT_EQ(json.find(absent), std::string::npos) << absent;
}

TEST(RunFile, TextAndAttributesStayUnderChecksums)
{
    // Variable-length text lives in HDF5's global heap and many attributes in a fractal heap,
    // neither checksummed: a flipped byte there crashed HDF5 on reading (found by the fuzz suite).
    const TempDir dir;
    const std::string path = dir.file("run.h5");
    io::write_run_file(path, test::sample_run());
    for (const auto& [object, name] : {std::pair<std::string, std::string>{"/", "scene_toml"},
                                       {"/", "schema"},
                                       {"/grains", "material_names"},
                                       {"/crater/class", "label"}}) {
        const test::StringAndHeapStorage s = test::text_storage(path, object, name);
        EXPECT_FALSE(s.variable_length) << object << " " << name;
        EXPECT_EQ(s.attribute_heap_bytes, 0u) << object;
    }
    EXPECT_EQ(test::text_storage(path, "/", "scene_toml").attribute_heap_bytes, 0u);
    // /scene holds over a hundred attributes: still compact.
    const test::StringAndHeapStorage scene = test::text_storage(path, "/scene", "grains.material");
    EXPECT_FALSE(scene.variable_length);
    EXPECT_EQ(scene.attribute_heap_bytes, 0u);
}

}  // namespace
}  // namespace cratersim
