// SPDX-License-Identifier: MIT
// The HDF5 run file: one per run, self-describing, written atomically, with an XDMF sidecar so
// that ParaView opens the grains. No HDF5 header is needed to use it.
#pragma once

// Schema "cratersim-run", version 1
// ----------------------------------
// Every quantity is SI, in the scene frame of docs/frame.md, section 1 (x along the impact, y down).
// Strings are fixed-length NUL-padded UTF-8 (variable-length ones, which older files and other
// tools hold, are read too: they sit in HDF5's global heap, which carries no checksum, and a
// damaged heap made HDF5 read out of bounds); numbers little-endian IEEE float64
// unless said otherwise. Attributes and links stay in their object headers (compact storage,
// under the headers' checksums) however many a group holds. Attribute order is kept (HDF5
// creation order) where it carries meaning: metrics, features, /run.
//
// /                              attributes:
//     schema          string     "cratersim-run"
//     schema_version  int64      1; a reader refuses a larger number
//     program_version string     cratersim version that wrote the file
//     git_hash        string     commit it was built from
//     created_utc     string     ISO 8601, e.g. "2026-03-01T12:00:00Z"
//     scene_toml      string     the resolved scene (every default filled in), core's to_toml;
//                                read_run_file revalidates it
//     scene_toml_crc32 int64     CRC-32 (zlib) of scene_toml's bytes (HDF5 checksums headers
//                                and chunks, but older files keep text in the global heap)
//     scene_attributes_crc32     int64, CRC-32 over /scene's attributes in creation order (name,
//                                type class, count, values as int64 / float64 / text); both are
//                                checked when present (files written before them have none)
// /scene                         attributes only: the resolved scene flattened to dotted keys,
//                                e.g. `impact.alpha_deg` = 60.0, `grains.diameters_m` = [...]
//                                (for h5dump/h5py users; readers use scene_toml)
// /bed, /grains,                 a grain field of N grains (groups absent when not stored):
// /snapshots/NNNNNN                position_m              N x 3 float64
//   (000000, 000001, ...         velocity_m_s            N x 3 float64
//    in time order)              angular_velocity_rad_s  N x 3 float64
//                                  radius_m                N     float64
//                                  material_id             N     uint8, index into material_names
//                                attributes: time_s (float64), material_names (string[M])
// /bed_contacts                  the prepared bed's contacts with their history (bed files of the
//                                cache only; absent elsewhere), P grain pairs and W grain-wall:
//                                  pair_grains  P x 2 uint32 (indices into /bed), pair_history
//                                  P x width float32, wall_grains W uint32, wall_index W uint8,
//                                  wall_history W x width float64; attribute width (int64)
// /trajectory                    projectile path, T samples (absent when not stored):
//                                  time_s T, position_m T x 3, velocity_m_s T x 3,
//                                  angular_velocity_rad_s T x 3 (float64)
// /elevation                     elevation_m  rows x cols float32, NaN = no data; row i is along
//                                z, column j along x (see ElevationMap); attributes cell_size_m,
//                                origin_x_m, origin_z_m, reference_level_m (absent when none)
// /crater                        attributes: the crater metrics (float64, e.g. area_m2)
// /crater/class, /fate           a classification (absent when none): attributes label (string),
//                                margin (float64); subgroup `features` with one float64
//                                attribute per feature
// /run                           attributes: run metrics (float64, e.g. wall_time_s) and run
//                                notes (string, e.g. end_reason), told apart by their type;
//                                datasets: run series, 1-D float64 of any length (e.g.
//                                awake_time_s, awake_grains and listed_grains: sleeping
//                                grains over time)
//
// Datasets of grains, trajectories and elevation maps are chunked, compressed (shuffle +
// deflate) and checksummed (Fletcher-32) when not empty. The file format is HDF5 1.8 (readable by HDF5 >= 1.8 and h5py).
// Any change that an older reader would misread bumps kRunSchemaVersion.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/fields.h"
#include "core/report.h"
#include "core/scene.h"
#include "core/version.h"

namespace cratersim::io {

/// Value of the root attribute `schema`.
inline constexpr const char* kRunSchemaName = "cratersim-run";
/// Schema version this program writes, and the newest it reads.
inline constexpr int kRunSchemaVersion = 1;

/// Everything one run produces: a plain value type, written and read whole.
struct RunFile {
    Scene scene;  ///< the resolved scene of the run
    std::string program_version = kVersion;  ///< program that made the run
    std::string git_hash = kGitHash;  ///< commit of that program
    std::string created_utc;  ///< ISO 8601; empty: stamped when written
    int schema_version = kRunSchemaVersion;  ///< as read; files are always written at kRunSchemaVersion

    std::optional<GrainField> bed;  ///< prepared bed before the impact
    /// the prepared bed's contacts (bed files: the history a new solver starts from)
    std::optional<ContactField> bed_contacts;
    std::optional<GrainField> grains;  ///< final grain field
    std::vector<GrainField> snapshots;  ///< grain fields during the run, in time order
    std::optional<Trajectory> trajectory;  ///< projectile path
    std::optional<ElevationMap> elevation;  ///< crater topography from the final grains
    Metrics crater_metrics;  ///< e.g. length_x_m, area_m2 (snake_case, SI suffix)
    std::optional<Classification> crater_class;  ///< shape class of the crater
    std::optional<Classification> fate;  ///< projectile fate
    Metrics run_metrics;  ///< e.g. wall_time_s, steps
    std::vector<std::pair<std::string, std::string>> run_notes;  ///< e.g. {"end_reason", "projectile at rest"}
    /// Named series, e.g. {"awake_grains", {...}}; read back in name order.
    std::vector<std::pair<std::string, std::vector<double>>> run_series;

    bool operator==(const RunFile&) const = default;
};

/// The run note `key` of `run` (run_notes), `otherwise` when it has none.
std::string run_note(const RunFile& run, const std::string& key, const std::string& otherwise = {});

/// How write_run_file writes.
struct WriteOptions {
    /// Deflate level of the grain, trajectory and elevation datasets, 0 (none) to 9.
    int compression_level = 4;
    /// Called after each dataset or attribute-only group is written, with its HDF5 path (e.g.
    /// `/grains/position_m`). An exception it throws aborts the write: the temporary files are
    /// removed and the exception propagates unchanged.
    std::function<void(std::string_view object_path)> progress;
};

/// The XDMF sidecar's name for a run file: the same name with the extension `.xmf`
/// (`out/run.h5` -> `out/run.xmf`).
std::string xdmf_path(const std::string& run_path);

/// Whether `path` is an HDF5 file (HDF5's own signature test, user blocks included); false for a
/// file that is not, or cannot be read. For callers that take a run file or something else.
bool is_hdf5_file(const std::string& path);

/// Writes `run` to `path` (schema above) and its XDMF sidecar to xdmf_path(path), each first to a
/// temporary name in the same folder (`NAME.tmp-PID`), flushed to disk, then renamed over the
/// final name: a crash never leaves a file that looks finished, and an existing file stays intact
/// until the new one is complete. The run file is renamed first; the sidecar names it by its
/// relative file name, so the pair can be moved together. A symbolic link at `path` is followed:
/// the file it names is replaced (its permission bits kept) and the sidecar goes beside it. The
/// temporaries are removed on SIGINT, SIGTERM and SIGHUP (core/output_file.h), and those a killed
/// process left beside `path` are removed by the next write.
/// \throws IoError naming `path` on any failure (inconsistent sizes or duplicate keys in `run`,
///         disk full, no permission, a read-only file in the way); temporary files are removed.
///         Should only the sidecar's final rename fail, the run file is already in place.
void write_run_file(const std::string& path, const RunFile& run, const WriteOptions& options = {});

/// Reads a run file whole. The stored scene is revalidated through load_scene_text(scene_toml,
/// path + ":/scene_toml") after its checksums are checked. Every grain field and trajectory is
/// validated once, here, for every command: radii in (0, 10] m, positions finite and within
/// +-1e6 m, velocities and angular velocities finite, trajectory times finite and increasing,
/// the map's geometry finite (cells NaN for no-data, never infinite). No dataset is read whose
/// shape claims more than its stored chunks can hold, or whose chunks are not all there.
/// \throws InputError with one line `path: reason` (or `path: /object: reason`) for a missing
///         file (or a folder, a device, a symbolic link loop), a file that is not HDF5,
///         truncated or corrupt, of another schema, of a newer schema version, missing a
///         required part, failing a checksum, or holding values no run produces; HDF5 prints
///         nothing.
RunFile read_run_file(const std::string& path);

/// What `cratersim info` prints: provenance, scene essentials, grain counts and times, the
/// trajectory's span and the projectile's final position, map size, metrics and classes.
/// Absent parts are left out. Keys are snake_case with SI unit suffixes.
Report summarize(const RunFile& run);

}  // namespace cratersim::io
