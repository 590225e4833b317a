// SPDX-License-Identifier: MIT
// Output files without surprises: paths checked before any work, writes that follow symbolic
// links to the file they name and keep its mode, temporaries that are removed when the process is
// interrupted (SIGINT, SIGTERM, SIGHUP) and, when left by a process that died, on the next write.
#pragma once

#include <string>
#include <vector>

namespace cratersim {

/// The file a path names once symbolic links in its last component are followed (a dangling
/// link names the file it would create); `path` itself when it is no link.
/// \throws InputError for a symbolic link loop.
std::string resolve_links(const std::string& path);

/// Whether an existing file may not be replaced: we may not write it, or nobody may (no write
/// permission bit at all: read-only to root too). False for a file that does not exist.
bool is_read_only(const std::string& path);

/// Refuses, before any work, an output file that could not be written: an empty name, a path
/// that is a folder (or not a regular file), a folder that does not exist or is not writable, an
/// existing file that is read-only (it is not replaced behind its owner's back). Symbolic links
/// are followed to the file they name. `flag` names the option in the message (`--out`).
/// \throws InputError `flag PATH: reason`.
void check_output_file(const std::string& path, const std::string& flag);

/// `FINAL.tmp-PID`: the temporary a write to `final_path` goes through.
std::string temporary_path(const std::string& final_path);

/// Removes the temporaries `FINAL.tmp-PID...` beside `final_path` left by processes that no
/// longer run (killed by SIGKILL, a power cut), saying so on stderr; returns their names. Those of
/// running processes (another write in progress) are left alone.
std::vector<std::string> remove_stale_temporaries(const std::string& final_path);

/// Installs handlers of SIGINT, SIGTERM and SIGHUP that remove every registered temporary, then
/// end the process as the signal would have. Handlers installed later (a run's checkpointing
/// guard) take over while they are in place and give these back.
void install_interrupt_cleanup();

/// A temporary file or folder registered for removal on interruption while this object lives;
/// removed on destruction unless release()d (after it was renamed into place). Folders are
/// removed with what is in them.
class Temporary {
public:
    explicit Temporary(std::string path, bool folder = false);
    ~Temporary();
    Temporary(const Temporary&) = delete;
    Temporary& operator=(const Temporary&) = delete;

    const std::string& path() const { return path_; }
    /// Registers a file created inside this temporary folder (removed first on interruption).
    void add_file(const std::string& path);
    /// It has been renamed into place: nothing to remove any more.
    void release();

private:
    void release_slots();
    std::string path_;
    bool folder_;
    int slot_ = -1;  // in the signal handler's registry (-1: none)
    std::vector<int> file_slots_;
    bool released_ = false;
};

/// Copies the permission bits (and, where allowed, the group) of `existing` to `fresh`: a file
/// replaced by rename keeps its mode. Nothing happens when `existing` does not exist.
void copy_mode(const std::string& existing, const std::string& fresh);

/// Writes `text` to `path` through a temporary beside it, renamed over it when complete (links
/// followed, mode kept). \throws IoError naming `path`.
void write_text_atomically(const std::string& path, const std::string& text);

}  // namespace cratersim
