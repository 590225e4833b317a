// SPDX-License-Identifier: MIT
// Private to io/: a file written under a temporary name beside its final name and renamed over it
// once complete, so that readers never see a half-written file.
#pragma once

#include <string>

#include "core/output_file.h"

namespace cratersim::io::detail {

/// Owns the temporary `FINAL.tmp-PID` of a file being written. Write to temp_path(), then call
/// commit(); if commit() is never reached (an exception, an early return) the destructor removes
/// the temporary and the final name is untouched. A symbolic link as the final name is followed:
/// the file it names is replaced, keeping its permission bits, and the link stays. The temporary
/// is removed on SIGINT, SIGTERM and SIGHUP too (core/output_file.h); only a process killed
/// outright leaves it behind, and the next write beside it removes it.
class AtomicFile {
public:
    explicit AtomicFile(const std::string& final_path);
    ~AtomicFile() = default;
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& temp_path() const { return temp_.path(); }
    /// The file replaced: the final name with symbolic links followed.
    const std::string& final_path() const { return final_path_; }

    /// Flushes the temporary to disk, gives it the mode of the file it replaces, renames it over
    /// the final name and flushes the folder.
    /// \throws IoError naming both files (the caller adds what it was writing), also when the file
    ///         to replace is read-only.
    void commit();

private:
    std::string final_path_;
    Temporary temp_;
};

/// Writes `text` to `path` (e.g. an AtomicFile's temporary), replacing what was there.
/// \throws IoError naming `path` (the caller adds what it was writing).
void write_text_file(const std::string& path, const std::string& text);

}  // namespace cratersim::io::detail
