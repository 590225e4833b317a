// SPDX-License-Identifier: MIT
// `cratersim run [SCENE]`: the main job. Bed (cached), impact run to rest with checkpoints,
// crater morphology, projectile fate, the standard views, one run file and a closing summary.
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "app/bed_cache.h"
#include "app/command.h"
#include "app/run_analysis.h"
#include "app/run_views.h"
#include "app/validators.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/output_file.h"
#include "core/report.h"
#include "core/scene.h"
#include "core/version.h"
#include "io/checkpoint.h"
#include "io/run_file.h"
#include "morphology/fate.h"
#include "sim/impact.h"

namespace cratersim::app {

namespace {

struct RunOptions {
    std::string scene_path;  // empty: the embedded default scene
    std::string out;         // empty: the scene's output.path
    std::string cache_dir;   // empty: default_bed_cache_dir()
    bool json = false;
    bool resume = false;
    bool no_render = false;
    int threads = -1;                 // < 0: the scene's run.threads
    double checkpoint_every_s = -1.0;  // < 0: the scene's run.checkpoint_interval_s
};

using Clock = std::chrono::steady_clock;

/// Set by SIGINT / SIGTERM: the run loop then writes a checkpoint and stops.
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }

/// SIGINT and SIGTERM handled while a run steps; the previous handlers come back on destruction.
class InterruptGuard {
public:
    InterruptGuard()
    {
        g_interrupted = 0;
        old_int_ = std::signal(SIGINT, on_interrupt);
        old_term_ = std::signal(SIGTERM, on_interrupt);
    }
    ~InterruptGuard()
    {
        std::signal(SIGINT, old_int_);
        std::signal(SIGTERM, old_term_);
    }
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;

private:
    void (*old_int_)(int) = SIG_DFL;
    void (*old_term_)(int) = SIG_DFL;
};

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string clock_text(double s)
{
    if (!(s >= 0.0) || !std::isfinite(s)) return "?";
    const auto t = static_cast<long>(std::lround(s));
    char b[32];
    if (t >= 3600)
        std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
    else
        std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
    return b;
}

/// The progress line: a bar over the time cap, simulated time, speed, the time left to the cap
/// (an upper bound: the run usually ends earlier, at rest), and the state of the rest criteria.
class Progress {
public:
    explicit Progress(const sim::ImpactRun& run) : run_(run), tty_(isatty(STDERR_FILENO) != 0), t0_(Clock::now()) {}

    void update(bool force = false)
    {
        const double now = since(t0_);
        if (!force && now - last_ < (tty_ ? 0.5 : 10.0)) return;
        if (log_level() < LogLevel::Info) return;
        const sim::ImpactStatus& s = run_.status();
        if (last_ >= 0.0) rate_ = (static_cast<double>(s.steps) - steps0_) / std::max(now - last_, 1e-9);
        last_ = now;
        steps0_ = static_cast<double>(s.steps);
        const double cap = run_.end_time_s();
        const double dt = run_.solver().config().dt_s;
        const double left = rate_ > 0.0 ? (cap - s.time_s) / dt / rate_ : -1.0;
        constexpr int kWidth = 20;
        const int filled = std::clamp(static_cast<int>(kWidth * s.time_s / cap), 0, kWidth);
        std::string bar(static_cast<std::size_t>(filled), '#');
        bar.resize(kWidth, '.');
        char b[320];
        std::snprintf(b, sizeof b,
                      "run: [%s] t = %.4f / %.3g s  %5.0f steps/s  left <= %s  projectile %s %.3g m/s  grains <= %.3g m/s",
                      bar.c_str(), s.time_s, cap, rate_, clock_text(left).c_str(),
                      s.projectile_active ? (s.contacted ? "in contact," : "flying,") : "gone,",
                      s.projectile_speed_m_s, s.max_region_grain_speed_m_s);
        if (s.stragglers > 0)
            std::snprintf(b + std::strlen(b), sizeof b - std::strlen(b), " (%zu stragglers <= %.3g m/s)", s.stragglers,
                          s.straggler_max_speed_m_s);
        if (!run_.awake_grains().empty())
            std::snprintf(b + std::strlen(b), sizeof b - std::strlen(b), "  awake %.0f", run_.awake_grains().back());
        if (log_level() >= LogLevel::Debug) {
            const Eigen::Vector3d& g = s.fastest_grain_position_m;
            std::snprintf(b + std::strlen(b), sizeof b - std::strlen(b), " at (%.4f, %.4f, %.4f) m", g.x(), g.y(), g.z());
        }
        if (tty_) {
            std::fprintf(stderr, "\r%-150s", b);
            std::fflush(stderr);
            dirty_line_ = true;
        } else {
            std::fprintf(stderr, "%s\n", b);
        }
    }
    void finish()
    {
        if (dirty_line_) std::fputc('\n', stderr);
        dirty_line_ = false;
    }
    ~Progress() { finish(); }

private:
    const sim::ImpactRun& run_;
    bool tty_;
    Clock::time_point t0_;
    double last_ = -1e9, steps0_ = 0.0, rate_ = 0.0;  // the first update prints at once
    bool dirty_line_ = false;
};

Checkpoint make_checkpoint(const sim::ImpactRun& run, const Scene& scene, double wall_s)
{
    Checkpoint c;
    c.program_version = kVersion;
    c.git_hash = kGitHash;
    c.scene_toml = to_toml(scene);
    c.threads = run.solver().threads();
    c.wall_time_s = wall_s;
    sim::StateWriter w(c.payload);
    run.save(w);
    return c;
}

/// The scene with the settings that do not change results (threads, checkpoint interval) reset,
/// to compare a checkpoint's scene with the one given.
std::string result_scene_toml(Scene s)
{
    s.run.threads = 0;
    s.run.checkpoint_interval_s = 0.0;
    s.output.path.clear();
    return to_toml(s);
}

int run(const RunOptions& o)
{
    Scene scene = o.scene_path.empty() ? load_default_scene() : load_scene(o.scene_path);
    const std::string scene_name = o.scene_path.empty() ? "<default scene>" : o.scene_path;
    if (o.threads >= 0) scene.run.threads = o.threads;
    if (o.checkpoint_every_s >= 0.0) scene.run.checkpoint_interval_s = o.checkpoint_every_s;
    const std::string out = o.out.empty() ? scene.output.path : o.out;
    scene.output.path = out;
    {
        namespace fs = std::filesystem;
        check_output_file(out, "--out");  // a link loop, read-only, not writable: before the run
        const fs::path folder = fs::path(out).parent_path();
        if (!folder.empty() && !fs::is_directory(folder))
            throw InputError("--out " + out + ": folder " + folder.string() + " does not exist");
        if (fs::is_directory(out)) throw InputError("--out " + out + ": is a folder; give a file name (RUN.h5)");
    }
    const std::string ckpt = checkpoint_path(out);
    std::optional<Checkpoint> resume_from;
    if (o.resume) {
        resume_from = read_checkpoint(ckpt);
        Scene stored = load_scene_text(resume_from->scene_toml, ckpt + ":scene");
        if (result_scene_toml(stored) != result_scene_toml(scene))
            throw InputError(ckpt + ": was written for another scene than " + scene_name +
                             " (only run.threads and run.checkpoint_interval_s may differ)");
        if (resume_from->git_hash != kGitHash)
            log_warn("run: " + ckpt + " was written by cratersim " + resume_from->program_version + " (" +
                     resume_from->git_hash + "), this is " + kVersion + " (" + kGitHash +
                     "): the result matches an uninterrupted run of that build only if the physics code is the same");
    } else if (std::filesystem::exists(ckpt)) {
        log_warn("run: " + ckpt + " is left from an interrupted run; starting afresh (cratersim run --resume continues it)");
    }

    const SceneDerived d = derive(scene);
    log_info("run: " + scene_name + ": alpha = " + format_sig(scene.impact.alpha_deg, 4) + " deg, V_p = " +
             format_sig(d.impact_speed_m_s, 4) + " m/s (h = " + format_sig(d.fall_height_m, 4) + " m), Fr = " +
             format_sig(d.froude, 4) + ", nu = " + format_sig(d.spin_nu, 4) + " (" + d.spin_sense + ")");

    const auto t0 = Clock::now();
    auto last_bed_line = t0 - std::chrono::hours(1);
    const CachedBed bed = prepare_or_load_bed(scene, o.cache_dir.empty() ? default_bed_cache_dir() : o.cache_dir,
                                              [&](const sim::BedProgress& p) {
                                                  if (Clock::now() - last_bed_line < std::chrono::seconds(5)) return;
                                                  last_bed_line = Clock::now();
                                                  char b[200];
                                                  std::snprintf(b, sizeof b, "bed: %-16s t = %.3f s  settled %zu/%zu grains",
                                                                p.phase.c_str(), p.time_s, p.grains_settled, p.grains);
                                                  log_info(b);
                                              });
    log_info("run: bed " + bed.path + (bed.cached ? " (cached)" : " (prepared)") + ": " +
             std::to_string(bed.bed.size()) + " grains, phi = " + format_sig(bed.measurement.phi, 4));

    sim::ImpactRun impact(scene, bed.bed);
    double wall_before = 0.0;  // wall time of the interrupted part, when resuming
    if (resume_from) {
        sim::StateReader r(resume_from->payload.data(), resume_from->payload.size(), ckpt);
        impact.load(r);
        wall_before = resume_from->wall_time_s;
        log_info("run: resumed from " + ckpt + " at t = " + format_sig(impact.status().time_s, 6) + " s (step " +
                 std::to_string(impact.status().steps) + ")");
        resume_from.reset();
    }
    if (const double limit = impact.solver().config().stability.max_overlap_fraction; limit > 0.3)
        log_info("run: blow-up limit on overlaps raised to " + format_sig(limit, 3) +
                 " of the smaller radius: grains struck by this projectile can collide that hard (sim/README.md)");
    for (const auto& s : impact.solver().time_scales())
        log_debug("run: " + s.pair + ": T_R = " + format_sig(s.rayleigh_time_s, 3) + " s, Hertz time " +
                  format_sig(s.hertz_time_s, 3) + " s at V_p");

    const auto t_impact = Clock::now();
    const std::uint64_t steps0 = impact.status().steps;
    auto last_ckpt = Clock::now();
    double last_ckpt_time_s = -1.0;
    {
        Progress progress(impact);
        InterruptGuard guard;
        try {
            while (!impact.finished()) {
                impact.advance(1);
                progress.update();
                if (g_interrupted) {
                    write_checkpoint(ckpt, make_checkpoint(impact, scene, wall_before + since(t_impact)));
                    progress.finish();
                    log_warn("run: interrupted at t = " + format_sig(impact.status().time_s, 6) + " s; the state is in " +
                             ckpt + ": continue with `cratersim run " + (o.scene_path.empty() ? "" : o.scene_path + " ") +
                             "--out " + out + " --resume`");
                    return 130;
                }
                if (scene.run.checkpoint_interval_s > 0.0 && since(last_ckpt) >= scene.run.checkpoint_interval_s) {
                    write_checkpoint(ckpt, make_checkpoint(impact, scene, wall_before + since(t_impact)));
                    last_ckpt = Clock::now();
                    last_ckpt_time_s = impact.status().time_s;
                    log_debug("run: checkpoint " + ckpt + " at t = " + format_sig(last_ckpt_time_s, 6) + " s");
                }
            }
        } catch (const NumericalError& e) {
            progress.finish();
            if (last_ckpt_time_s >= 0.0)
                throw NumericalError(std::string(e.what()) + ". The last checkpoint (t = " + format_sig(last_ckpt_time_s, 6) +
                                     " s) is kept: " + ckpt);
            throw;
        }
        progress.update(true);
    }
    const double impact_wall = since(t_impact);
    const sim::ImpactStatus& st = impact.status();

    RunFile rf;
    rf.scene = scene;
    rf.bed = bed.bed;
    rf.grains = impact.grain_field();
    rf.snapshots = impact.snapshots();
    rf.trajectory = impact.trajectory();
    const double r_p = 0.5 * scene.projectile.diameter_m;
    const morphology::FateDecision fate = morphology::classify_fate(*rf.trajectory, r_p, sim::to_string(st.projectile_end));
    rf.fate = fate.classification();
    const morphology::CraterAnalysis crater = analyze_run(rf, out);
    rf.elevation = crater.map;
    rf.crater_metrics = crater.metrics();
    rf.crater_class = crater.classification();

    const sim::SolverStats ss = impact.solver().stats();
    const double wall_total = wall_before + impact_wall;
    rf.run_metrics = {
        {"impact_speed_m_s", d.impact_speed_m_s},
        {"fall_height_m", d.fall_height_m},
        {"froude", d.froude},
        {"spin_nu", d.spin_nu},
        {"simulated_time_s", st.time_s},
        {"steps", static_cast<double>(st.steps)},
        {"dt_s", scene.run.dt_s},
        {"grain_count", static_cast<double>(impact.grain_count())},
        {"bed_phi", bed.measurement.phi},
        {"launch_gap_m", impact.launch().gap_m},
        {"wall_time_s", wall_total},
        {"threads", static_cast<double>(impact.solver().threads())},
        {"particle_steps_per_s", impact_wall > 0.0 ? static_cast<double>(st.steps - steps0) *
                                                         static_cast<double>(impact.solver().particles().size()) / impact_wall
                                                   : 0.0},
        {"max_overlap_fraction", ss.max_overlap_fraction},
        {"full_rebuilds", static_cast<double>(ss.full_rebuilds)},
        {"max_grain_speed_end_m_s", st.max_grain_speed_m_s},
        {"max_region_grain_speed_end_m_s", st.max_region_grain_speed_m_s},
        {"rest_region_m", impact.rest_region_m()},
        {"stragglers", static_cast<double>(st.stragglers)},
        {"straggler_max_speed_m_s", st.straggler_max_speed_m_s},
        {"straggler_mean_radius_m", st.straggler_mean_radius_m},
    };
    if (scene.run.sleeping) {
        const std::vector<double>& awake = impact.awake_grains();
        double sum = 0.0, peak = 0.0;
        for (double a : awake) {
            sum += a;
            peak = std::max(peak, a);
        }
        const double n = static_cast<double>(impact.grain_count());
        rf.run_metrics.emplace_back("awake_fraction_mean", awake.empty() ? 0.0 : sum / static_cast<double>(awake.size()) / n);
        rf.run_metrics.emplace_back("awake_fraction_peak", peak / n);
        rf.run_metrics.emplace_back("wakes", static_cast<double>(ss.wakes));
        rf.run_metrics.emplace_back("sleeps", static_cast<double>(ss.sleeps));
        const std::vector<double>& listed = impact.listed_grains();
        double listed_sum = 0.0;
        for (double a : listed) listed_sum += a;
        rf.run_metrics.emplace_back("listed_fraction_mean", listed.empty() ? 0.0 : listed_sum / static_cast<double>(listed.size()) / n);
        rf.run_series = {{"awake_grains", awake}, {"awake_time_s", impact.awake_time_s()}, {"listed_grains", listed}};  // name order, as read back
    }
    rf.run_notes = {
        {"end_reason", sim::to_string(st.projectile_end)},
        {"run_end", sim::to_string(st.run_end)},
        {"spin_sense", d.spin_sense},
        {"bed_file", bed.path},
        {"scene_file", scene_name},
    };
    if (st.projectile_end == sim::ImpactEnd::TimeCap || st.run_end == sim::ImpactEnd::TimeCap)
        log_warn("run: the time cap run.end_time_s = " + format_sig(scene.run.end_time_s, 4) +
                 " s came first: the projectile or the bed was still moving (raise it to run to rest)");
    // How close the crater and the projectile (in the bed) came to the wall band.
    const double wall_r = 0.5 * scene.bed.diameter_m, band = kWallBandDiameters * scene.grains.mean_diameter_m();
    double projectile_reach = 0.0, crater_reach = 0.0;
    for (Eigen::Index k = 0; k < rf.trajectory->position_m.cols(); ++k) {
        const Eigen::Vector3d x = rf.trajectory->position_m.col(k);
        if (x.y() + r_p >= 0.0) projectile_reach = std::max(projectile_reach, std::hypot(x.x(), x.z()) + r_p);
    }
    if (crater.crater.status == morphology::CraterStatus::Found) {
        const auto& m = crater.crater.metrics;
        crater_reach = std::hypot(m.centroid_x_m, m.centroid_z_m) + 0.5 * std::max(m.l_x_m, m.l_z_m);
        if (m.touches_no_data) crater_reach = std::max(crater_reach, wall_r);
    }
    rf.run_metrics.emplace_back("projectile_wall_clearance_m", wall_r - projectile_reach);
    rf.run_metrics.emplace_back("crater_wall_clearance_m", crater.crater.status == morphology::CraterStatus::Found ? wall_r - crater_reach : wall_r);
    const double reach = std::max(projectile_reach, crater_reach);
    if (reach > wall_r - band || st.reached_wall_in_bed) {
        const double margin = std::max(scene.bed.wall_margin_diameters * scene.grains.mean_diameter_m(), band);
        const double suggest = std::ceil((2.0 * (std::max(reach, wall_r) + margin)) / kBedSizeStep_m - 1e-9) * kBedSizeStep_m;
        rf.run_metrics.emplace_back("suggested_bed_diameter_m", suggest);
        log_warn(std::string("run: the ") + (crater_reach >= projectile_reach ? "crater" : "projectile (in the bed)") +
                 " reached the wall band (within " + format_sig(band, 3) + " m of the container wall): the bed is too small "
                 "for this impact and the wall may have shaped it; use bed.diameter_m = " + format_sig(suggest, 4) +
                 (scene.bed.diameter_auto ? " (or raise bed.wall_margin_diameters)" : "") + " or more");
    }
    if (st.stragglers > 0)
        log_info("run: " + std::to_string(st.stragglers) + " grain(s) still moving outside the rest region (within " +
                 format_sig(impact.rest_region_m(), 3) + " m of the projectile's path), up to " +
                 format_sig(st.straggler_max_speed_m_s, 3) + " m/s, on average " + format_sig(st.straggler_mean_radius_m, 3) +
                 " m from the container's axis: not waited for (they do not reach the crater)");
    write_run_file(out, rf);
    std::error_code ec;
    std::filesystem::remove(ckpt, ec);

    Report report;
    report.add("scene_file", scene_name);
    report.add("run_file", out);
    report.add("bed_file", bed.path);
    report.add("bed_cached", bed.cached);
    report.add("grain_count", static_cast<std::int64_t>(impact.grain_count()));
    report.add("end_reason", sim::to_string(st.projectile_end));
    report.add("run_end", sim::to_string(st.run_end));
    report.add("simulated_time_s", st.time_s);
    report.add("wall_time_s", wall_total);
    report.add("fate", fate.classification().label);
    report.add("fate_margin", fate.margin);
    report.add("delta_x_over_dp", fate.features.delta_x_m / scene.projectile.diameter_m);
    report.add("delta_y_over_dp", fate.features.delta_y_m / scene.projectile.diameter_m);
    report.add("delta_z_over_dp", fate.features.delta_z_m / scene.projectile.diameter_m);
    report.add("crater_class", rf.crater_class->label);
    report.add("crater_margin", rf.crater_class->margin);
    Report& cm = report.child("crater");
    for (const auto& [k, v] : rf.crater_metrics) cm.add(k, v);
    report.child("fate_features") = morphology::fate_report(fate);
    report.child("derived") = derived_report(d);

    int rc = 0;
    Report* images_written = nullptr;
    if (!o.no_render) {
        Report& images = report.child("images");
        images_written = &images;
        render::ViewOptions vo;
        vo.width = vo.height = 1024;
        const auto view = [&](const char* v, const char* plane) {
            try {
                render_view(rf, out, v, plane, vo, "", images);
            } catch (const InputError& e) {
                log_warn(std::string("run: no ") + v + " view: " + e.what());
            } catch (const RenderError& e) {
                log_error(std::string("run: ") + v + " view: " + e.what());
                rc = 1;
            }
        };
        view("top", "top");
        view("oblique", "top");
        view("trajectory", "top");
        view("trajectory", "side");
        if (crater.crater.status == morphology::CraterStatus::Found) view("outline", "top");
        if (!rf.snapshots.empty()) view("snapshots", "top");
    }
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
    } else {
        std::printf("run file:   %s\n", out.c_str());
        std::printf("ended:      %s (run: %s) at t = %s s after %s of wall time\n", sim::to_string(st.projectile_end),
                    sim::to_string(st.run_end), format_sig(st.time_s, 4).c_str(), clock_text(wall_total).c_str());
        std::printf("fate:       %s (margin %s); delta/D_p = (%s, %s, %s)\n", fate.classification().label.c_str(),
                    format_sig(fate.margin, 2).c_str(), format_sig(fate.features.delta_x_m / scene.projectile.diameter_m, 3).c_str(),
                    format_sig(fate.features.delta_y_m / scene.projectile.diameter_m, 3).c_str(),
                    format_sig(fate.features.delta_z_m / scene.projectile.diameter_m, 3).c_str());
        std::printf("crater:     %s (margin %s)", rf.crater_class->label.c_str(), format_sig(rf.crater_class->margin, 2).c_str());
        if (crater.crater.status == morphology::CraterStatus::Found) {
            const auto& m = crater.crater.metrics;
            std::printf(": L_x = %s mm, L_z = %s mm, L_x/L_z = %s, D_eq = %s mm (area-equivalent %s mm), depth = %s mm",
                        format_sig(m.l_x_m * 1e3, 3).c_str(), format_sig(m.l_z_m * 1e3, 3).c_str(),
                        format_sig(m.aspect_ratio, 3).c_str(), format_sig(m.d_eq_m * 1e3, 3).c_str(),
                        format_sig(m.d_area_m * 1e3, 3).c_str(), format_sig(m.max_depth_m * 1e3, 3).c_str());
        } else {
            std::printf(": %s", crater.crater.message.c_str());
        }
        std::printf("\n");
        if (images_written != nullptr)
            for (const auto& [view, entry] : images_written->entries())
                if (const auto* sub = std::get_if<std::unique_ptr<Report>>(&entry))
                    std::printf("image:      %s\n", std::get<std::string>((*sub)->entries().front().second).c_str());
    }
    return rc;
}

}  // namespace

void add_run_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<RunOptions>();
    CLI::App* sub = cli.add_subcommand(
        "run", "The main job: prepare (or reuse) the scene's bed, launch the projectile, run the impact to rest, "
               "classify the projectile's fate and the crater, render the standard views; one run file");
    sub->add_option("scene", o->scene_path, "Scene file (TOML); default: the embedded default scene")
        ->check(readable_file());
    sub->add_option("--out", o->out, "Run file to write (default: the scene's output.path)");
    sub->add_flag("--json", o->json, "Print the closing summary as one JSON object on stdout");
    sub->add_flag("--resume", o->resume, "Continue an interrupted run from RUN.h5.checkpoint (bit for bit)");
    sub->add_option("--cache-dir", o->cache_dir, "Bed cache folder (default: $CRATERSIM_BED_CACHE, else ~/.cache/cratersim/beds)");
    sub->add_option("--threads", o->threads, "OpenMP threads (0: all); results do not depend on it")
        ->check(CLI::Range(0, 1024));
    sub->add_option("--checkpoint-every", o->checkpoint_every_s,
                    "Wall-clock seconds between checkpoints (default: the scene's run.checkpoint_interval_s; 0: none)")
        ->check(finite_in(0.0, 1e9, "s"));
    sub->add_flag("--no-render", o->no_render, "Skip the PNG views");
    registry.push_back({sub, [o] { return run(*o); }});
}

int run_default_job()
{
    return run(RunOptions{});
}

}  // namespace cratersim::app
