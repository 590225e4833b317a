// SPDX-License-Identifier: MIT
// Scratch folders and child processes for tests (POSIX).
#include "tests/support/test_support.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace cratersim::testing {

namespace fs = std::filesystem;

TempDir::TempDir()
{
    std::random_device rd;
    for (int attempt = 0; attempt < 100; ++attempt) {
        const fs::path p =
            fs::temp_directory_path() / ("cratersim-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
        if (fs::create_directory(p)) {
            path_ = p.string();
            return;
        }
    }
    throw std::runtime_error("cannot create a temporary folder");
}

TempDir::~TempDir()
{
    std::error_code ec;
    fs::remove_all(path_, ec);
}

namespace {

/// What identifies this build of the test binary: "size mtime_ns" of /proc/self/exe ("" if unknown).
std::string executable_key()
{
    struct stat st {};
    if (::stat("/proc/self/exe", &st) != 0) return "";
    return std::to_string(st.st_size) + " " + std::to_string(st.st_mtim.tv_sec) + "." +
           std::to_string(st.st_mtim.tv_nsec) + "\n";
}

}  // namespace

std::vector<std::byte> cached_bytes(const std::string& name, const std::function<std::vector<std::byte>()>& compute)
{
    const std::string key = executable_key();
    const fs::path path = fs::path(CRATERSIM_TEST_CACHE_DIR) / name;
    // One process computes, the others (ctest -j) wait for it on a lock beside the file.
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    const int lock = key.empty() ? -1 : ::open((path.string() + ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock >= 0) ::flock(lock, LOCK_EX);
    struct Unlock {
        int fd;
        ~Unlock()
        {
            if (fd >= 0) ::close(fd);  // closing releases the lock
        }
    } unlock{lock};
    if (!key.empty()) {
        std::ifstream in(path, std::ios::binary);
        std::string head(key.size(), '\0');
        if (in && in.read(head.data(), static_cast<std::streamsize>(head.size())) && head == key) {
            const std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            std::vector<std::byte> out(rest.size());
            std::memcpy(out.data(), rest.data(), rest.size());
            if (!out.empty()) return out;
        }
    }
    std::vector<std::byte> bytes = compute();
    if (key.empty()) return bytes;
    const fs::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
    {
        std::ofstream out(tmp, std::ios::binary);
        out.write(key.data(), static_cast<std::streamsize>(key.size()));
        out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        if (!out) {
            out.close();
            fs::remove(tmp, ec);
            return bytes;
        }
    }
    fs::rename(tmp, path, ec);
    if (ec) fs::remove(tmp, ec);
    return bytes;
}

std::string TempDir::file(const std::string& name) const { return (fs::path(path_) / name).string(); }

std::string TempDir::write(const std::string& name, const std::string& text) const
{
    const std::string p = (fs::path(path_) / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
}

std::vector<std::string> TempDir::entries() const
{
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

namespace {
std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}
}  // namespace

CommandResult run_cratersim(const std::vector<std::string>& args, const std::string& cwd)
{
    TempDir io;
    const std::string out_path = io.path() + "/stdout";
    const std::string err_path = io.path() + "/stderr";
    std::vector<std::string> argv_s{CRATERSIM_BINARY};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);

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
        if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(127);
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    CommandResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = slurp(out_path);
    r.err = slurp(err_path);
    return r;
}

int spawn_cratersim(const std::vector<std::string>& args, const std::string& log)
{
    const pid_t pid = ::fork();
    if (pid == 0) {
        const std::string out = log + ".out", err = log + ".err";
        if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr)) _exit(127);
        std::vector<std::string> a{CRATERSIM_BINARY};
        a.insert(a.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& x : a) argv.push_back(x.data());
        argv.push_back(nullptr);
        ::execv(argv[0], argv.data());
        _exit(127);
    }
    return pid;
}

std::string read_file(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace cratersim::testing
