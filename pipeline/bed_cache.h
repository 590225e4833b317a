// SPDX-License-Identifier: MIT
// Prepared beds cached on disk: scene -> protocol -> key -> cached file, or prepare and save.
// The composition of sim (preparation, key) and io (the HDF5 file with only the bed set).
#pragma once

#include <string>

#include "core/fields.h"
#include "core/scene.h"
#include "sim/bed_prep.h"

namespace cratersim::pipeline {

/// The cache folder: $CRATERSIM_BED_CACHE, else $XDG_CACHE_HOME/cratersim/beds, else
/// $HOME/.cache/cratersim/beds, else ./cratersim-beds.
std::string default_bed_cache_dir();

struct CachedBed {
    GrainField bed;  ///< the prepared bed (grains in id order)
    /// its contacts with their history (indices into `bed`), for the impact run to start from
    ContactField contacts;
    sim::BedProtocol protocol;  ///< as resolved for the scene
    sim::BedMeasurement measurement;  ///< measured on `bed`
    std::string path;  ///< the bed file
    std::string key_text;  ///< inputs that determine the bed (stored in the file)
    std::string key_hash;  ///< 16 hex digits, in the file name
    bool cached = false;  ///< read from the cache rather than prepared
    std::size_t inserted_grains = 0;
    double simulated_time_s = 0.0;
    bool settled = false;
    double solver_bytes_per_grain = 0.0;  ///< largest solver footprint / grains it held
    double preparation_wall_s = 0.0;  ///< wall time of the preparation (when it was made)
    double column_surface_std_m = 0.0;  ///< settled column's top surface before the cut
};

/// The file that holds (or will hold) the cached bed of `scene` in `cache_dir`.
/// \throws InputError for a packing fraction outside the calibration.
std::string bed_cache_file(const Scene& scene, const std::string& cache_dir);

/// Returns the cached bed of `scene` from `cache_dir`, or prepares it (reporting progress) and
/// saves it there atomically as `bed-HASH.h5` (a run file with only the bed and the key). A file
/// whose stored key differs from the scene's (hash collision) or that cannot be read is replaced.
/// \throws InputError for a packing fraction outside the calibration; IoError when the folder or
///         file cannot be written.
CachedBed prepare_or_load_bed(const Scene& scene, const std::string& cache_dir,
                              const sim::BedProgressCallback& progress = {});

}  // namespace cratersim::pipeline
