// SPDX-License-Identifier: MIT
// The hostile-input suite (ctest label `fuzz`): seeded mutations of scene files, run files,
// checkpoints, elevation maps and images, and absurd flags, each through the commands that read
// them. The rule every invocation is held to:
//   exit 0 with a sane result, or exit 2 with `cratersim: error:` lines that name the input;
//   never a signal, never a time-out, never exit 1 for bad input, never a changed input file,
//   never a stray output (nothing at all on exit 2), no raw library output on stderr.
// Reproducible: the seed is printed; CRATERSIM_FUZZ_SEED=N sets it, CRATERSIM_FUZZ_CASE=K runs
// only case K of each suite, CRATERSIM_FUZZ_SCALE=X multiplies the number of cases, and
// CRATERSIM_FUZZ_KEEP=DIR keeps the inputs of failing cases there.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <zlib.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "io/checkpoint.h"
#include "io/run_file.h"
#include "morphology/dem_io.h"
#include "morphology/synthetic.h"
#include "tests/io/support.h"
#include "tests/render/synthetic_bed.h"
#include "tests/support/test_support.h"

namespace cratersim::fuzz {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// Settings ----------------------------------------------------------------------------------------

std::uint64_t env_number(const char* name, std::uint64_t fallback)
{
    const char* v = std::getenv(name);
    return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

std::uint64_t base_seed() { return env_number("CRATERSIM_FUZZ_SEED", 20260318); }

int case_count(int n)
{
    const char* v = std::getenv("CRATERSIM_FUZZ_SCALE");
    const double scale = v && *v ? std::atof(v) : 1.0;
    return std::max(1, static_cast<int>(std::lround(n * scale)));
}

std::optional<int> only_case()
{
    const char* v = std::getenv("CRATERSIM_FUZZ_CASE");
    if (!v || !*v) return std::nullopt;
    return std::atoi(v);
}

constexpr int kMaxFailuresPerSuite = 6;
constexpr double kTimeoutS = 90.0;

// Random choices ------------------------------------------------------------------------------------

class Rng {
public:
    explicit Rng(std::uint64_t seed) : g_(seed) {}
    std::size_t below(std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(g_); }
    bool chance(double p) { return std::uniform_real_distribution<double>(0, 1)(g_) < p; }
    template <class T>
    const T& pick(const std::vector<T>& v)
    {
        return v[below(v.size())];
    }
    std::uint8_t byte() { return static_cast<std::uint8_t>(below(256)); }

private:
    std::mt19937_64 g_;
};

/// Seed of case `k` of suite `suite`: independent of the other cases, so one can be rerun alone.
std::uint64_t case_seed(const std::string& suite, int k)
{
    std::uint64_t h = base_seed() * 0x9E3779B97F4A7C15ull;
    for (char c : suite) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001B3ull;
    return h ^ (static_cast<std::uint64_t>(k) * 0xBF58476D1CE4E5B9ull);
}

// Files ---------------------------------------------------------------------------------------------

std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::string& bytes)
{
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

/// What a folder holds: relative path -> kind, size, content hash (links by their target).
using Snapshot = std::map<std::string, std::string>;

Snapshot snapshot(const std::string& root)
{
    Snapshot s;
    std::error_code ec;
    for (fs::recursive_directory_iterator it(root, fs::directory_options::none, ec), end; !ec && it != end;
         it.increment(ec)) {
        const std::string rel = it->path().lexically_relative(root).string();
        const fs::file_status st = it->symlink_status();
        if (fs::is_symlink(st)) {
            s[rel] = "link " + fs::read_symlink(it->path(), ec).string();
        } else if (fs::is_directory(st)) {
            s[rel] = "folder";
        } else if (fs::is_regular_file(st)) {
            struct stat meta {};
            ::lstat(it->path().c_str(), &meta);
            // Small files by content; large ones (the sparse 16 MiB scene) by size and time.
            std::string id = std::to_string(meta.st_mtim.tv_sec) + "." + std::to_string(meta.st_mtim.tv_nsec);
            if (meta.st_size < (1 << 20)) {
                const std::string bytes = slurp(it->path().string());
                id = std::to_string(
                    crc32(0, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
            }
            s[rel] =
                "file " + std::to_string(meta.st_size) + " " + id + " mode " + std::to_string(meta.st_mode & 07777);
        } else {
            s[rel] = "special";
        }
    }
    return s;
}

// Running the command -------------------------------------------------------------------------------

struct Outcome {
    int code = -1;
    int signal = 0;
    bool timed_out = false;
    std::string out, err;
    double seconds = 0.0;
};

Outcome run_cli(const std::vector<std::string>& args, const std::string& cwd, const std::string& io_dir)
{
    const std::string out_path = io_dir + "/stdout", err_path = io_dir + "/stderr";
    std::vector<std::string> argv_s{CRATERSIM_BINARY};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
        const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int in = ::open("/dev/null", O_RDONLY);
        if (out < 0 || err < 0 || in < 0) ::_exit(127);
        ::dup2(out, 1);
        ::dup2(err, 2);
        ::dup2(in, 0);
        ::setpgid(0, 0);
        if (::chdir(cwd.c_str()) != 0) ::_exit(127);
        ::setenv("OMP_WAIT_POLICY", "passive", 1);  // no re-execution: one process per case
        ::setenv("OMP_NUM_THREADS", "1", 1);
        ::setenv("CRATERSIM_BED_CACHE", (cwd + "/cache").c_str(), 1);
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    Outcome o;
    int status = 0;
    for (;;) {
        const pid_t done = ::waitpid(pid, &status, WNOHANG);
        if (done == pid) break;
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (s > kTimeoutS) {
            o.timed_out = true;
            ::kill(-pid, SIGKILL);
            ::waitpid(pid, &status, 0);
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(s < 1.0 ? 2 : 20));
    }
    o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (WIFEXITED(status)) o.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
    o.out = slurp(out_path);
    o.err = slurp(err_path);
    return o;
}

// The rule ------------------------------------------------------------------------------------------

struct Expect {
    /// An error line must name one of these (file names, flags, keys); empty: any error line.
    std::vector<std::string> names;
    /// Paths (relative to the scratch folder) that exit 0 may create or change.
    std::function<bool(const std::string&)> may_write = [](const std::string&) { return false; };
    /// On exit 0: "" when the result is sane, else what is wrong with it.
    std::function<std::string(const Outcome&)> sane = [](const Outcome&) { return std::string(); };
    /// Exit 0 is not acceptable (the input is known to be bad).
    bool must_refuse = false;
};

std::vector<std::string> lines_of(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) out.push_back(line);
    return out;
}

std::string judge(const Outcome& o, const Snapshot& before, const Snapshot& after, const Expect& e)
{
    if (o.timed_out) return "timed out after " + std::to_string(o.seconds) + " s";
    if (o.signal) return "killed by signal " + std::to_string(o.signal) + " (" + strsignal(o.signal) + ")";
    if (o.code != 0 && o.code != 2) return "exit code " + std::to_string(o.code) + " (only 0 or 2 are allowed)";
    if (o.code == 0 && e.must_refuse) return "exit 0 for an input that must be refused";
    // stderr: our lines only (no HDF5-DIAG, libpng, GDAL, OpenCV or assertion text).
    int errors = 0;
    for (const std::string& line : lines_of(o.err)) {
        if (line.rfind("cratersim: ", 0) != 0) return "stderr line not from cratersim: \"" + line.substr(0, 200) + "\"";
        if (line.rfind("cratersim: error: ", 0) == 0) {
            ++errors;
            if (line.find("internal error") != std::string::npos) return "an internal error: " + line;
            if (o.code == 2 && !e.names.empty() &&
                std::none_of(e.names.begin(), e.names.end(),
                             [&](const std::string& n) { return line.find(n) != std::string::npos; }))
                return "the error line names none of the inputs: \"" + line.substr(0, 300) + "\"";
        }
    }
    if (o.code == 2 && errors == 0) return "exit 2 without an error line";
    if (o.code == 0 && errors > 0) return "exit 0 with an error line";
    // Files: nothing changes on exit 2; on exit 0 only what the command writes.
    for (const auto& [path, what] : after) {
        const auto it = before.find(path);
        if (it != before.end() && it->second == what) continue;
        if (o.code == 2) return (it == before.end() ? "wrote " : "changed ") + path + " although it refused";
        if (!e.may_write(path)) return (it == before.end() ? "stray output " : "changed input ") + path;
    }
    for (const auto& [path, what] : before)
        if (!after.count(path) && (o.code == 2 || !e.may_write(path))) return "removed " + path;
    if (o.code == 0) {
        if (const std::string why = e.sane(o); !why.empty()) return "exit 0 but " + why;
    }
    return "";
}

/// One suite's bookkeeping: the seed line, the failures (with how to reproduce them).
class Suite {
public:
    explicit Suite(std::string name) : name_(std::move(name))
    {
        std::printf("[fuzz] suite %s: seed %llu (CRATERSIM_FUZZ_SEED=%llu CRATERSIM_FUZZ_CASE=K reruns case K)\n",
                    name_.c_str(), static_cast<unsigned long long>(base_seed()),
                    static_cast<unsigned long long>(base_seed()));
        std::fflush(stdout);
        ::testing::Test::RecordProperty("seed", std::to_string(base_seed()));
    }
    ~Suite()
    {
        std::printf("[fuzz] suite %s: %d invocations in %.1f s (longest %.2f s), %d exit 0, %d exit 2, %d failures\n",
                    name_.c_str(), runs_, seconds_, longest_, ok_, refused_, failures_);
    }
    bool stopped() const { return failures_ >= kMaxFailuresPerSuite; }

    /// Runs `args` in `scratch` (cwd) and checks the rule; `what` describes the case's input.
    Outcome check(int k, const std::string& what, const std::vector<std::string>& args, const std::string& scratch,
                  const Expect& e)
    {
        const Snapshot before = snapshot(scratch);
        TempDir io;
        const Outcome o = run_cli(args, scratch, io.path());
        const Snapshot after = snapshot(scratch);
        ++runs_;
        seconds_ += o.seconds;
        longest_ = std::max(longest_, o.seconds);
        (o.code == 0 ? ok_ : refused_) += (o.code == 0 || o.code == 2) ? 1 : 0;
        const std::string problem = judge(o, before, after, e);
        if (!problem.empty()) {
            ++failures_;
            std::string cmd = "cratersim";
            for (const auto& a : args) cmd += " '" + a + "'";
            std::string kept;
            if (const char* keep = std::getenv("CRATERSIM_FUZZ_KEEP"); keep && *keep) {
                const fs::path dst =
                    fs::path(keep) / (name_ + "-" + std::to_string(base_seed()) + "-" + std::to_string(k));
                std::error_code ec;
                fs::create_directories(dst, ec);
                // Regular files only (the specials are made again by add_specials).
                for (fs::recursive_directory_iterator it(scratch, ec), end; !ec && it != end; it.increment(ec))
                    if (it->is_regular_file(ec) && !it->is_symlink(ec) && it->file_size(ec) < (1u << 24)) {
                        const fs::path to = dst / it->path().lexically_relative(scratch);
                        fs::create_directories(to.parent_path(), ec);
                        fs::copy_file(it->path(), to, fs::copy_options::overwrite_existing, ec);
                    }
                kept = "\n  inputs kept in " + dst.string();
            }
            ADD_FAILURE() << "[fuzz] " << name_ << " case " << k << " (seed " << base_seed() << "): " << problem
                          << "\n  input: " << what << "\n  command (in " << scratch << "): " << cmd << "\n  exit "
                          << o.code << ", stderr: " << o.err.substr(0, 1500) << "\n  stdout: " << o.out.substr(0, 300)
                          << kept << "\n  rerun: CRATERSIM_FUZZ_SEED=" << base_seed() << " CRATERSIM_FUZZ_CASE=" << k;
        }
        return o;
    }

    /// Cases 0..n-1, or only CRATERSIM_FUZZ_CASE.
    template <class F>
    void each(int n, F&& body)
    {
        const int count = case_count(n);
        for (int k = 0; k < count && !stopped(); ++k) {
            if (only_case() && *only_case() != k) continue;
            Rng rng(case_seed(name_, k));
            body(k, rng);
        }
    }

private:
    std::string name_;
    int runs_ = 0, ok_ = 0, refused_ = 0, failures_ = 0;
    double seconds_ = 0.0, longest_ = 0.0;
};

// Checks of results -----------------------------------------------------------------------------------

std::string json_object(const Outcome& o)
{
    const std::string& s = o.out;
    const auto first = s.find_first_not_of(" \n");
    const auto last = s.find_last_not_of(" \n");
    if (first == std::string::npos || s[first] != '{' || s[last] != '}') return "stdout is not one JSON object";
    for (const char* bad : {": nan", ": inf", ": -inf", "NaN", "Infinity"})
        if (s.find(bad) != std::string::npos) return std::string("the JSON holds ") + bad;
    return "";
}

/// The analysis JSON: a known status; a found crater has a positive finite area and depth.
std::string analysis_sane(const Outcome& o)
{
    if (std::string why = json_object(o); !why.empty()) return why;
    const std::string& s = o.out;
    const bool found = s.find("\"status\": \"found\"") != std::string::npos;
    if (!found && s.find("\"status\": \"no_crater\"") == std::string::npos &&
        s.find("\"status\": \"no_data\"") == std::string::npos)
        return "no known status in the analysis";
    if (found) {
        const auto at = s.find("\"area_m2\": ");
        if (at == std::string::npos) return "a crater without area_m2";
        const double area = std::atof(s.c_str() + at + 11);
        if (!(area > 0.0) || !std::isfinite(area)) return "a crater of area " + std::to_string(area);
    }
    return "";
}

/// A PNG of the given size at `path`.
std::string png_of_size(const std::string& path, int w, int h)
{
    const std::string b = slurp(path);
    if (b.size() < 24 || b.compare(1, 3, "PNG") != 0) return path + " is not a PNG";
    const auto u32 = [&](std::size_t i) {
        return (std::uint32_t(std::uint8_t(b[i])) << 24) | (std::uint32_t(std::uint8_t(b[i + 1])) << 16) |
               (std::uint32_t(std::uint8_t(b[i + 2])) << 8) | std::uint8_t(b[i + 3]);
    };
    if (static_cast<int>(u32(16)) != w || static_cast<int>(u32(20)) != h)
        return path + " is " + std::to_string(u32(16)) + "x" + std::to_string(u32(20)) + ", asked " +
               std::to_string(w) + "x" + std::to_string(h);
    return "";
}

// Mutations of text and bytes ------------------------------------------------------------------------

const std::vector<std::string> kOddValues = {"nan",
                                             "inf",
                                             "-inf",
                                             "+nan",
                                             "1e308",
                                             "-1e308",
                                             "1e999",
                                             "0",
                                             "0.0",
                                             "-0.0",
                                             "1e-320",
                                             "-1",
                                             "-1e-9",
                                             "1e9",
                                             "1e30",
                                             "4294967296",
                                             "9223372036854775807",
                                             "-9223372036854775808",
                                             "0x7fffffff",
                                             "1_000",
                                             "\"text\"",
                                             "\"\"",
                                             "[1.0, 2.0]",
                                             "[]",
                                             "[\"a\", 1]",
                                             "{ a = 1 }",
                                             "true",
                                             "1979-05-27T07:32:00Z",
                                             "0.5",
                                             "2",
                                             "90.0000001",
                                             "1e-12"};

std::string mutate_scene_text(std::string t, Rng& rng, const std::string& self_name, std::string& what)
{
    std::vector<std::string> lines = lines_of(t);
    const int n = 1 + static_cast<int>(rng.below(3));
    for (int m = 0; m < n && !lines.empty(); ++m) {
        const std::size_t i = rng.below(lines.size());
        switch (rng.below(9)) {
            case 0:
            case 1:
            case 2: {  // a value replaced
                const auto eq = lines[i].find(" = ");
                if (eq == std::string::npos) break;
                const std::string v = rng.pick(kOddValues);
                what += " | line " + std::to_string(i + 1) + " value -> " + v;
                lines[i] = lines[i].substr(0, eq + 3) + v;
                break;
            }
            case 3:
                what += " | line " + std::to_string(i + 1) + " deleted";
                lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(i));
                break;
            case 4:
                what += " | line " + std::to_string(i + 1) + " doubled";
                lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(i), lines[i]);
                break;
            case 5: {
                const std::vector<std::string> extra = {"frcition = 0.5",
                                                        "[unknown_section]",
                                                        "[bed.extra]\nx = 1",
                                                        "[materials.new]",
                                                        "= 1",
                                                        "[[bed]]",
                                                        "key with spaces = 1",
                                                        "\"quoted.key\" = 2",
                                                        "[impact.spin]\naxis = \"sideways\""};
                const std::string e = rng.pick(extra);
                what += " | inserted \"" + e + "\"";
                lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(i), e);
                break;
            }
            case 6: {
                const std::vector<std::string> incs = {"\"./" + self_name + "\"",
                                                       "\"" + self_name + "\"",
                                                       "\"/dev/zero\"",
                                                       "\"/tmp\"",
                                                       "\".\"",
                                                       "\"missing.toml\"",
                                                       "\"loop.toml\"",
                                                       "\"other.toml\"",
                                                       "\"big.toml\"",
                                                       "\"fifo.toml\"",
                                                       "\"defaults/paper.toml\"",
                                                       "\"scenes/default.toml\"",
                                                       "42",
                                                       "[\"other.toml\", 1]",
                                                       "[\"./other.toml\", \"other.toml\"]",
                                                       "\"../" + self_name + "\"",
                                                       "\"\""};
                const std::string inc = rng.pick(incs);
                what += " | include = " + inc;
                lines.insert(lines.begin(), "include = " + inc);
                break;
            }
            case 7: {
                std::string& l = lines[i];
                if (l.empty()) break;
                const std::size_t at = rng.below(l.size());
                const char c = rng.chance(0.5) ? static_cast<char>(32 + rng.below(95)) : static_cast<char>(rng.byte());
                what += " | line " + std::to_string(i + 1) + " byte " + std::to_string(at) + " -> " +
                        std::to_string(int(std::uint8_t(c)));
                l[at] = c;
                break;
            }
            default: {
                std::string joined;
                for (const auto& l : lines) joined += l + "\n";
                const std::size_t cut = rng.below(joined.size() + 1);
                what += " | truncated at " + std::to_string(cut);
                joined.resize(cut);
                lines = lines_of(joined);
                break;
            }
        }
    }
    std::string out;
    for (const auto& l : lines) out += l + "\n";
    return out;
}

void flip_bytes(std::string& b, Rng& rng, int n, std::size_t region, std::string& what)
{
    if (b.empty()) return;
    for (int i = 0; i < n; ++i) {
        const std::size_t at = rng.below(std::min(region, b.size()));
        b[at] = static_cast<char>(rng.byte());
        what += " " + std::to_string(at);
    }
}

/// Byte-level damage: truncation, flips anywhere or in the header, a patterned window.
std::string damage_bytes(std::string b, Rng& rng, std::string& what)
{
    switch (rng.below(5)) {
        case 0: {
            const std::size_t cut = rng.below(b.size());
            what += "truncated to " + std::to_string(cut) + " of " + std::to_string(b.size()) + " bytes";
            b.resize(cut);
            break;
        }
        case 1:
            what += "flipped bytes at";
            flip_bytes(b, rng, 1 + static_cast<int>(rng.below(8)), b.size(), what);
            break;
        case 2:
            what += "flipped header bytes at";
            flip_bytes(b, rng, 1 + static_cast<int>(rng.below(4)), 4096, what);
            break;
        case 3: {
            const std::vector<std::string> patterns = {std::string(8, '\xff'), std::string(8, '\0'),
                                                       std::string("\x00\x00\x00\x00\x00\x00\xf8\x7f", 8),  // NaN
                                                       std::string("\x00\x00\x00\x00\x00\x00\xf0\x7f", 8)};  // inf
            const std::size_t at = b.size() > 8 ? rng.below(b.size() - 8) : 0;
            what += "8-byte pattern at " + std::to_string(at);
            b.replace(at, std::min<std::size_t>(8, b.size() - at),
                      rng.pick(patterns).substr(0, std::min<std::size_t>(8, b.size() - at)));
            break;
        }
        default: {
            const std::size_t at = rng.below(b.size()), len = 1 + rng.below(64);
            what += "erased " + std::to_string(len) + " bytes at " + std::to_string(at);
            b.erase(at, len);
            break;
        }
    }
    return b;
}

// Shared inputs --------------------------------------------------------------------------------------

/// Special files every suite can point at: a folder, a link loop, a FIFO, /dev/zero, a huge sparse file.
void add_specials(const std::string& dir)
{
    std::error_code ec;
    fs::create_directory(dir + "/folder", ec);
    fs::create_symlink("loop2.toml", dir + "/loop.toml", ec);
    fs::create_symlink("loop.toml", dir + "/loop2.toml", ec);
    ::mkfifo((dir + "/fifo.toml").c_str(), 0600);
    fs::create_symlink("/dev/zero", dir + "/zero.h5", ec);
    spit(dir + "/big.toml", "");
    fs::resize_file(dir + "/big.toml", (16u << 20) + 1, ec);
}

/// A run file like a real one, small: bed, final grains with a crater, snapshots, trajectory,
/// elevation map, crater metrics and class, fate.
io::RunFile base_run()
{
    io::RunFile run;
    run.scene = load_default_scene();
    run.bed = testing::synthetic_bed(0.02, 1.25e-3, 3, 0.0, 0.0, 7);
    run.grains = testing::synthetic_bed(0.02, 1.25e-3, 3, 0.008, 0.004);
    run.snapshots = {*run.bed, *run.grains};
    run.snapshots[0].time_s = 0.01;
    run.snapshots[1].time_s = 0.2;
    run.trajectory = testing::straight_trajectory(12, {-0.015, -0.0125, 0.0}, {-0.002, -0.0035, 0.0}, 9e-3);
    ElevationMap e;
    e.rows = 6;
    e.cols = 8;
    e.cell_size_m = 1e-3;
    e.origin_x_m = -4e-3;
    e.origin_z_m = -3e-3;
    for (int i = 0; i < 48; ++i) e.elevation_m.push_back(-1e-4f * static_cast<float>(i % 5));
    run.elevation = e;
    run.crater_metrics = {{"area_m2", 1e-4}, {"d_eq_m", 0.01}};
    run.crater_class = Classification{"circle", 0.3, {{"aspect", 1.0}}};
    run.fate = Classification{"penetration", 0.5, {{"final_depth_m", 0.01}}};
    run.run_metrics = {{"wall_time_s", 1.0}};
    run.run_notes = {{"end_reason", "rest"}};
    return run;
}

// Scenes --------------------------------------------------------------------------------------------

TEST(Fuzz, SceneFiles)
{
    Suite suite("scenes");
    const std::string src = CRATERSIM_SOURCE_DIR;
    const std::vector<std::string> bases = {slurp(src + "/datasets/defaults/paper.toml"),
                                            slurp(src + "/datasets/scenes/default.toml"),
                                            slurp(src + "/datasets/scenes/paper/fig3c_tadpole.toml"),
                                            slurp(src + "/datasets/scenes/checks/magnus_wy_plus900.toml")};
    suite.each(80, [&](int k, Rng& rng) {
        TempDir dir;
        add_specials(dir.path());
        std::string what = "scene " + std::to_string(k % bases.size());
        const std::string text = mutate_scene_text(bases[k % bases.size()], rng, "scene.toml", what);
        spit(dir.file("scene.toml"), text);
        // An include that includes the scene back, spelled differently.
        spit(dir.file("other.toml"), rng.chance(0.5) ? "include = \"./scene.toml\"\n" : "[impact]\nalpha_deg = 45.0\n");
        Expect e;
        e.names = {"scene.toml", "other.toml", "<datasets>", "loop.toml", "big.toml", "fifo.toml", "include"};
        e.sane = [](const Outcome& o) {
            return o.out.find(": valid") != std::string::npos || o.out.find("\"valid\": true") != std::string::npos
                       ? ""
                       : "no 'valid' in the output";
        };
        const bool json = rng.chance(0.5);
        std::vector<std::string> args{"check", "scene.toml"};
        if (json) args.push_back("--json");
        const Outcome o = suite.check(k, what + "\n  text:\n" + text.substr(0, 2000), args, dir.path(), e);
        if (o.code != 2 || k % 3 != 0) return;
        // What check refuses, bed and run refuse too, before writing anything.
        Expect refuse = e;
        refuse.must_refuse = true;
        if (k % 2 == 0) suite.check(k, what, {"bed", "scene.toml", "--cache-dir", "cache"}, dir.path(), refuse);
        else
            suite.check(k, what, {"run", "scene.toml", "--out", "r.h5", "--cache-dir", "cache", "--no-render"},
                        dir.path(), refuse);
    });
}

// Run files -----------------------------------------------------------------------------------------

/// HDF5-level edits of a valid run file (as other tools or accidents make them).
void edit_run_file(const std::string& path, Rng& rng, std::string& what)
{
    const std::vector<std::pair<std::string, std::uint64_t>> datasets = {
        {"/grains/radius_m", 1},         {"/grains/position_m", 3},
        {"/grains/velocity_m_s", 3},     {"/bed/radius_m", 1},
        {"/bed/position_m", 3},          {"/grains/angular_velocity_rad_s", 3},
        {"/grains/material_id", 1},      {"/snapshots/000001/position_m", 3},
        {"/trajectory/time_s", 1},       {"/trajectory/position_m", 3},
        {"/trajectory/velocity_m_s", 3}, {"/elevation/elevation_m", 1}};
    const std::vector<double> values = {
        std::nan(""), std::numeric_limits<double>::infinity(), -1.0, 0.0, 1e300, -1e-3, 1e7, 255.0};
    switch (rng.below(6)) {
        case 0:
        case 1: {
            const auto& [d, width] = rng.pick(datasets);
            const std::uint64_t index = rng.below(10) * width + rng.below(static_cast<std::size_t>(width));
            const double v = rng.pick(values);
            what += "set " + d + "[" + std::to_string(index) + "] = " + std::to_string(v);
            test::set_dataset_element(path, d, index, v);
            break;
        }
        case 2: {
            const std::vector<std::pair<std::string, std::string>> attrs = {
                {"/grains", "time_s"},          {"/elevation", "cell_size_m"}, {"/elevation", "origin_x_m"},
                {"/scene", "impact.alpha_deg"}, {"/scene", "bed.diameter_m"},  {"/crater/class", "margin"}};
            const auto& [obj, name] = rng.pick(attrs);
            const double v = rng.pick(values);
            what += "set " + obj + " attribute " + name + " = " + std::to_string(v);
            test::set_double_attribute(path, obj, name, v);
            break;
        }
        case 3: {
            const std::vector<std::string> objects = {"/grains/radius_m",
                                                      "/grains",
                                                      "/bed",
                                                      "/crater",
                                                      "/run",
                                                      "/scene",
                                                      "/trajectory/time_s",
                                                      "/snapshots/000000",
                                                      "/elevation/elevation_m",
                                                      "/crater/class/features",
                                                      "/fate"};
            const std::string obj = rng.pick(objects);
            what += "deleted " + obj;
            test::delete_object(path, obj);
            break;
        }
        case 4: {
            const std::vector<std::pair<std::string, std::string>> roots = {{"schema_version", "int"},
                                                                            {"schema", "string"},
                                                                            {"scene_toml", "string"},
                                                                            {"scene_toml_crc32", "int"},
                                                                            {"created_utc", "int"}};
            const auto& [name, kind] = rng.pick(roots);
            if (kind == "int" || rng.chance(0.3)) {
                const std::vector<std::int64_t> ints = {0, -5, 2, 1, 1ll << 40};
                const std::int64_t v = rng.pick(ints);
                what += "root " + name + " = " + std::to_string(v) + " (int)";
                test::set_root_int_attribute(path, name, v);
            } else {
                const std::vector<std::string> texts = {"", "garbage", "[impact]\nalpha_deg = 1e999\n", "cratersim-run",
                                                        to_toml(load_default_scene())};
                const std::string v = rng.pick(texts);
                what += "root " + name + " = \"" + v.substr(0, 30) + "\"";
                test::set_root_string_attribute(path, name, v);
            }
            break;
        }
        default: {
            const std::vector<std::string> ds = {"/grains/radius_m", "/trajectory/time_s", "/bed/radius_m"};
            const std::string d = rng.pick(ds);
            const std::uint64_t rows = rng.chance(0.5) ? 1'000'000'000'000ull : 1 + rng.below(5000);
            what += "replaced " + d + " by an unwritten dataset of " + std::to_string(rows);
            test::replace_with_unwritten_dataset(path, d, rows);
            break;
        }
    }
}

TEST(Fuzz, RunFiles)
{
    Suite suite("run-files");
    TempDir base_dir;
    const std::string base = base_dir.file("base.h5");
    io::write_run_file(base, base_run());
    const std::string bytes = slurp(base);
    suite.each(50, [&](int k, Rng& rng) {
        TempDir dir;
        add_specials(dir.path());
        std::string what;
        const std::string path = dir.file("run.h5");
        if (rng.chance(0.55)) {
            spit(path, damage_bytes(bytes, rng, what));
        } else {
            spit(path, bytes);
            try {
                edit_run_file(path, rng, what);
            } catch (const std::exception&) {
                return;  // an edit HDF5 itself refuses (e.g. NaN into integers): nothing to test
            }
        }
        const std::string damaged = slurp(path);
        const int commands = 2 + static_cast<int>(rng.below(2));
        for (int c = 0; c < commands && !suite.stopped(); ++c) {
            spit(path, damaged);  // each command on the damaged file itself
            fs::remove_all(dir.file("o"));
            for (const char* f : {"run.xmf", "v.png"}) fs::remove(dir.file(f));
            Expect e;
            e.names = {"run.h5"};
            std::vector<std::string> args;
            switch (rng.below(4)) {
                case 0:
                    args = {"info", "run.h5"};
                    if (rng.chance(0.5)) args.push_back("--json");
                    e.sane = [json = args.size() == 3](const Outcome& o) {
                        return json ? json_object(o) : std::string();
                    };
                    break;
                case 1: {
                    const std::vector<std::string> views = {"top", "oblique", "trajectory", "outline", "snapshots"};
                    const std::string view = rng.pick(views);
                    args = {"render", "run.h5", "--view", view, "--size", "48x40"};
                    if (view == "trajectory") args.insert(args.end(), {"--plane", rng.chance(0.5) ? "top" : "side"});
                    if (view != "snapshots") {
                        args.insert(args.end(), {"--out", "v.png"});
                        e.may_write = [](const std::string& p) { return p == "v.png"; };
                        e.sane = [&dir](const Outcome&) { return png_of_size(dir.file("v.png"), 48, 40); };
                    } else {
                        e.may_write = [](const std::string& p) { return p.rfind("run_snapshot_", 0) == 0; };
                    }
                    break;
                }
                case 2:
                    // analyze writes its results back into the file it read: allowed on exit 0, and the
                    // file must then read back.
                    args = {"analyze", "run.h5", "--json"};
                    e.may_write = [](const std::string& p) { return p == "run.h5" || p == "run.xmf"; };
                    e.sane = [&dir](const Outcome& o) {
                        if (std::string why = analysis_sane(o); !why.empty()) return why;
                        try {
                            io::read_run_file(dir.file("run.h5"));
                        } catch (const std::exception& ex) {
                            return std::string("the rewritten run file does not read back: ") + ex.what();
                        }
                        return std::string();
                    };
                    break;
                default:
                    args = {"analyze", "run.h5", "--out-dir", "o"};
                    e.may_write = [](const std::string& p) {
                        return p == "run.h5" || p == "run.xmf" || p.rfind("o", 0) == 0;
                    };
                    break;
            }
            suite.check(k, what, args, dir.path(), e);
        }
    });
    // The special files as run files.
    TempDir dir;
    add_specials(dir.path());
    for (const std::string& name :
         std::vector<std::string>{"folder", "loop.toml", "fifo.toml", "zero.h5", "big.toml", "none.h5"})
        for (const std::string& cmd : std::vector<std::string>{"info", "analyze", "render"}) {
            Expect e;
            e.names = {name};
            e.must_refuse = true;
            suite.check(-1, name, {cmd, name}, dir.path(), e);
        }
}

// Checkpoints ---------------------------------------------------------------------------------------

std::uint32_t checkpoint_crc(const std::string& b)
{
    return static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(b.data()), static_cast<uInt>(b.size())));
}

TEST(Fuzz, Checkpoints)
{
    Suite suite("checkpoints");
    const std::string scene_text =
        "[bed]\ndiameter_m = 0.06\nheight_m = 0.03\n[impact]\nalpha_deg = 60.0\nspeed_m_s = 1.0\n";
    TempDir base_dir;
    const std::string scene_path = base_dir.write("scene.toml", scene_text);
    Scene scene = load_scene(scene_path);
    io::Checkpoint c;
    c.program_version = "0.1.0";
    c.git_hash = "fuzz";
    c.threads = 1;
    c.wall_time_s = 1.0;
    for (int i = 0; i < 4000; ++i) c.payload.push_back(static_cast<std::byte>((i * 131) & 0xFF));
    suite.each(30, [&](int k, Rng& rng) {
        TempDir dir;
        spit(dir.file("scene.toml"), scene_text);
        std::string what;
        // The checkpoint of another scene (refused as such), or of this one, damaged.
        Scene other = scene;
        other.impact.alpha_deg = 45.0;
        c.scene_toml = to_toml(rng.chance(0.3) ? other : scene);
        io::write_checkpoint(dir.file("r.h5.checkpoint"), c);
        std::string b = slurp(dir.file("r.h5.checkpoint"));
        if (c.scene_toml == to_toml(scene) || rng.chance(0.5)) {
            b = damage_bytes(b, rng, what);
            // Damage with its CRC fixed: the structure itself must be checked.
            if (b.size() > 4 && rng.chance(0.4)) {
                const std::uint32_t crc = checkpoint_crc(b.substr(0, b.size() - 4));
                std::memcpy(b.data() + b.size() - 4, &crc, 4);
                what += ", CRC fixed";
            }
        } else {
            what += "checkpoint of another scene";
        }
        spit(dir.file("r.h5.checkpoint"), b);
        // A damage that leaves a valid checkpoint of this very scene would start the run: skip it.
        try {
            const io::Checkpoint back = io::read_checkpoint(dir.file("r.h5.checkpoint"));
            if (back.scene_toml == to_toml(scene)) return;
        } catch (const InputError&) {
        }
        Expect e;
        e.names = {"r.h5.checkpoint"};
        e.must_refuse = true;
        suite.check(k, what, {"run", "scene.toml", "--out", "r.h5", "--resume", "--cache-dir", "cache", "--no-render"},
                    dir.path(), e);
    });
}

// Elevation maps and images -------------------------------------------------------------------------

std::string png_chunk(const std::string& type, const std::string& data)
{
    std::string out;
    for (int s = 24; s >= 0; s -= 8) out += static_cast<char>((data.size() >> s) & 0xFF);
    const std::string body = type + data;
    out += body;
    const auto crc = static_cast<std::uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
    for (int s = 24; s >= 0; s -= 8) out += static_cast<char>((crc >> s) & 0xFF);
    return out;
}

/// Our PNG with its text chunk (right after IHDR) rewritten, CRC fixed.
std::string with_text(const std::string& png, const std::string& text)
{
    const std::size_t at = 33;
    const std::uint32_t len = (std::uint32_t(std::uint8_t(png[at])) << 24) |
                              (std::uint32_t(std::uint8_t(png[at + 1])) << 16) |
                              (std::uint32_t(std::uint8_t(png[at + 2])) << 8) | std::uint8_t(png[at + 3]);
    return png.substr(0, at) + png_chunk("tEXt", std::string("cratersim") + '\0' + text) + png.substr(at + 12 + len);
}

/// Our PNG with its IHDR size replaced, CRC fixed.
std::string with_size(const std::string& png, std::uint32_t w, std::uint32_t h)
{
    std::string ihdr = png.substr(16, 13);
    for (int i = 0; i < 4; ++i) ihdr[static_cast<std::size_t>(i)] = static_cast<char>((w >> (24 - 8 * i)) & 0xFF);
    for (int i = 0; i < 4; ++i) ihdr[static_cast<std::size_t>(4 + i)] = static_cast<char>((h >> (24 - 8 * i)) & 0xFF);
    return png.substr(0, 8) + png_chunk("IHDR", ihdr) + png.substr(33);
}

/// GDAL-level edits of a GeoTIFF: geotransform, no-data, scale, metadata.
void edit_tiff(const std::string& path, Rng& rng, std::string& what)
{
    GDALAllRegister();
    CPLPushErrorHandler(CPLQuietErrorHandler);
    GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_Update));
    if (!ds) {
        CPLPopErrorHandler();
        return;
    }
    const std::vector<double> odd = {
        std::nan(""), std::numeric_limits<double>::infinity(), 1e-300, -1e-3, 0.0, 1e300, 1e5, 3.0};
    double gt[6];
    ds->GetGeoTransform(gt);
    switch (rng.below(5)) {
        case 0: {
            const std::size_t i = rng.below(6);
            gt[i] = rng.pick(odd);
            what += "geotransform[" + std::to_string(i) + "] = " + std::to_string(gt[i]);
            ds->SetGeoTransform(gt);
            break;
        }
        case 1: {
            const double v = rng.pick(odd);
            what += "no-data = " + std::to_string(v);
            ds->GetRasterBand(1)->SetNoDataValue(v);
            break;
        }
        case 2: {
            const double s = rng.pick(odd), o = rng.pick(odd);
            what += "band scale " + std::to_string(s) + " offset " + std::to_string(o);
            ds->GetRasterBand(1)->SetScale(s);
            ds->GetRasterBand(1)->SetOffset(o);
            break;
        }
        case 3: {
            const std::vector<std::string> texts = {"nan", "inf", "abc", "1e999", "-0.001"};
            const std::string t = rng.pick(texts);
            what += "reference level metadata \"" + t + "\"";
            ds->SetMetadataItem("CRATERSIM_REFERENCE_LEVEL_M", t.c_str());
            break;
        }
        default: {
            const double v = rng.pick(odd);
            const int x = static_cast<int>(rng.below(static_cast<std::size_t>(ds->GetRasterXSize())));
            const int y = static_cast<int>(rng.below(static_cast<std::size_t>(ds->GetRasterYSize())));
            what += "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") = " + std::to_string(v);
            float f = static_cast<float>(v);
            if (ds->GetRasterBand(1)->RasterIO(GF_Write, x, y, 1, 1, &f, 1, 1, GDT_Float32, 0, 0) != CE_None)
                what += " (not written)";
            break;
        }
    }
    GDALClose(ds);
    CPLPopErrorHandler();
}

const std::vector<std::vector<std::string>> kDemFlags = {{"--pixel-size", "1e-3"},
                                                         {"--pixel-size", "nan"},
                                                         {"--pixel-size", "inf"},
                                                         {"--pixel-size", "1e-300"},
                                                         {"--pixel-size", "-1"},
                                                         {"--pixel-size", "0"},
                                                         {"--pixel-size", "1e300"},
                                                         {"--z-scale", "1e-5"},
                                                         {"--z-scale", "nan"},
                                                         {"--z-scale", "0"},
                                                         {"--z-offset", "0.01"},
                                                         {"--grain-diameter", "2.5e-3"},
                                                         {"--grain-diameter", "1e-300"},
                                                         {"--threshold", "1e-3"},
                                                         {"--threshold", "inf"},
                                                         {"--impact-x", "nan"},
                                                         {"--impact-x", "0.001"},
                                                         {"--impact-z", "1e12"},
                                                         {"--max-cells", "100"},
                                                         {"--max-cells", "1e10"},
                                                         {"--max-cells", "-1"},
                                                         {"--json"},
                                                         {"--out-dir", "o"},
                                                         {"--out-dir", "dem.tif"},
                                                         {"--out-dir", ""},
                                                         {"--out-dir", "folder/new/deeper"},
                                                         {"--bogus"}};

TEST(Fuzz, ElevationMapsAndImages)
{
    Suite suite("dems");
    morphology::SyntheticCrater crater;
    crater.length_m = 0.02;
    crater.shape.q = 0.7;
    const ElevationMap map = morphology::render_synthetic(crater);
    TempDir base_dir;
    morphology::write_geotiff(map, base_dir.file("m.tif"));
    morphology::write_png16(map, base_dir.file("m.png"));
    cv::Mat plain16(40, 50, CV_16U, cv::Scalar(3000)), grey8(40, 50, CV_8U, cv::Scalar(120)),
        rgb(40, 50, CV_8UC3, cv::Scalar(1, 2, 3));
    cv::circle(plain16, {25, 20}, 8, cv::Scalar(1000), cv::FILLED);
    cv::imwrite(base_dir.file("plain16.png"), plain16);
    cv::imwrite(base_dir.file("grey8.png"), grey8);
    cv::imwrite(base_dir.file("grey8.jpg"), grey8);
    cv::imwrite(base_dir.file("rgb.png"), rgb);
    const std::vector<std::string> bases = {"m.tif", "m.png", "plain16.png", "grey8.png", "grey8.jpg", "rgb.png"};
    suite.each(90, [&](int k, Rng& rng) {
        TempDir dir;
        add_specials(dir.path());
        const std::string base = bases[k % bases.size()];
        std::string what = base + ": ";
        const std::string ext = base.substr(base.find('.'));
        const std::string name = rng.chance(0.1) ? "dem.tif" : "dem" + ext;  // sometimes a PNG named .tif
        std::string b = slurp(base_dir.file(base));
        switch (rng.below(base == "m.png" ? 5 : 3)) {
            case 0: what += "intact"; break;
            case 1: b = damage_bytes(b, rng, what); break;
            case 2:
                if (base == "m.tif") {
                    spit(dir.file(name), b);
                    edit_tiff(dir.file(name), rng, what);
                    b = slurp(dir.file(name));
                } else {
                    b = damage_bytes(b, rng, what);
                }
                break;
            case 3: {
                const std::vector<std::string> texts = {
                    "scale_m=nan\noffset_m=0\ncell_size_m=1e-3\n",
                    "scale_m=1e-6\noffset_m=inf\ncell_size_m=1e-3\n",
                    "scale_m=1e-6\noffset_m=0\ncell_size_m=0\n",
                    "scale_m=1e-6\noffset_m=0\ncell_size_m=1e-300\n",
                    "scale_m=1e300\noffset_m=0\ncell_size_m=1e-3\n",
                    "scale_m=-1\noffset_m=0\ncell_size_m=1e-3\n",
                    "scale_m=1e-6\noffset_m=0\ncell_size_m=1e-3\norigin_x_m=nan\n",
                    "garbage",
                    "",
                    "scale_m=1e-6\noffset_m=0\ncell_size_m=1e-3\nreference_level_m=1e999\n"};
                const std::string t = rng.pick(texts);
                what += "text chunk \"" + t + "\"";
                b = with_text(b, t);
                break;
            }
            default: {
                const std::vector<std::uint32_t> sides = {0, 1, 20000, 65535, 0x7fffffff, 0xffffffff};
                const std::uint32_t w = rng.pick(sides), h = rng.pick(sides);
                what += "IHDR size " + std::to_string(w) + " x " + std::to_string(h);
                b = with_size(b, w, h);
                break;
            }
        }
        spit(dir.file(name), b);
        std::vector<std::string> args{
            "analyze", "--dem",
            rng.chance(0.05) ? rng.pick(std::vector<std::string>{"folder", "loop.toml", "fifo.toml", "zero.h5"})
                             : name};
        const int nflags = static_cast<int>(rng.below(4));
        for (int f = 0; f < nflags; ++f) {
            const auto& fl = rng.pick(kDemFlags);
            args.insert(args.end(), fl.begin(), fl.end());
        }
        if (base != "m.tif" && base != "m.png" && rng.chance(0.6)) args.insert(args.end(), {"--pixel-size", "1e-3"});
        if (base != "m.tif" && base != "m.png" && rng.chance(0.5)) args.insert(args.end(), {"--z-scale", "1e-5"});
        const bool json = std::find(args.begin(), args.end(), "--json") != args.end();
        Expect e;
        e.names = {"dem", "--", "folder", "loop.toml", "fifo.toml", "zero.h5", "analyze"};
        // The --out-dir folders given (created with their parents when missing) and what is in them.
        std::vector<std::string> dirs;
        for (std::size_t a = 0; a + 1 < args.size(); ++a)
            if (args[a] == "--out-dir" && !args[a + 1].empty()) dirs.push_back(args[a + 1]);
        e.may_write = [dirs](const std::string& p) {
            for (const auto& d : dirs)
                if (p == d || p.rfind(d + "/", 0) == 0 || (d + "/").rfind(p + "/", 0) == 0) return true;
            return false;
        };
        e.sane = [json](const Outcome& o) { return json ? analysis_sane(o) : std::string(); };
        suite.check(k, what, args, dir.path(), e);
    });
}

// Absurd flags --------------------------------------------------------------------------------------

TEST(Fuzz, AbsurdFlags)
{
    Suite suite("flags");
    TempDir base_dir;
    io::write_run_file(base_dir.file("run.h5"), base_run());
    const std::string run_bytes = slurp(base_dir.file("run.h5"));
    const std::string src = CRATERSIM_SOURCE_DIR;
    const std::string scene =
        "[bed]\ndiameter_m = 0.06\nheight_m = 0.03\n[impact]\nalpha_deg = 60.0\nspeed_m_s = 1.0\n";
    const std::vector<std::string> sizes = {"4294968320x1024",
                                            "1024x4294967296",
                                            "-16x16",
                                            "16x16",
                                            "15x16",
                                            "8193x8",
                                            "48x40",
                                            "0x0",
                                            "x",
                                            "64",
                                            "64x64x64",
                                            "1e3x64",
                                            "64 x 64",
                                            "0x40",
                                            "99999999999999999999x1",
                                            "64X48",
                                            ""};
    const std::vector<std::string> outs = {"v.png",     "folder",    "missing/v.png", "v.jpg",        "",      "ro.png",
                                           "/dev/null", "loop.toml", "V.PNG",         "folder/v.png", "run.h5"};
    suite.each(80, [&](int k, Rng& rng) {
        TempDir dir;
        add_specials(dir.path());
        spit(dir.file("run.h5"), run_bytes);
        spit(dir.file("scene.toml"), scene);
        spit(dir.file("ro.png"), "read-only");
        ::chmod(dir.file("ro.png").c_str(), 0444);
        std::vector<std::string> args;
        Expect e;
        std::string out;
        switch (rng.below(6)) {
            case 0:
            case 1: {
                args = {"render", "run.h5"};
                std::string size = "48x40";
                if (rng.chance(0.7)) args.insert(args.end(), {"--size", size = rng.pick(sizes)});
                if (rng.chance(0.7)) {
                    out = rng.pick(outs);
                    args.insert(args.end(), {"--out", out});
                }
                const std::vector<std::string> views = {"top",      "oblique", "trajectory", "outline", "snapshots",
                                                        "sideways", ""};
                if (rng.chance(0.6)) args.insert(args.end(), {"--view", rng.pick(views)});
                if (rng.chance(0.3)) args.insert(args.end(), {"--plane", rng.chance(0.5) ? "side" : "front"});
                if (rng.chance(0.2)) args.push_back("--json");
                // Default: 1024x1024 beside the run file; cheaper sizes only when none is asked.
                if (std::find(args.begin(), args.end(), "--size") == args.end())
                    args.insert(args.end(), {"--size", "48x40"});
                e.names = {"--size", "--out", "--view", "--plane", "run.h5", out.empty() ? "--out" : out};
                e.may_write = [out](const std::string& p) {
                    return (!out.empty() && (p == out || fs::path(p) == fs::path(out))) || p.rfind("run_", 0) == 0;
                };
                break;
            }
            case 2: {
                const std::vector<std::vector<std::string>> picks = {{"--variants", "0"},
                                                                     {"--variants", "-1"},
                                                                     {"--variants", "1e12"},
                                                                     {"--variants", "abc"},
                                                                     {"--variants", "99999999999"},
                                                                     {"--seed", "-1"},
                                                                     {"--seed", "1e30"},
                                                                     {"--seed", "x"},
                                                                     {"--out", "missing/t.csv"},
                                                                     {"--out", "folder"},
                                                                     {"--out", "ro.png"},
                                                                     {"--out", ""},
                                                                     {"--json"}};
                args = {"morphology-report"};
                for (int f = 0; f < 1 + static_cast<int>(rng.below(2)); ++f) {
                    const auto& p = rng.pick(picks);
                    args.insert(args.end(), p.begin(), p.end());
                }
                // A valid command runs the whole table (seconds): keep it cheap, and refused when possible.
                if (std::find(args.begin(), args.end(), "--variants") == args.end())
                    args.insert(args.end(), {"--variants", "0"});
                e.names = {"--variants", "--seed", "--out", "morphology-report"};
                break;
            }
            case 3: {
                const std::vector<std::vector<std::string>> picks = {{"--threads", "-5"},
                                                                     {"--threads", "1e9"},
                                                                     {"--threads", "abc"},
                                                                     {"--threads", "99999"},
                                                                     {"--checkpoint-every", "nan"},
                                                                     {"--checkpoint-every", "-1"},
                                                                     {"--checkpoint-every", "inf"},
                                                                     {"--out", "folder"},
                                                                     {"--out", "missing/r.h5"},
                                                                     {"--out", "ro.png"},
                                                                     {"--resume"},
                                                                     {"--out", "loop.toml"},
                                                                     {"--bogus"}};
                const bool bed = rng.chance(0.4);
                args = {bed ? "bed" : "run", rng.chance(0.8)
                                                 ? "scene.toml"
                                                 : rng.pick(std::vector<std::string>{"folder", "fifo.toml", "loop.toml",
                                                                                     "big.toml", "none.toml"})};
                // At least one bad flag (or a bad scene), so that nothing is simulated.
                const auto& p = rng.pick(picks);
                if (bed && (p[0] == "--out" || p[0] == "--resume" || p[0] == "--checkpoint-every"))
                    args.insert(args.end(), {"--threads", "-1"});
                else args.insert(args.end(), p.begin(), p.end());
                if (!bed && p[0] != "--out") args.insert(args.end(), {"--out", "r.h5"});
                args.insert(args.end(), {"--cache-dir", "cache"});
                if (!bed) args.push_back("--no-render");
                e.names = {"--threads", "--checkpoint-every", "--out",     "scene.toml", "folder",  "fifo.toml",
                           "loop.toml", "big.toml",           "none.toml", "r.h5",       "--bogus", "ro.png"};
                e.must_refuse = true;
                break;
            }
            case 4: {
                const std::vector<std::vector<std::string>> picks = {{"info"},
                                                                     {"info", "run.h5", "extra"},
                                                                     {"info", "--json"},
                                                                     {"check", "none.toml"},
                                                                     {"check", "scene.toml", "scene.toml"},
                                                                     {"check", "--bogus"},
                                                                     {"analyze"},
                                                                     {"analyze", "run.h5", "--dem", "run.h5"},
                                                                     {"analyze", "run.h5", "--pixel-size", "1e-3"},
                                                                     {"--frobnicate"},
                                                                     {"render"},
                                                                     {"render", "run.h5", "--size"},
                                                                     {"bench", "--grains", "abc"},
                                                                     {"bench", "--steps", "x"},
                                                                     {"info", ""},
                                                                     {"check", ""},
                                                                     {"analyze", "--dem", ""}};
                args = rng.pick(picks);
                e.names = {};  // usage errors: any one line
                e.must_refuse = true;
                break;
            }
            default: {
                args = {"analyze", "run.h5"};
                const std::vector<std::vector<std::string>> picks = {{"--impact-x", "nan"},
                                                                     {"--impact-z", "-inf"},
                                                                     {"--grain-diameter", "0"},
                                                                     {"--threshold", "1e-300"},
                                                                     {"--out-dir", "ro.png"},
                                                                     {"--out-dir", "folder/ro"},
                                                                     {"--out-dir", ""},
                                                                     {"--out-dir", "o"},
                                                                     {"--grain-diameter", "1e3"},
                                                                     {"--threshold", "5e-3"},
                                                                     {"--json"}};
                for (int f = 0; f < 1 + static_cast<int>(rng.below(2)); ++f) {
                    const auto& p = rng.pick(picks);
                    args.insert(args.end(), p.begin(), p.end());
                }
                e.names = {"--impact-x", "--impact-z", "--grain-diameter", "--threshold", "--out-dir", "run.h5"};
                e.may_write = [](const std::string& p) {
                    return p == "run.h5" || p == "run.xmf" || p == "o" || p.rfind("o/", 0) == 0 ||
                           p.rfind("folder/ro", 0) == 0;
                };
                break;
            }
        }
        std::string what;
        for (const auto& a : args) what += "'" + a + "' ";
        suite.check(k, what, args, dir.path(), e);
    });
}

}  // namespace
}  // namespace cratersim::fuzz
