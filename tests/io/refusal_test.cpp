// SPDX-License-Identifier: MIT
// read_run_file refuses damaged and foreign files with one clear line naming the file, and
// HDF5 prints nothing.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "tests/io/support.h"

namespace cratersim {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

/// The message of the InputError that reading `path` throws (fails the test if none or another).
std::string refusal(const std::string& path)
{
    ::testing::internal::CaptureStderr();
    ::testing::internal::CaptureStdout();
    std::string message;
    try {
        io::read_run_file(path);
        ADD_FAILURE() << path << " was read";
    } catch (const InputError& e) {
        message = e.what();
    }
    EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), "") << "HDF5 printed its error stack";
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    return message;
}

/// Writes the sample run to `name` in `dir` and returns its path.
std::string written(const TempDir& dir, const std::string& name = "run.h5")
{
    const std::string path = dir.file(name);
    io::write_run_file(path, test::sample_run());
    return path;
}

void overwrite(const std::string& path, std::streamoff offset, const std::string& bytes)
{
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(offset);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(Refusal, MissingFile)
{
    const TempDir dir;
    EXPECT_EQ(refusal(dir.file("absent.h5")), dir.file("absent.h5") + ": no such file");
}

TEST(Refusal, TextFile)
{
    const TempDir dir;
    std::ofstream(dir.file("scene.toml")) << "[impact]\nalpha_deg = 60.0\n";
    EXPECT_EQ(refusal(dir.file("scene.toml")),
              dir.file("scene.toml") + ": not an HDF5 file (no HDF5 signature; is it a run file?)");
}

TEST(Refusal, EmptyFileAndFolder)
{
    const TempDir dir;
    std::ofstream(dir.file("empty.h5")).close();
    EXPECT_EQ(refusal(dir.file("empty.h5")), dir.file("empty.h5") + ": empty file (0 bytes), not a run file");
    EXPECT_EQ(refusal(dir.path()), dir.path() + ": is a folder, not a run file");
}

TEST(Refusal, TruncatedFile)
{
    const TempDir dir;
    const std::string path = written(dir);
    fs::resize_file(path, fs::file_size(path) / 2);
    EXPECT_EQ(refusal(path),
              path + ": truncated file (shorter than its HDF5 header says: cut off while being written or copied?)");
}

TEST(Refusal, OverwrittenSignature)
{
    const TempDir dir;
    const std::string path = written(dir);
    overwrite(path, 0, "garbage!");
    EXPECT_EQ(refusal(path), path + ": not an HDF5 file (no HDF5 signature; is it a run file?)");
}

TEST(Refusal, CorruptedSuperblock)
{
    const TempDir dir;
    const std::string path = written(dir);
    // Keep the 8-byte signature, damage the superblock after it (version 2: checksummed).
    overwrite(path, 8, std::string(32, '\x5a'));
    const std::string message = refusal(path);
    EXPECT_EQ(message.rfind(path + ": corrupt HDF5 file: ", 0), 0u) << message;
}

TEST(Refusal, DamagedDataChunk)
{
    const TempDir dir;
    const std::string path = written(dir);
    const auto [offset, size] = test::first_chunk(path, "/grains/velocity_m_s");
    ASSERT_GT(size, 64u);
    // Flip bytes in the middle of the compressed chunk: the chunk checksum no longer matches.
    std::string bytes = test::read_bytes(path).substr(offset + size / 2, 16);
    for (char& c : bytes) c = static_cast<char>(~c);
    overwrite(path, static_cast<std::streamoff>(offset + size / 2), bytes);
    const std::string message = refusal(path);
    EXPECT_EQ(message.rfind(path + ": /grains/velocity_m_s: cannot read dataset: ", 0), 0u) << message;
}

TEST(Refusal, AnotherSchema)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::set_root_string_attribute(path, "schema", "someone-else");
    EXPECT_EQ(refusal(path),
              path + ": not a cratersim run file: its schema is \"someone-else\", expected \"cratersim-run\"");
}

TEST(Refusal, QuotedFileTextStaysOnOneLine)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::set_root_string_attribute(path, "schema", "line one\nline two\x01" + std::string(100, 'x'));
    EXPECT_EQ(refusal(path), path + ": not a cratersim run file: its schema is \"line one\\nline two\\x01" +
                                 std::string(42, 'x') + "...\", expected \"cratersim-run\"");
}

TEST(Refusal, HdfFileOfAnotherProgram)
{
    const TempDir dir;
    const std::string path = dir.file("other.h5");
    test::create_plain_hdf5(path);
    EXPECT_EQ(refusal(path), path + ": not a cratersim run file (no `schema` attribute)");
}

TEST(Refusal, NewerSchemaVersion)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::set_root_int_attribute(path, "schema_version", io::kRunSchemaVersion + 1);
    EXPECT_EQ(refusal(path),
              path + ": schema version 2 is newer than this cratersim reads (1): read it with a newer cratersim");
}

TEST(Refusal, MissingDataset)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::delete_object(path, "/grains/radius_m");
    EXPECT_EQ(refusal(path), path + ": /grains/radius_m: missing dataset");
}

TEST(Refusal, InvalidStoredSceneIsRevalidated)
{
    const TempDir dir;
    const std::string path = written(dir);
    std::string toml = to_toml(test::sample_run().scene);
    const std::string key = "alpha_deg = 60.0";
    toml.replace(toml.find(key), key.size(), "alpha_deg = 120.0");
    test::set_root_string_attribute(path, "scene_toml", toml);
    // Without its checksum (as files written before it existed), the text is revalidated.
    test::delete_attribute(path, "/", "scene_toml_crc32");
    const std::string message = refusal(path);
    EXPECT_EQ(message.rfind(path + ":/scene_toml:", 0), 0u) << message;
    EXPECT_NE(message.find("impact.alpha_deg = 120"), std::string::npos) << message;
}

TEST(Refusal, AlteredSceneTextFailsItsChecksum)
{
    const TempDir dir;
    const std::string path = written(dir);
    // A valid scene, one digit changed: revalidation alone cannot tell.
    std::string toml = to_toml(test::sample_run().scene);
    const std::string key = "alpha_deg = 60.0";
    toml.replace(toml.find(key), key.size(), "alpha_deg = 50.0");
    test::set_root_string_attribute(path, "scene_toml", toml);
    EXPECT_EQ(refusal(path), path + ": scene_toml does not match its checksum (corrupt file)");
}

TEST(Refusal, AlteredSceneAttributeFailsItsChecksum)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::set_double_attribute(path, "/scene", "impact.alpha_deg", 50.0);
    EXPECT_EQ(refusal(path), path + ": /scene: its attributes do not match their checksum (corrupt file)");
}

TEST(Refusal, FilesWithoutTheSceneChecksumsAreRead)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::delete_attribute(path, "/", "scene_toml_crc32");
    test::delete_attribute(path, "/", "scene_attributes_crc32");
    EXPECT_NO_THROW(io::read_run_file(path));
}

TEST(Refusal, GrainFieldsAreValidatedWhenRead)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::set_dataset_element(path, "/grains/radius_m", 3, -1e-3);
    EXPECT_EQ(refusal(path), path + ": /grains: grain 3 has radius_m = -0.001: allowed (0, 10] m (corrupt file)");

    const std::string nan = written(dir, "nan.h5");
    test::set_dataset_element(nan, "/bed/position_m", 5 * 3 + 1, std::nan(""));
    const std::string msg = refusal(nan);
    EXPECT_EQ(msg.rfind(nan + ": /bed: grain 5 has position_m = (", 0), 0u) << msg;
    EXPECT_NE(msg.find(", nan, "), std::string::npos) << msg;

    const std::string far = written(dir, "far.h5");
    test::set_dataset_element(far, "/snapshots/000002/position_m", 0, 1e300);
    EXPECT_NE(refusal(far).find("beyond +-1e6 m"), std::string::npos);

    const std::string spin = written(dir, "spin.h5");
    test::set_dataset_element(spin, "/grains/angular_velocity_rad_s", 2, std::numeric_limits<double>::infinity());
    EXPECT_NE(refusal(spin).find("grain 0 has angular_velocity_rad_s = ("), std::string::npos) << refusal(spin);
    EXPECT_NE(refusal(spin).find(", inf): not finite (corrupt file)"), std::string::npos) << refusal(spin);
}

TEST(Refusal, TrajectoriesAndMapsAreValidatedWhenRead)
{
    const TempDir dir;
    const std::string path = written(dir);
    test::set_dataset_element(path, "/trajectory/position_m", 4 * 3, std::nan(""));
    EXPECT_NE(refusal(path).find("/trajectory: sample 4 has position_m = (nan"), std::string::npos) << refusal(path);

    const std::string back = written(dir, "back.h5");
    test::set_dataset_element(back, "/trajectory/time_s", 3, 0.0);
    EXPECT_EQ(refusal(back),
              back + ": /trajectory: sample 3 has time_s = 0: times must be finite and increasing (corrupt file)");

    const std::string map = written(dir, "map.h5");
    test::set_dataset_element(map, "/elevation/elevation_m", 7, -std::numeric_limits<double>::infinity());
    EXPECT_NE(refusal(map).find("/elevation: cell 7 holds an infinite elevation"), std::string::npos);
    const std::string cell = written(dir, "cell.h5");
    test::set_double_attribute(cell, "/elevation", "cell_size_m", std::nan(""));
    EXPECT_NE(refusal(cell).find("/elevation: cell_size_m = nan"), std::string::npos) << refusal(cell);
}

TEST(Refusal, AShapeClaimingMoreThanItsStorageIsRefusedBeforeAllocating)
{
    const TempDir dir;
    const std::string path = written(dir);
    // 1e12 radii (8 TB) and no chunk behind them: the reader must not try to allocate them.
    test::replace_with_unwritten_dataset(path, "/grains/radius_m", 1'000'000'000'000ull);
    const std::string msg = refusal(path);
    EXPECT_EQ(msg.rfind(path + ": /grains/radius_m: its shape 1000000000000 claims 8000000000000 bytes", 0), 0u) << msg;
    // A few chunks missing: not read as fill values.
    const std::string few = written(dir, "few.h5");
    test::replace_with_unwritten_dataset(few, "/grains/radius_m", 50);
    EXPECT_EQ(refusal(few), few + ": /grains/radius_m: has 0 of its 1 chunks (truncated or corrupt file)");
}

}  // namespace
}  // namespace cratersim
