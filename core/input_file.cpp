// SPDX-License-Identifier: MIT
// Input files: reasons and bounded reads (POSIX).
#include "core/input_file.h"

#include <cerrno>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/errors.h"
#include "core/format.h"

namespace cratersim {

namespace {

std::string errno_reason(int error)
{
    switch (error) {
        case ENOENT: return "no such file";
        case ENOTDIR: return "no such file (a part of the path is not a folder)";
        case ELOOP: return "a symbolic link loop (too many levels of symbolic links)";
        case EACCES: return "permission denied";
        case ENAMETOOLONG: return "file name too long";
        default: return std::strerror(error);
    }
}

std::string stat_reason(const struct stat& st)
{
    if (S_ISDIR(st.st_mode)) return "is a folder, not a file";
    if (!S_ISREG(st.st_mode)) return "not a regular file (a device, pipe or socket)";
    return "";
}

[[noreturn]] void refuse(const std::string& path, const std::string& reason)
{
    throw InputError(std::vector<Diagnostic>{Diagnostic{path, 0, "", reason}});
}

std::string mib(std::uintmax_t bytes) { return format_sig(static_cast<double>(bytes) / (1024.0 * 1024.0), 3) + " MiB"; }

}  // namespace

std::string unreadable_reason(const std::string& path)
{
    if (path.empty()) return "empty file name";
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return errno_reason(errno);
    if (std::string r = stat_reason(st); !r.empty()) return r;
    if (::access(path.c_str(), R_OK) != 0) return errno_reason(errno);
    return "";
}

std::uintmax_t input_file_size(const std::string& path)
{
    if (const std::string reason = unreadable_reason(path); !reason.empty()) refuse(path, reason);
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) refuse(path, errno_reason(errno));
    return static_cast<std::uintmax_t>(st.st_size);
}

std::string read_input_file(const std::string& path, std::uintmax_t max_bytes, const std::string& what)
{
    if (const std::string reason = unreadable_reason(path); !reason.empty()) refuse(path, reason);
    // O_NONBLOCK: a FIFO swapped in after the check does not block the open; fstat then refuses it.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) refuse(path, errno_reason(errno));
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) refuse(path, errno_reason(errno));
    if (std::string r = stat_reason(st); !r.empty()) refuse(path, r);
    const auto size = static_cast<std::uintmax_t>(st.st_size);
    if (size > max_bytes)
        refuse(path, what + " of " + mib(size) + " is larger than the " + mib(max_bytes) +
                         " this program reads (is it the right file?)");
    std::string data(static_cast<std::size_t>(size), '\0');
    std::size_t got = 0;
    while (got < data.size()) {
        const ssize_t n = ::read(fd, data.data() + got, data.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) refuse(path, std::string("cannot be read: ") + std::strerror(errno));
        if (n == 0) break;  // shrank while being read
        got += static_cast<std::size_t>(n);
    }
    data.resize(got);
    return data;
}

}  // namespace cratersim
