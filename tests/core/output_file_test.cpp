// SPDX-License-Identifier: MIT
// Output paths checked before work, links followed, modes kept, temporaries removed on signals
// and, when left by a dead process, on the next write.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/errors.h"
#include "core/output_file.h"
#include "tests/support/test_support.h"

namespace cratersim {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

std::string refusal(const std::string& path, const std::string& flag)
{
    try {
        check_output_file(path, flag);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

std::string slurp(const std::string& path)
{
    std::ifstream in(path);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(OutputFile, PathsAreCheckedBeforeAnyWork)
{
    TempDir dir;
    EXPECT_EQ(refusal(dir.file("new.png"), "--out"), "");
    EXPECT_EQ(refusal(dir.path(), "--out"), "--out " + dir.path() + ": is a folder; give a file name");
    EXPECT_EQ(refusal(dir.file("missing/x.png"), "--out"),
              "--out " + dir.file("missing/x.png") + ": folder " + dir.file("missing") + " does not exist");
    EXPECT_EQ(refusal("/dev/null", "--out"), "--out /dev/null: not a regular file (a device, pipe or socket)");
    const std::string ro = dir.write("ro.csv", "x");
    ::chmod(ro.c_str(), 0444);
    // Refused even to root (who may write anything): nobody is meant to write it.
    EXPECT_EQ(refusal(ro, "--out"),
              "--out " + ro + ": is read-only: not replaced (make it writable, or write elsewhere)");
    fs::create_symlink("loop2", dir.file("loop1"));
    fs::create_symlink("loop1", dir.file("loop2"));
    EXPECT_NE(refusal(dir.file("loop1"), "--out").find("symbolic link loop"), std::string::npos);
}

TEST(OutputFile, AtomicWriteFollowsLinksAndKeepsTheMode)
{
    TempDir dir;
    fs::create_directory(dir.file("data"));
    const std::string real = dir.write("data/table.csv", "old\n");
    ::chmod(real.c_str(), 0600);
    fs::create_symlink("data/table.csv", dir.file("link.csv"));
    write_text_atomically(dir.file("link.csv"), "new\n");
    EXPECT_TRUE(fs::is_symlink(dir.file("link.csv")));
    EXPECT_EQ(slurp(real), "new\n");
    struct stat st {};
    ASSERT_EQ(::stat(real.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
    EXPECT_EQ(fs::directory_iterator(dir.file("data"))->path().filename(), "table.csv");  // no temporary left
}

TEST(OutputFile, StaleTemporariesOfDeadProcessesAreRemoved)
{
    TempDir dir;
    const std::string final = dir.file("run.h5");
    // A process that has ended: its pid is free (reaped) for the moment of the test.
    const pid_t dead = ::fork();
    if (dead == 0) ::_exit(0);
    ::waitpid(dead, nullptr, 0);
    dir.write("run.h5.tmp-" + std::to_string(dead), "partial");
    dir.write("run.h5.tmp-" + std::to_string(dead) + ".png", "partial");
    dir.write("run.h5.tmp-" + std::to_string(::getppid()), "a live writer's");  // our parent is alive
    dir.write("run.h5.tmp-notapid", "not ours");
    const auto removed = remove_stale_temporaries(final);
    EXPECT_EQ(removed.size(), 2u);
    EXPECT_EQ(dir.entries(),
              (std::vector<std::string>{"run.h5.tmp-" + std::to_string(::getppid()), "run.h5.tmp-notapid"}));
}

TEST(OutputFile, TemporariesAreRemovedWhenTheProcessIsInterrupted)
{
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        TempDir dir;
        const pid_t child = ::fork();
        if (child == 0) {
            install_interrupt_cleanup();
            Temporary file(dir.file("a.h5.tmp-1"));
            std::ofstream(file.path()) << "partial";
            Temporary folder(dir.file("out.tmp-1"), true);
            fs::create_directory(folder.path());
            folder.add_file(folder.path() + "/elevation.tif");
            std::ofstream(folder.path() + "/elevation.tif") << "partial";
            std::raise(sig);
            ::_exit(0);  // not reached: the handler ends the process with the signal
        }
        int status = 0;
        ::waitpid(child, &status, 0);
        EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << sig;
        EXPECT_TRUE(dir.entries().empty()) << sig << ": " << (dir.entries().empty() ? "" : dir.entries().front());
    }
}

}  // namespace
}  // namespace cratersim
