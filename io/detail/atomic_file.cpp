// SPDX-License-Identifier: MIT
// Write-then-rename files (POSIX): fsync the data, rename, fsync the folder.
#include "io/detail/atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <utility>

#include <fcntl.h>
#include <unistd.h>

#include "core/errors.h"

namespace cratersim::io::detail {

namespace {

std::string errno_text(int error) { return std::strerror(error); }

/// fsync of a file or folder. File systems that cannot sync (EINVAL) are let through: the rename
/// still protects readers from a half-written file, only not against power loss.
int sync_path(const std::string& path, int flags)
{
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    if (fd < 0) return errno;
    const int status = ::fsync(fd) == 0 || errno == EINVAL ? 0 : errno;
    ::close(fd);
    return status;
}

}  // namespace

namespace {
std::string prepared(const std::string& final_path)
{
    std::string target = resolve_links(final_path);
    remove_stale_temporaries(target);
    return target;
}
}  // namespace

AtomicFile::AtomicFile(const std::string& final_path)
    : final_path_(prepared(final_path)), temp_(temporary_path(final_path_))
{
}

void AtomicFile::commit()
{
    if (is_read_only(final_path_)) throw IoError(final_path_ + " is read-only: not replaced");
    if (const int error = sync_path(temp_path(), O_RDONLY))
        throw IoError("cannot flush " + temp_path() + " to disk: " + errno_text(error));
    copy_mode(final_path_, temp_path());
    if (std::rename(temp_path().c_str(), final_path_.c_str()) != 0)
        throw IoError("cannot rename " + temp_path() + " to " + final_path_ + ": " + errno_text(errno));
    temp_.release();
    // Makes the rename itself durable; the file is complete either way, so a failure is not fatal.
    const std::string folder = std::filesystem::path(final_path_).parent_path().string();
    sync_path(folder.empty() ? "." : folder, O_RDONLY | O_DIRECTORY);
}

void write_text_file(const std::string& path, const std::string& text)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw IoError("cannot write " + path + ": " + errno_text(errno));
}

}  // namespace cratersim::io::detail
