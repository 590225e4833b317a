// SPDX-License-Identifier: MIT
// A writer killed mid-way (SIGKILL, no chance to clean up) never leaves a file under the final
// name, and never damages the file that was already there.
#include <cerrno>
#include <csignal>
#include <thread>

#include <gtest/gtest.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/io/support.h"

namespace cratersim {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

/// Forks a child that writes `run` to `path` and stops inside the write, right after the first
/// dataset of /grains; kills it there with SIGKILL. Returns the child's temporary file name.
std::string write_and_kill(const std::string& path, const io::RunFile& run)
{
    int pipe_fds[2];
    if (::pipe(pipe_fds) != 0) throw std::runtime_error("pipe failed");
    const pid_t child = ::fork();
    if (child < 0) throw std::runtime_error("fork failed");
    if (child == 0) {
        ::close(pipe_fds[0]);
        io::WriteOptions options;
        options.progress = [fd = pipe_fds[1]](std::string_view object) {
            if (object != "/grains/position_m") return;
            const char mid_write = 'm';
            if (::write(fd, &mid_write, 1) != 1) ::_exit(3);
            for (;;) ::pause();  // wait for the parent's SIGKILL
        };
        try {
            io::write_run_file(path, run, options);
        } catch (...) {
            ::_exit(2);
        }
        ::_exit(1);  // the hook should have stopped us before the end
    }
    ::close(pipe_fds[1]);
    pollfd ready{pipe_fds[0], POLLIN, 0};
    char byte = 0;
    const bool reached = ::poll(&ready, 1, 20000) == 1 && ::read(pipe_fds[0], &byte, 1) == 1;
    ::close(pipe_fds[0]);
    ::kill(child, SIGKILL);
    int status = 0;
    while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {}
    EXPECT_TRUE(reached) << "the child never reached the middle of the write";
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child status " << status;
    return path + ".tmp-" + std::to_string(child);
}

io::RunFile large_run()
{
    io::RunFile run = test::sample_run();
    run.grains = test::sample_grains(100000, 0.5, 11);
    return run;
}

TEST(Crash, KilledWriterLeavesNoFinishedLookingFile)
{
    const TempDir dir;
    const std::string path = dir.file("run.h5");
    const std::string temp = write_and_kill(path, large_run());
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(io::xdmf_path(path)));
    EXPECT_TRUE(fs::exists(temp)) << "the write was not under way";
    fs::remove(temp);

    // A later write over the same path works.
    const io::RunFile run = test::sample_run();
    io::write_run_file(path, run);
    EXPECT_EQ(io::read_run_file(path).grains, run.grains);
}

TEST(Crash, KilledWriterLeavesThePreviousFileIntact)
{
    const TempDir dir;
    const std::string path = dir.file("run.h5");
    const io::RunFile before = test::sample_run();
    io::write_run_file(path, before);
    const std::string xmf_before = test::read_bytes(io::xdmf_path(path));

    fs::remove(write_and_kill(path, large_run()));
    const io::RunFile after = io::read_run_file(path);
    EXPECT_EQ(after.grains, before.grains);
    EXPECT_EQ(after.snapshots, before.snapshots);
    EXPECT_EQ(test::read_bytes(io::xdmf_path(path)), xmf_before);
}

}  // namespace
}  // namespace cratersim
