// SPDX-License-Identifier: MIT
// Private to io/: a file written under a temporary name beside its final name and renamed over it
// once complete, so that readers never see a half-written file.
#pragma once

#include <string>

namespace cratersim::io::detail {

/// Owns the temporary `FINAL.tmp-PID` of a file being written. Write to temp_path(), then call
/// commit(); if commit() is never reached (an exception, an early return) the destructor removes
/// the temporary and the final name is untouched. A process killed mid-way leaves only its
/// temporary behind, never a file under the final name.
class AtomicFile {
public:
    explicit AtomicFile(std::string final_path);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& temp_path() const { return temp_path_; }
    const std::string& final_path() const { return final_path_; }

    /// Flushes the temporary to disk, renames it over the final name and flushes the folder.
    /// \throws IoError naming both files (the caller adds what it was writing).
    void commit();

private:
    std::string final_path_;
    std::string temp_path_;
    bool committed_ = false;
};

/// Writes `text` to `path` (e.g. an AtomicFile's temporary), replacing what was there.
/// \throws IoError naming `path` (the caller adds what it was writing).
void write_text_file(const std::string& path, const std::string& text);

}  // namespace cratersim::io::detail
