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
//     [[case]]
//     scene = "fig4e.toml"       # a case's own scene file (relative to the sweep) in place of the base
//     label = "fig4e"            # free text for the summary's label column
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
#include <memory>
#include <optional>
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
/// The same from the sweep file's text (`path` names it in messages and in the cases' scenes;
/// a relative `scene` is taken relative to it).
SweepPlan load_sweep_text(const std::string& text, const std::string& path, const std::string& out_dir);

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
    /// Cases at once. 0: chosen (resolve_jobs). 1: one after the other in this process. N > 1: N child processes of
    /// `program` (`cratersim sweep FILE --out DIR --case K`), each case's output in
    /// DIR/runs/case-NNNN.log; no two cases in flight prepare the same bed (a case whose bed another
    /// case is preparing waits for it).
    int jobs = 1;
    std::string program;  ///< the `cratersim` executable of the jobs; empty: this process's own
};

/// The cores this process may run on (its CPU affinity).
int available_cores();

/// `options` with `jobs = 0` made a number, from what was measured on 2 cores (docs/sweeps.md:
/// two cases at once with one thread each finish 1.64-1.69x sooner than one at a time with two
/// threads): with `threads` unset, as many jobs as cores (at most the pending cases) and the cores
/// shared among them; with `threads` = T > 0, cores / T jobs; with T = 0 (all cores), one.
SweepOptions resolve_jobs(const SweepOptions& options, std::size_t pending);

struct SweepResult {
    int jobs = 1, threads = -1;  ///< as run (resolve_jobs)
    std::size_t total = 0, done = 0, failed = 0;
    std::size_t ran = 0;  ///< cases run (or resumed) by this call
    std::size_t lost = 0;  ///< cases whose process died (killed, crashed): they run again next time
    bool interrupted = false;  ///< stopped on request: the cases in flight are in their checkpoints
    std::string summary_path;  ///< DIR/summary.csv
};

/// Runs the plan's cases that are not complete (in order, or `options.jobs` at once), and writes
/// the summary after each. \throws IoError when the output folder cannot be written.
SweepResult run_sweep(const SweepPlan& plan, const SweepOptions& options, SweepObserver& observer);

/// Creates DIR/cases and DIR/runs and writes the cases' scene files (those that differ).
void prepare_sweep_folder(const SweepPlan& plan);

/// Where the plan's cases stand, from their files (each case's files read once).
struct SweepState {
    std::vector<std::size_t> pending;  ///< neither complete nor failed (0-based), in order
    std::size_t done = 0, failed = 0;
};
SweepState sweep_state(const SweepPlan& plan);

/// The plan's cases (0-based) that are neither complete nor failed, in order.
std::vector<std::size_t> pending_cases(const SweepPlan& plan);

enum class CaseOutcome { Done, Failed, Interrupted };

/// Runs case `k` (0-based) of the plan in this process, as run_sweep does one case: resumes its
/// checkpoint, writes its failure note; a complete case is not run again. Does not write the
/// summary. `why` gets the failure. (What `cratersim sweep --case` and the MPI ranks run.)
CaseOutcome run_sweep_case(const SweepPlan& plan, std::size_t k, const SweepOptions& options, SweepObserver& observer,
                           std::string* why = nullptr);

/// The state of case `k` from its files: "done", "failed" (with `why`) or "pending".
std::string case_state(const SweepPlan& plan, std::size_t k, std::string* why = nullptr);

/// Hands out the pending cases in order, except that a case whose bed is not in the cache while
/// another case in flight needs that bed waits (that case prepares it; two preparations of one
/// bed would waste one). Used by the parallel and the MPI sweeps.
class CaseQueue {
public:
    CaseQueue(const SweepPlan& plan, std::vector<std::size_t> pending, const std::string& cache_dir);
    /// The next case that can start now, marked in flight; none when all left wait or none is left.
    std::optional<std::size_t> next();
    /// Case `k` (from next()) is no longer in flight.
    void finished(std::size_t k);
    bool empty() const { return pending_.empty(); }
    std::size_t in_flight() const { return in_flight_.size(); }

private:
    std::vector<std::size_t> pending_;
    std::vector<std::string> bed_;  ///< per case of the plan: its bed's cache file ("": unknown)
    std::vector<std::size_t> in_flight_;
};

/// Writes DIR/summary.csv from the cases' run files and failure notes (also done by run_sweep),
/// and DIR/summary.h5 beside it: the same table as the HDF5 table `/summary` (io/table.h: a
/// float64 field per numeric column, a string field per other, in the CSV's order; empty numbers
/// are NaN). Returns the CSV's path.
std::string write_sweep_summary(const SweepPlan& plan);

/// The summary rewritten after every case, reading each case's run file once (again only after
/// changed(k)), as run_sweep and the MPI sweep's rank 0 do.
class SummaryWriter {
public:
    explicit SummaryWriter(const SweepPlan& plan);
    ~SummaryWriter();
    SummaryWriter(const SummaryWriter&) = delete;
    SummaryWriter& operator=(const SummaryWriter&) = delete;
    /// Case `k`'s files changed (it ran, failed or was lost).
    void changed(std::size_t k);
    /// Writes DIR/summary.csv and DIR/summary.h5 (as write_sweep_summary); returns the CSV's path.
    std::string write();

private:
    struct Rows;
    const SweepPlan& plan_;
    std::unique_ptr<Rows> rows_;
};

}  // namespace cratersim::pipeline
