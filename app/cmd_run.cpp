// SPDX-License-Identifier: MIT
// `cratersim run [SCENE]`: the main job (pipeline/impact_job.h) with a progress line on stderr,
// SIGINT/SIGTERM turned into a checkpoint, and the closing summary on stdout.
#include <cstdio>
#include <memory>
#include <string>

#include "app/command.h"
#include "app/interrupt.h"
#include "app/validators.h"
#include "core/scene.h"
#include "pipeline/impact_job.h"

namespace cratersim::app {

namespace {

struct RunOptions {
    std::string scene_path;  // empty: the embedded default scene
    std::string out;  // empty: the scene's output.path
    std::string cache_dir;  // empty: default_bed_cache_dir()
    bool json = false;
    bool resume = false;
    bool no_render = false;
    int threads = -1;  // < 0: the scene's run.threads
    double checkpoint_every_s = -1.0;  // < 0: the scene's run.checkpoint_interval_s
};

int run(const RunOptions& o)
{
    Scene scene = o.scene_path.empty() ? load_default_scene() : load_scene(o.scene_path);
    if (o.threads >= 0) scene.run.threads = o.threads;
    if (o.checkpoint_every_s >= 0.0) scene.run.checkpoint_interval_s = o.checkpoint_every_s;
    pipeline::JobOptions jo;
    jo.out = o.out.empty() ? scene.output.path : o.out;
    jo.scene_name = o.scene_path.empty() ? "<default scene>" : o.scene_path;
    jo.cache_dir = o.cache_dir;
    jo.resume = o.resume;
    jo.render = !o.no_render;
    jo.resume_hint =
        "cratersim run " + (o.scene_path.empty() ? "" : o.scene_path + " ") + "--out " + jo.out + " --resume";
    pipeline::JobResult r;
    {
        InterruptibleProgress observer;
        r = pipeline::run_impact(scene, jo, observer);
    }
    if (r.outcome == pipeline::JobOutcome::Interrupted) return 130;
    if (o.json) std::fputs(r.summary.to_json().c_str(), stdout);
    else std::fputs(pipeline::summary_text(r, scene).c_str(), stdout);
    return r.render_failures > 0 ? 1 : 0;
}

}  // namespace

void add_run_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<RunOptions>();
    CLI::App* sub = cli.add_subcommand(
        "run",
        "The main job: prepare (or reuse) the scene's bed, launch the projectile, run the impact to rest, "
        "classify the projectile's fate and the crater, render the standard views; one run file");
    sub->add_option("scene", o->scene_path, "Scene file (TOML); default: the embedded default scene")
        ->check(readable_file());
    sub->add_option("--out", o->out, "Run file to write (default: the scene's output.path)");
    sub->add_flag("--json", o->json, "Print the closing summary as one JSON object on stdout");
    sub->add_flag("--resume", o->resume, "Continue an interrupted run from RUN.h5.checkpoint (bit for bit)");
    sub->add_option("--cache-dir", o->cache_dir,
                    "Bed cache folder (default: $CRATERSIM_BED_CACHE, else ~/.cache/cratersim/beds)");
    sub->add_option("--threads", o->threads, "OpenMP threads (0: all); results do not depend on it")
        ->check(CLI::Range(0, 1024));
    sub->add_option("--checkpoint-every", o->checkpoint_every_s,
                    "Wall-clock seconds between checkpoints (default: the scene's run.checkpoint_interval_s; 0: none)")
        ->check(finite_in(0.0, 1e9, "s"));
    sub->add_flag("--no-render", o->no_render, "Skip the PNG views");
    registry.push_back({sub, [o] { return run(*o); }});
}

int run_default_job() { return run(RunOptions{}); }

}  // namespace cratersim::app
