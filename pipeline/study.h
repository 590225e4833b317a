// SPDX-License-Identifier: MIT
// Speed-accuracy studies (`cratersim study speed-accuracy STUDY.toml`): a base scene, a faithful
// reference run on several bed seeds (their spread says which differences are free), and settings
// that trade accuracy for speed, each run on the same beds and compared with the reference.
//
//     scene = "base.toml"        # relative to the study file; omitted: the embedded default scene
//     seeds = [1, 2, 3]          # bed seeds (run.seed) of the reference
//     setting_seeds = [1]        # the bed seeds of every setting (default: the first of seeds)
//     [reference]                # the most faithful setting: scene keys over the base
//     "run.sleeping" = false
//     [[setting]]                # a named setting: scene keys over the base (none: the base itself)
//     name = "default shortcuts"
//     [vary]                     # one knob at a time over the base: a setting per value
//     "run.dt_s" = [2e-6, 8e-6, 1.6e-5]
//     "run.sleep_speed_factor" = { from = 0.05, to = 0.2, count = 4 }
//
// The cases (the reference on each seed, then each setting on each of setting_seeds) are the
// [[case]] table of a sweep, written to DIR/sweep.toml and run as any sweep (pipeline/sweep.h):
// cached beds shared, resumable, side by side with --jobs, or over MPI with
// `mpirun ... cratersim sweep DIR/sweep.toml --out DIR`. DIR/summary.csv is the sweep's summary;
// DIR/study.csv, DIR/speed_accuracy.png and .svg are this module's, from that summary.
//
// Errors (docs/studies.md): each metric of a case against the reference's on the same bed seed
// (the reference's mean where it did not run on that seed). Its tolerance is the larger of the
// reference's seed spread (max - min over its seeds) and 3 % (of the reference's value; of D_p for
// the projectile's displacements over D_p). A setting's error is its mean over its seeds against
// the reference's mean over the same seeds; inside its tolerance it is free. A case fails,
// with the reason named, when its run failed (the sweep's note: unstable integration and its
// cause, refused), the crater or the projectile reached the wall band, no crater was found, its
// class or fate is none the reference took on any seed, the map's cell is coarser than d/2, or it
// ended at the time cap where the reference on its seed came to rest (a reference case: at all).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/report.h"
#include "pipeline/sweep.h"
#include "pipeline/sweep_charts.h"

namespace cratersim::pipeline {

struct StudySetting {
    std::string name;
    std::vector<std::pair<std::string, std::string>> keys;  ///< scene key, value as TOML text
    std::vector<std::uint64_t> seeds;
    bool reference = false;
    /// A [vary] value its scene refused (e.g. dt above the stability limit): why. Such a setting
    /// has no cases; it is reported as failed with this reason.
    std::string refused;
};

struct StudyPlan {
    std::string path;  ///< the study file
    std::string out_dir;
    std::string sweep_path;  ///< DIR/sweep.toml
    std::string sweep_text;  ///< its contents
    std::vector<StudySetting> settings;  ///< the reference first
    struct Case {
        std::size_t setting = 0;  ///< index into settings
        std::uint64_t seed = 0;
    };
    std::vector<Case> cases;  ///< in the sweep's order (sweep.cases[k] is cases[k])
    SweepPlan sweep;
};

/// Reads a study file and builds (and validates) every case. Writes nothing. A [vary] value whose
/// scene is refused (a knob past its allowed range) becomes a refused setting, named with the
/// reason; a refused [reference] or [[setting]], or a knob refused at every value, is an error.
/// \throws InputError naming the study file, the key and what is wrong, or the setting and the
///         problem of its scene.
StudyPlan load_study(const std::string& path, const std::string& out_dir);

/// Creates DIR, writes DIR/sweep.toml (when it differs) and the sweep's folders.
void prepare_study_folder(const StudyPlan& plan);

/// A metric compared with the reference: its summary column (or "aspect_ratio_lx_lz", L_x / L_z),
/// its label and unit for charts, and its group.
struct StudyMetric {
    std::string column, label, unit, group;
    bool per_dp = false;  ///< a displacement over D_p: the 3 % floor is of D_p
};
const std::vector<StudyMetric>& study_metrics();
/// The metric groups, in chart order: "projectile", "planform", "relief".
const std::vector<std::string>& study_metric_groups();

struct MetricError {
    double value = 0, reference = 0;  ///< NaN when missing
    double error = 0;  ///< value - reference
    double relative = 0;  ///< error / |reference|
    double tolerance = 0;  ///< max(seed spread, 3 %)
    double normalized = 0;  ///< |error| / tolerance (<= 1: free)
};

struct StudyCaseResult {
    std::string name;  ///< case-NNNN
    std::size_t setting = 0;
    std::uint64_t seed = 0;
    std::string status;  ///< done, failed, pending
    double wall_time_s = 0, particle_steps = 0;
    std::string fate, crater_class, reference_fate, reference_class;
    std::vector<MetricError> errors;  ///< per study_metrics()
    double normalized_error = 0;  ///< the largest over the metrics (NaN without metrics)
    std::vector<std::string> failures;  ///< named reasons; empty: usable
};

struct StudySettingResult {
    std::string name;
    bool reference = false;
    std::vector<std::size_t> cases;  ///< into StudyResult::cases
    double wall_time_s = 0;  ///< mean over its done cases
    double speedup = 0;  ///< the reference's mean wall time / this one's
    /// Per metric: the mean over its done cases against the reference's mean over the same seeds
    /// (one seed: the pair on that bed), with the metric's tolerance. Two runs on one bed are no
    /// closer than runs on two beds once the impact's chaos has set in, so the mean over several
    /// seeds, not each seed's pair, is what compares a setting with the reference.
    std::vector<MetricError> errors;
    double normalized_error = 0;  ///< the largest of errors[].normalized (NaN without metrics)
    std::vector<double> group_error;  ///< the largest per study_metric_groups()
    bool free = false;  ///< no failure and every metric within its tolerance
    bool pareto = false;  ///< no other usable setting is both faster and more accurate
    std::vector<std::string> failures;  ///< its cases' reasons, each once
};

struct StudyResult {
    std::string study_path;
    std::vector<StudyCaseResult> cases;
    std::vector<StudySettingResult> settings;  ///< the reference first
    std::vector<double> spread;  ///< per metric: the reference's max - min over its seeds
    std::vector<double> reference_mean;  ///< per metric
};

/// The errors of every case from the sweep's summary (pipeline/sweep_charts.h reads it).
StudyResult evaluate_study(const StudyPlan& plan, const SummaryTable& summary);

/// DIR/study.csv's text: a row per case (setting, seed, status, wall time, particle-steps, fate
/// and class against the reference's, each metric's value, error, relative error and tolerance,
/// the largest normalised error, the failures).
std::string study_csv(const StudyResult& result);

/// The chart: wall time (log) against the normalised error (log; <= 1 is inside the seed spread,
/// shaded), one panel for all metrics and one per group, a point per setting, the Pareto front
/// drawn, failed settings as crosses with their reasons listed. PNG or SVG by the extension.
void write_study_chart(const StudyResult& result, const std::string& path, const std::string& command);

/// The result for `--json` and the closing lines: per setting its time, speedup, errors, failures.
Report study_report(const StudyResult& result);

}  // namespace cratersim::pipeline
