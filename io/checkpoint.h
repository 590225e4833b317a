// SPDX-License-Identifier: MIT
// Checkpoint files of impact runs: the run's whole state as the solver saved it (an opaque byte
// payload, sim/state_archive.h), with the scene and program it belongs to, a length and a CRC-32,
// written atomically. A reader refuses, in one line, a missing, foreign, truncated or corrupt file.
#pragma once

// Layout (little-endian on the platforms we build for; the payload is host byte order):
//   magic            16 bytes  "cratersim-ckpt\n\0"
//   format_version   uint32    kCheckpointFormatVersion; a reader refuses any other
//   program_version  string    (uint64 length + bytes, as every string below)
//   git_hash         string
//   scene_toml       string    the resolved scene of the run
//   threads          int32     OpenMP threads of the run that wrote it (results do not depend on it)
//   wall_time_s      float64   wall-clock seconds the run had taken when this was written
//   payload_size     uint64
//   payload          payload_size bytes
//   crc32            uint32    zlib CRC-32 of everything above

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cratersim::io {

// 2: sleeping-grain state; 3: rest region; 4: quiet anchors; 5: the skin's range; 6: halo; 7: PairHistory;
// 8: the grown live region.
inline constexpr std::uint32_t kCheckpointFormatVersion = 8;

struct Checkpoint {
    std::string program_version;
    std::string git_hash;
    std::string scene_toml;
    int threads = 0;
    double wall_time_s = 0.0;
    std::vector<std::byte> payload;
};

/// The checkpoint beside a run file: `RUN.h5` -> `RUN.h5.checkpoint`.
std::string checkpoint_path(const std::string& run_path);

/// Writes to `path` atomically (temporary name, fsync, rename). \throws IoError naming `path`.
void write_checkpoint(const std::string& path, const Checkpoint& checkpoint);

/// \throws InputError `path: reason` for a missing, foreign, truncated or corrupt file or another
///         format version.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace cratersim::io
