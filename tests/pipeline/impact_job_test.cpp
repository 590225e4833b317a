// SPDX-License-Identifier: MIT
// run_impact() in-process, as sweeps and studies call it: the observer sees the bed, the start, every
// sample and the end; a stop request leaves a checkpoint and nothing else, and the resumed job ends
// bit for bit where the uninterrupted one ended; the run file on disk is the one returned; bad
// output paths and a missing checkpoint are refused before any work.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "core/scene.h"
#include "io/checkpoint.h"
#include "io/run_file.h"
#include "pipeline/impact_job.h"
#include "tests/support/test_support.h"

namespace cratersim::pipeline {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

const char* const kScene = testing::kTinyRunScene;

/// Counts what it is told; asks to stop after `stop_after` samples (0: never).
class Recorder : public JobObserver {
public:
    explicit Recorder(int stop_after = 0) : stop_after_(stop_after) {}
    void bed_ready(const CachedBed& bed) override
    {
        ++beds;
        grains = bed.bed.size();
    }
    void impact_started(const sim::ImpactRun&, bool r) override
    {
        ++starts;
        resumed = r;
    }
    void impact_advanced(const sim::ImpactRun& run) override
    {
        ++samples;
        last_time_s = run.status().time_s;
    }
    void impact_finished(const sim::ImpactRun&) override { ++finishes; }
    bool stop_requested() override { return stop_after_ > 0 && samples >= stop_after_; }

    int beds = 0, starts = 0, samples = 0, finishes = 0;
    bool resumed = false;
    std::size_t grains = 0;
    double last_time_s = 0.0;

private:
    int stop_after_;
};

JobOptions options(const TempDir& dir, const std::string& out)
{
    JobOptions o;
    o.out = dir.file(out);
    o.scene_name = "tiny";
    o.cache_dir = dir.file("cache");
    o.render = false;
    return o;
}

TEST(ImpactJob, RunsInProcessStopsAndResumesBitForBit)
{
    TempDir dir;
    const Scene scene = load_scene_text(kScene, "tiny");

    // Uninterrupted.
    Recorder whole;
    const JobResult a = run_impact(scene, options(dir, "whole.h5"), whole);
    ASSERT_EQ(a.outcome, JobOutcome::Finished);
    EXPECT_EQ(whole.beds, 1);
    EXPECT_GT(whole.grains, 300u);
    EXPECT_EQ(whole.starts, 1);
    EXPECT_FALSE(whole.resumed);
    EXPECT_EQ(whole.finishes, 1);
    // One sample every run.trajectory_every_steps steps, to the time cap.
    const double sample_s = scene.run.dt_s * scene.run.trajectory_every_steps;
    EXPECT_NEAR(whole.samples, scene.run.end_time_s / sample_s, 1.0);
    EXPECT_NEAR(whole.last_time_s, scene.run.end_time_s, sample_s);
    ASSERT_TRUE(a.run.grains && a.run.trajectory && a.run.fate && a.run.crater_class);
    // The file on disk is what was returned.
    const io::RunFile on_disk = io::read_run_file(a.run_path);
    ASSERT_TRUE(on_disk.grains);
    EXPECT_TRUE(*on_disk.grains == *a.run.grains);
    EXPECT_EQ(on_disk.fate, a.run.fate);
    EXPECT_EQ(on_disk.crater_metrics, a.run.crater_metrics);
    EXPECT_FALSE(a.summary.to_json().empty());
    EXPECT_NE(summary_text(a, scene).find("fate:       " + a.run.fate->label), std::string::npos);

    // Stopped after 100 samples: a checkpoint, no run file.
    const JobOptions o = options(dir, "stopped.h5");
    Recorder stopper(100);
    const JobResult s = run_impact(scene, o, stopper);
    ASSERT_EQ(s.outcome, JobOutcome::Interrupted);
    EXPECT_EQ(stopper.samples, 100);
    EXPECT_EQ(stopper.finishes, 0);
    EXPECT_EQ(s.checkpoint_path, io::checkpoint_path(o.out));
    EXPECT_TRUE(fs::exists(s.checkpoint_path));
    EXPECT_FALSE(fs::exists(o.out));

    // Resumed (with two threads: results do not depend on it): the uninterrupted run's end.
    Scene two = scene;
    two.run.threads = 2;
    JobOptions resume = o;
    resume.resume = true;
    Recorder rest;
    const JobResult b = run_impact(two, resume, rest);
    ASSERT_EQ(b.outcome, JobOutcome::Finished);
    EXPECT_TRUE(rest.resumed);
    EXPECT_EQ(stopper.samples + rest.samples, whole.samples);
    ASSERT_TRUE(b.run.grains && b.run.trajectory);
    EXPECT_TRUE(*b.run.grains == *a.run.grains);
    EXPECT_TRUE(*b.run.trajectory == *a.run.trajectory);
    EXPECT_EQ(b.run.fate, a.run.fate);
    EXPECT_EQ(b.run.crater_metrics, a.run.crater_metrics);
    EXPECT_FALSE(fs::exists(s.checkpoint_path));  // removed once the run file is written
}

TEST(ImpactJob, RefusesBadOutputsAndAMissingCheckpointBeforeAnyWork)
{
    TempDir dir;
    const Scene scene = load_scene_text(kScene, "tiny");
    Recorder r;
    JobOptions o = options(dir, "no-such-folder/run.h5");
    EXPECT_THROW(run_impact(scene, o, r), InputError);
    o = options(dir, "");
    o.out = dir.path();  // a folder
    EXPECT_THROW(run_impact(scene, o, r), InputError);
    o = options(dir, "run.h5");
    o.resume = true;  // nothing to resume from
    EXPECT_THROW(run_impact(scene, o, r), InputError);
    EXPECT_EQ(r.beds, 0);  // refused before the bed
    EXPECT_FALSE(fs::exists(dir.file("cache")));
    EXPECT_FALSE(fs::exists(o.out));
}

}  // namespace
}  // namespace cratersim::pipeline
