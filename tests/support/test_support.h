// SPDX-License-Identifier: MIT
// Helpers shared by the test suites: scratch folders and running the `cratersim` binary.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace cratersim::testing {

/// A fresh folder under the system temp dir, removed with everything in it on destruction.
class TempDir {
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::string& path() const { return path_; }
    /// `folder/name` (the file need not exist).
    std::string file(const std::string& name) const;
    /// Writes `text` to `name` inside the folder and returns the file's path.
    std::string write(const std::string& name, const std::string& text) const;
    /// Names of the entries in the folder, sorted.
    std::vector<std::string> entries() const;

private:
    std::string path_;
};

struct CommandResult {
    int exit_code = -1;
    std::string out;  ///< stdout
    std::string err;  ///< stderr
};

/// Runs the built `cratersim` binary with `args` (no shell), in `cwd` when given.
CommandResult run_cratersim(const std::vector<std::string>& args, const std::string& cwd = "");

/// Starts the built `cratersim` binary with `args` without waiting (for tests that signal it);
/// its stdout and stderr go to `log`.out and `log`.err. Returns the child's pid (waitpid it).
int spawn_cratersim(const std::vector<std::string>& args, const std::string& log);

/// Bytes that take long to compute (a settled bed), computed once per build of the test binary and
/// shared by its test processes (ctest runs every test in a process of its own): kept in the build
/// tree (CRATERSIM_TEST_CACHE_DIR/`name`), keyed by the running executable's size and modification
/// time, so that a relinked binary computes them afresh. One process computes while the others
/// wait on a lock beside the file (ctest -j starts several at once); the file is written to a
/// temporary name and renamed, so none reads half of it. Any failure to lock, read or write the
/// cache falls back to `compute()`, whose bytes are what the caller gets either way.
std::vector<std::byte> cached_bytes(const std::string& name, const std::function<std::vector<std::byte>()>& compute);

/// The whole contents of a file (empty when it cannot be read).
std::string read_file(const std::string& path);

/// The tiny scene of the `cratersim run` and run_impact tests: a 9 mm sphere at 60 deg and 1 m/s into
/// a 30 mm bed of ~460 grains, to a 40 ms time cap (long enough to be killed mid-way, short enough
/// for CI), written to run.h5.
inline constexpr const char* kTinyRunScene =
    "[bed]\ndiameter_m = 0.03\nheight_m = 0.012\nsettling_friction = 0.5\n"
    "[projectile]\ndiameter_m = 0.009\n"
    "[impact]\nalpha_deg = 60.0\nspeed_m_s = 1.0\n"
    "[run]\nend_time_s = 0.04\nthreads = 1\n"
    "[output]\npath = \"run.h5\"\n";

}  // namespace cratersim::testing
