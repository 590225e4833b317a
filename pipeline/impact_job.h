// SPDX-License-Identifier: MIT
// The main job as a function: a scene in, a run file out. Bed (cached), launch, the impact run to
// rest with checkpoints and resume, the projectile's fate, the crater's morphology, the wall-band
// check, the run file and the standard views. `cratersim run` parses its arguments and calls
// run_impact(); sweeps, studies and tests call the same function in-process. What happens while
// it runs reaches the caller through a JobObserver, not through printing (warnings go to the log).
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/report.h"
#include "core/scene.h"
#include "io/run_file.h"
#include "morphology/crater.h"
#include "morphology/fate.h"
#include "pipeline/bed_cache.h"
#include "sim/impact.h"

namespace cratersim::pipeline {

struct JobOptions {
    std::string out;  ///< the run file to write (RUN.h5); its checkpoint is RUN.h5.checkpoint
    std::string scene_name;  ///< how messages and the run file name the scene (its path)
    std::string cache_dir;  ///< bed cache folder; empty: default_bed_cache_dir()
    bool resume = false;  ///< continue from RUN.h5.checkpoint (it must hold this scene)
    bool render = true;  ///< the standard views (PNG) beside the run file
    std::string resume_hint;  ///< the command that resumes an interrupted job (for its message)
};

/// What a job tells its caller while it runs. Every member has a default that does nothing.
class JobObserver {
public:
    virtual ~JobObserver() = default;
    /// Bed preparation (only when the bed is not cached), as often as the preparation reports.
    virtual void bed_progress(const sim::BedProgress&) {}
    /// The bed is ready (prepared or read from the cache).
    virtual void bed_ready(const CachedBed&) {}
    /// The impact is launched (or resumed: `resumed` true) and about to step.
    virtual void impact_started(const sim::ImpactRun&, bool /*resumed*/) {}
    /// After every trajectory sample (run.trajectory_every_steps steps).
    virtual void impact_advanced(const sim::ImpactRun&) {}
    /// The impact has ended (at rest, time cap, ...), before the analysis.
    virtual void impact_finished(const sim::ImpactRun&) {}
    /// Asked after every sample: true stops the job with a checkpoint (JobOutcome::Interrupted).
    virtual bool stop_requested() { return false; }
    /// A periodic checkpoint was written (run.checkpoint_interval_s of wall time).
    virtual void checkpoint_written(const std::string& /*path*/, double /*simulated_time_s*/) {}
};

enum class JobOutcome {
    Finished,  ///< run file written (and views, unless rendering failed: see render_failures)
    Interrupted,  ///< stopped on request; the state is in the checkpoint, nothing else written
};

struct JobResult {
    JobOutcome outcome = JobOutcome::Finished;
    std::string run_path;  ///< the run file (Finished)
    std::string checkpoint_path;  ///< where the state went (Interrupted)
    double simulated_time_s = 0.0;
    io::RunFile run;  ///< what was written (Finished)
    morphology::FateDecision fate;
    std::optional<morphology::CraterMetrics> crater;  ///< when a crater was found
    std::string crater_message;  ///< why there is none, otherwise
    Report summary;  ///< the closing summary (`cratersim run --json`)
    std::vector<std::string> images;  ///< the views written
    int render_failures = 0;  ///< views that failed to render (the run file is complete)
};

/// The scene as TOML with the settings that do not change results (threads, checkpoint interval,
/// output path) reset: two scenes with the same text give the same run, bit for bit. Compares a
/// checkpoint's or a run file's scene with the one given.
std::string result_scene_toml(Scene scene);

/// Runs the job of `scene` (as loaded, with any overrides already applied).
/// \throws InputError (bad output path, a checkpoint of another scene, ...), NumericalError (the
///         run went unstable; the last periodic checkpoint is kept and named), IoError.
JobResult run_impact(Scene scene, const JobOptions& options, JobObserver& observer);

/// The closing lines of a finished job, as `cratersim run` prints them (run file, end, fate,
/// crater, images).
std::string summary_text(const JobResult& result, const Scene& scene);

/// "12m05s" or "1h02m" ("?" when not a finite, non-negative time).
std::string clock_text(double seconds);

/// The progress line of a running impact: a bar over the time cap, the simulated time, `rate`
/// steps per second and the time left to the cap at that rate (an upper bound: a run usually ends
/// at rest first), and the rest criteria's state (awake grains with sleeping; with `where`, the
/// fastest grain's position).
std::string progress_line(const sim::ImpactRun& run, double rate_steps_per_s, bool where = false);

}  // namespace cratersim::pipeline
