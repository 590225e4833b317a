// SPDX-License-Identifier: MIT
// Sweeps: many impacts from one file, run one after the other through run_impact(), resumable.
//
// A sweep file (TOML) names a base scene and the scene keys to vary, either as axes (their cross
// product, the first axis varying slowest) or as an explicit case table:
//
//     scene = "base.toml"        # relative to the sweep file; omitted: the embedded default scene
//     [axes]
//     "impact.alpha_deg" = [15, 30, 60]
//     "impact.speed_m_s" = { from = 1.0, to = 5.0, count = 5 }
//     "run.seed" = [1, 2]
//
//     [[case]]                   # instead of [axes]
//     "impact.alpha_deg" = 60
//     "impact.speed_m_s" = 4.0
//
// Any scene key can vary (dotted: section.key, e.g. "bed.packing_fraction", "impact.spin.nu",
// "run.sleeping"); values are numbers, strings or booleans. Each case is a scene file written to
// DIR/cases/case-NNNN.toml (the base included, the case's keys set), validated before anything
// runs, and its run file is DIR/runs/case-NNNN.h5. Cases share cached beds (one per bed and seed).
// A case whose run file holds its scene is complete and not rerun; one with a checkpoint is
// resumed; a failed one (numerically unstable, refused) leaves DIR/runs/case-NNNN.failed with the
// reason and is not retried until that file is removed. DIR/summary.csv has one row per case,
// written after every case from the run files, so a sweep killed at any moment and started again
// loses at most the case in flight and ends with the same summary (wall times aside).
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "core/scene.h"
#include "pipeline/impact_job.h"

namespace cratersim::pipeline {

struct SweepCase {
    std::size_t index = 0;  ///< from 1, in the sweep file's order
    std::string name;  ///< case-NNNN
    std::vector<std::pair<std::string, std::string>> settings;  ///< scene key, value as TOML text
    std::string scene_path;  ///< DIR/cases/case-NNNN.toml
    std::string scene_text;  ///< its contents
    Scene scene;  ///< as resolved and validated
    std::string run_path;  ///< DIR/runs/case-NNNN.h5
    /// "alpha_deg = 60, speed_m_s = 4" (the keys' last parts).
    std::string label() const;
};

struct SweepPlan {
    std::string path;  ///< the sweep file
    std::string out_dir;
    std::string base_scene;  ///< as written in the sweep file (empty: the default scene)
    std::vector<std::string> keys;  ///< the varied scene keys, in the file's order
    std::vector<SweepCase> cases;
};

/// Reads a sweep file and builds (and validates) every case's scene, for results in `out_dir`.
/// Writes nothing. \throws InputError naming the sweep file, the key and what is wrong, or the
/// case and its scene's problem.
SweepPlan load_sweep(const std::string& path, const std::string& out_dir);

/// What a sweep tells its caller, besides each case's JobObserver calls.
class SweepObserver : public JobObserver {
public:
    /// Case `c` is about to run (or resume); `done` cases of `total` are complete.
    virtual void case_started(const SweepCase& /*c*/, std::size_t /*done*/, std::size_t /*total*/) {}
    /// Case `c` ended: "done" or "failed" (with `why`), after `wall_s` of wall time here.
    virtual void case_ended(const SweepCase& /*c*/, const std::string& /*status*/, const std::string& /*why*/,
                            double /*wall_s*/)
    {
    }
};

struct SweepOptions {
    std::string cache_dir;  ///< bed cache; empty: default_bed_cache_dir()
    int threads = -1;  ///< < 0: each scene's run.threads
    bool render = false;  ///< the standard views of every case
};

struct SweepResult {
    std::size_t total = 0, done = 0, failed = 0;
    std::size_t ran = 0;  ///< cases run (or resumed) by this call
    bool interrupted = false;  ///< stopped on request: the case in flight is in its checkpoint
    std::string summary_path;  ///< DIR/summary.csv
};

/// Runs the plan's cases that are not complete, in order, and writes the summary after each.
/// \throws IoError when the output folder cannot be written.
SweepResult run_sweep(const SweepPlan& plan, const SweepOptions& options, SweepObserver& observer);

/// Writes DIR/summary.csv from the cases' run files and failure notes (also done by run_sweep).
/// Returns the path.
std::string write_sweep_summary(const SweepPlan& plan);

}  // namespace cratersim::pipeline
