// SPDX-License-Identifier: MIT
// Checkpoint files: round trip, and one-line refusals of damaged, foreign and special files.
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "io/checkpoint.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

using testing::TempDir;

std::string refusal(const std::string& path)
{
    try {
        io::read_checkpoint(path);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

io::Checkpoint sample()
{
    io::Checkpoint c;
    c.program_version = "0.1.0";
    c.git_hash = "abc";
    c.scene_toml = "[impact]\nalpha_deg = 60.0\n";
    c.threads = 2;
    c.wall_time_s = 1.5;
    for (int i = 0; i < 1000; ++i) c.payload.push_back(static_cast<std::byte>(i * 7));
    return c;
}

TEST(Checkpoint, RoundTrip)
{
    TempDir dir;
    io::write_checkpoint(dir.file("run.h5.checkpoint"), sample());
    const io::Checkpoint back = io::read_checkpoint(dir.file("run.h5.checkpoint"));
    EXPECT_EQ(back.scene_toml, sample().scene_toml);
    EXPECT_EQ(back.payload, sample().payload);
    EXPECT_EQ(back.threads, 2);
}

TEST(Checkpoint, DamagedFilesAreRefused)
{
    TempDir dir;
    const std::string path = dir.file("c");
    io::write_checkpoint(path, sample());
    {
        std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(200);
        f.put('\x55');
    }
    EXPECT_EQ(refusal(path), path + ": checkpoint is corrupt (CRC-32 mismatch)");
    io::write_checkpoint(path, sample());
    std::filesystem::resize_file(path, 100);
    EXPECT_NE(refusal(path).find("checkpoint is truncated"), std::string::npos) << refusal(path);
    EXPECT_EQ(refusal(dir.write("text", "hello")), dir.file("text") + ": not a cratersim checkpoint");
}

TEST(Checkpoint, SpecialFilesAreRefusedUnread)
{
    TempDir dir;
    EXPECT_EQ(refusal(dir.file("none")), dir.file("none") + ": no such checkpoint (nothing to resume)");
    EXPECT_EQ(refusal(dir.path()), dir.path() + ": is a folder, not a checkpoint");
    EXPECT_EQ(refusal("/dev/zero"), "/dev/zero: not a regular file (a device, pipe or socket)");
    ASSERT_EQ(::mkfifo(dir.file("fifo").c_str(), 0600), 0);
    EXPECT_EQ(refusal(dir.file("fifo")), dir.file("fifo") + ": not a regular file (a device, pipe or socket)");
}

}  // namespace
}  // namespace cratersim
