// SPDX-License-Identifier: MIT
// Output paths, temporaries and their removal on signals (POSIX).
#include "core/output_file.h"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/errors.h"
#include "core/log.h"

namespace cratersim {

namespace fs = std::filesystem;

namespace {

// The registry the signal handler reads: fixed slots of fixed-size paths, so that the handler
// touches no allocator and no lock (async-signal-safe: only unlink, rmdir, signal, raise).
constexpr int kSlots = 64;
constexpr std::size_t kPathBytes = 4096;
struct Slot {
    std::atomic<bool> used{false};
    char path[kPathBytes] = {};
};
Slot g_slots[kSlots];

int register_path(const std::string& path)
{
    if (path.size() >= kPathBytes) return -1;
    for (int i = 0; i < kSlots; ++i) {
        bool expected = false;
        if (g_slots[i].used.load() || !g_slots[i].used.compare_exchange_strong(expected, true)) continue;
        std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
        return i;
    }
    return -1;  // full: this temporary is only removed by the normal path
}

void unregister_path(int slot)
{
    if (slot >= 0) g_slots[slot].used.store(false);
}

extern "C" void remove_temporaries_and_die(int sig)
{
    // Files first, then the (then empty) temporary folders they were in.
    for (Slot& s : g_slots)
        if (s.used.load()) ::unlink(s.path);
    for (Slot& s : g_slots)
        if (s.used.load()) ::rmdir(s.path);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

std::string errno_text(int e) { return std::strerror(e); }

}  // namespace

bool is_read_only(const std::string& path)
{
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return false;
    // No write bit for anyone (chmod a-w) is read-only even to root, who may write anything.
    return (st.st_mode & 0222) == 0 || ::access(path.c_str(), W_OK) != 0;
}

std::string resolve_links(const std::string& path)
{
    fs::path p(path);
    for (int hops = 0; hops < 40; ++hops) {
        std::error_code ec;
        if (!fs::is_symlink(fs::symlink_status(p, ec))) return p.string();
        const fs::path target = fs::read_symlink(p, ec);
        if (ec) return p.string();
        p = target.is_absolute() ? target : p.parent_path() / target;
    }
    throw InputError(path + ": a symbolic link loop (too many levels of symbolic links)");
}

void check_output_file(const std::string& path, const std::string& flag)
{
    const std::string name = flag.empty() ? path : flag + " " + path;
    if (path.empty()) throw InputError(flag + ": empty file name");
    std::string target;
    try {
        target = resolve_links(path);
    } catch (const InputError&) {
        throw InputError(name + ": a symbolic link loop (too many levels of symbolic links)");
    }
    struct stat st {};
    if (::stat(target.c_str(), &st) == 0) {
        if (S_ISDIR(st.st_mode)) throw InputError(name + ": is a folder; give a file name");
        if (!S_ISREG(st.st_mode)) throw InputError(name + ": not a regular file (a device, pipe or socket)");
        if (is_read_only(target))
            throw InputError(name + ": is read-only: not replaced (make it writable, or write elsewhere)");
    } else if (errno != ENOENT) {
        throw InputError(name + ": " + errno_text(errno));
    }
    const fs::path folder_path = fs::path(target).parent_path();
    const std::string folder = folder_path.empty() ? "." : folder_path.string();
    if (::stat(folder.c_str(), &st) != 0) throw InputError(name + ": folder " + folder + " does not exist");
    if (!S_ISDIR(st.st_mode)) throw InputError(name + ": " + folder + " is not a folder");
    if (::access(folder.c_str(), W_OK | X_OK) != 0) throw InputError(name + ": folder " + folder + " is not writable");
}

std::string temporary_path(const std::string& final_path) { return final_path + ".tmp-" + std::to_string(::getpid()); }

std::vector<std::string> remove_stale_temporaries(const std::string& final_path)
{
    std::vector<std::string> removed;
    const fs::path final(final_path);
    const fs::path folder = final.parent_path().empty() ? fs::path(".") : final.parent_path();
    const std::string prefix = final.filename().string() + ".tmp-";
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.rfind(prefix, 0) != 0) continue;
        std::size_t digits = prefix.size();
        while (digits < name.size() && name[digits] >= '0' && name[digits] <= '9') ++digits;
        if (digits == prefix.size() || digits - prefix.size() > 9) continue;
        const std::string rest = name.substr(digits);
        if (!rest.empty() && rest.front() != '.') continue;  // FINAL.tmp-PID or FINAL.tmp-PID.png
        const auto pid = static_cast<pid_t>(std::stol(name.substr(prefix.size(), digits - prefix.size())));
        if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
        std::error_code rm;
        fs::remove_all(it->path(), rm);
        if (!rm) {
            removed.push_back(it->path().string());
            log_info("removed " + it->path().string() + ", a temporary left by process " + std::to_string(pid) +
                     " (no longer running)");
        }
    }
    return removed;
}

void install_interrupt_cleanup()
{
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction sa {};
        sa.sa_handler = remove_temporaries_and_die;
        sigemptyset(&sa.sa_mask);
        sa.sa_flags = 0;
        struct sigaction old {};
        // A signal the parent made us ignore (nohup) stays ignored.
        if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        ::sigaction(sig, &sa, nullptr);
    }
}

Temporary::Temporary(std::string path, bool folder)
    : path_(std::move(path)), folder_(folder), slot_(register_path(path_))
{
}

Temporary::~Temporary()
{
    if (!released_) {
        std::error_code ec;
        if (folder_) fs::remove_all(path_, ec);
        else fs::remove(path_, ec);
    }
    release_slots();
}

void Temporary::add_file(const std::string& path) { file_slots_.push_back(register_path(path)); }

void Temporary::release()
{
    released_ = true;
    release_slots();
}

void Temporary::release_slots()
{
    for (int s : file_slots_) unregister_path(s);
    file_slots_.clear();
    unregister_path(slot_);
    slot_ = -1;
}

void copy_mode(const std::string& existing, const std::string& fresh)
{
    struct stat st {};
    if (::stat(existing.c_str(), &st) != 0) return;
    ::chmod(fresh.c_str(), st.st_mode & 07777);
    if (::chown(fresh.c_str(), static_cast<uid_t>(-1), st.st_gid) != 0) {
        // Not a member of that group: the file keeps ours.
    }
}

void write_text_atomically(const std::string& path, const std::string& text)
{
    const std::string target = resolve_links(path);
    std::error_code ec;
    if (fs::is_directory(target, ec)) throw IoError("cannot write " + path + ": is a folder");
    remove_stale_temporaries(target);
    Temporary tmp(temporary_path(target));
    {
        std::ofstream out(tmp.path(), std::ios::binary | std::ios::trunc);
        out << text;
        out.close();
        if (!out) throw IoError("cannot write " + path + ": " + errno_text(errno));
    }
    copy_mode(target, tmp.path());
    if (std::rename(tmp.path().c_str(), target.c_str()) != 0)
        throw IoError("cannot write " + path + ": cannot rename " + tmp.path() + ": " + errno_text(errno));
    tmp.release();
}

}  // namespace cratersim
