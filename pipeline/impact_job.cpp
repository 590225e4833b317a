// SPDX-License-Identifier: MIT
#include "pipeline/impact_job.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/output_file.h"
#include "core/version.h"
#include "io/checkpoint.h"
#include "pipeline/run_analysis.h"
#include "pipeline/run_views.h"

namespace cratersim::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

io::Checkpoint make_checkpoint(const sim::ImpactRun& run, const Scene& scene, double wall_s)
{
    io::Checkpoint c;
    c.program_version = kVersion;
    c.git_hash = kGitHash;
    c.scene_toml = to_toml(scene);
    c.threads = run.solver().threads();
    c.wall_time_s = wall_s;
    sim::StateWriter w(c.payload);
    run.save(w);
    return c;
}

/// Refuses, before any work, a run file that could not be written.
void check_run_output(const std::string& out)
{
    namespace fs = std::filesystem;
    if (out.empty()) throw InputError("run: no run file given (output.path or --out)");
    check_output_file(out, "--out");  // a link loop, read-only, not writable: before the run
    const fs::path folder = fs::path(out).parent_path();
    if (!folder.empty() && !fs::is_directory(folder))
        throw InputError("--out " + out + ": folder " + folder.string() + " does not exist");
    if (fs::is_directory(out)) throw InputError("--out " + out + ": is a folder; give a file name (RUN.h5)");
}

/// The checkpoint to resume from, checked against the scene; nothing when not resuming.
std::optional<io::Checkpoint> checkpoint_to_resume(const Scene& scene, const JobOptions& o, const std::string& ckpt)
{
    if (!o.resume) {
        if (std::filesystem::exists(ckpt))
            log_warn("run: " + ckpt +
                     " is left from an interrupted run; starting afresh (cratersim run --resume continues it)");
        return std::nullopt;
    }
    io::Checkpoint c = io::read_checkpoint(ckpt);
    const Scene stored = load_scene_text(c.scene_toml, ckpt + ":scene");
    if (result_scene_toml(stored) != result_scene_toml(scene))
        throw InputError(ckpt + ": was written for another scene than " + o.scene_name +
                         " (only run.threads and run.checkpoint_interval_s may differ)");
    if (c.git_hash != kGitHash)
        log_warn("run: " + ckpt + " was written by cratersim " + c.program_version + " (" + c.git_hash + "), this is " +
                 kVersion + " (" + kGitHash +
                 "): the result matches an uninterrupted run of that build only if the physics code is the same");
    return c;
}

/// The sleeping-grain figures of a run: awake fraction (mean, peak), wakes, sleeps, the listed
/// fraction, and the awake and listed counts over time.
void add_sleep_figures(const sim::ImpactRun& impact, const sim::SolverStats& ss, io::RunFile& rf)
{
    const double n = static_cast<double>(impact.grain_count());
    const auto mean = [n](const std::vector<double>& v) {
        double sum = 0.0;
        for (double a : v) sum += a;
        return v.empty() ? 0.0 : sum / static_cast<double>(v.size()) / n;
    };
    const std::vector<double>& awake = impact.awake_grains();
    const double peak = awake.empty() ? 0.0 : *std::max_element(awake.begin(), awake.end());
    rf.run_metrics.emplace_back("awake_fraction_mean", mean(awake));
    rf.run_metrics.emplace_back("awake_fraction_peak", peak / n);
    rf.run_metrics.emplace_back("wakes", static_cast<double>(ss.wakes));
    rf.run_metrics.emplace_back("sleeps", static_cast<double>(ss.sleeps));
    rf.run_metrics.emplace_back("listed_fraction_mean", mean(impact.listed_grains()));
    rf.run_metrics.emplace_back("held_grains", static_cast<double>(impact.held_grains()));
    if (!impact.live_growths().empty()) {
        rf.run_metrics.emplace_back("live_growths", static_cast<double>(impact.live_growths().size()));
        rf.run_metrics.emplace_back("released_grains", static_cast<double>(impact.released_grains()));
    }
    // Name order, as read back.
    rf.run_series = {
        {"awake_grains", awake}, {"awake_time_s", impact.awake_time_s()}, {"listed_grains", impact.listed_grains()}};
}

/// How far the projectile (while in the bed) and the crater reach from (cx, cz), horizontally, and
/// how deep the projectile's bottom went.
struct Reach {
    double projectile_m = 0.0, crater_m = 0.0, depth_m = 0.0;
    bool crater_found = false;
};
Reach reach_from(const Scene& scene, const morphology::CraterAnalysis& crater, const io::RunFile& rf, double cx,
                 double cz)
{
    Reach r;
    const double r_p = 0.5 * scene.projectile.diameter_m;
    for (Eigen::Index k = 0; k < rf.trajectory->position_m.cols(); ++k) {
        const Eigen::Vector3d x = rf.trajectory->position_m.col(k);
        if (x.y() + r_p < 0.0) continue;  // above the surface
        r.projectile_m = std::max(r.projectile_m, std::hypot(x.x() - cx, x.z() - cz) + r_p);
        r.depth_m = std::max(r.depth_m, x.y() + r_p);
    }
    r.crater_found = crater.crater.status == morphology::CraterStatus::Found;
    if (r.crater_found) {
        const auto& m = crater.crater.metrics;
        r.crater_m = std::hypot(m.centroid_x_m - cx, m.centroid_z_m - cz) + 0.5 * std::max(m.l_x_m, m.l_z_m);
    }
    return r;
}

/// How close the crater and the projectile (in the bed) came to the container wall; past the wall
/// band, a warning with the bed diameter to use (and `suggested_bed_diameter_m` in the run file).
void check_wall_band(const Scene& scene, const sim::ImpactStatus& st, const morphology::CraterAnalysis& crater,
                     io::RunFile& rf)
{
    const double wall_r = 0.5 * scene.bed.diameter_m, band = kWallBandDiameters * scene.grains.mean_diameter_m();
    const Reach r = reach_from(scene, crater, rf, 0.0, 0.0);
    const double projectile_reach = r.projectile_m;
    const double crater_reach =
        r.crater_found && crater.crater.metrics.touches_no_data ? std::max(r.crater_m, wall_r) : r.crater_m;
    rf.run_metrics.emplace_back("projectile_wall_clearance_m", wall_r - projectile_reach);
    rf.run_metrics.emplace_back("crater_wall_clearance_m", r.crater_found ? wall_r - crater_reach : wall_r);
    const double reach = std::max(projectile_reach, crater_reach);
    if (reach <= wall_r - band && !st.reached_wall_in_bed) return;
    const double margin = std::max(scene.bed.wall_margin_diameters * scene.grains.mean_diameter_m(), band);
    const double suggest = step_up_bed_size(2.0 * (std::max(reach, wall_r) + margin));
    rf.run_metrics.emplace_back("suggested_bed_diameter_m", suggest);
    log_warn(std::string("run: the ") + (crater_reach >= projectile_reach ? "crater" : "projectile (in the bed)") +
             " reached the wall band (within " + format_sig(band, 3) +
             " m of the container wall): the bed is too small "
             "for this impact and the wall may have shaped it; use bed.diameter_m = " +
             format_sig(suggest, 4) + (scene.bed.diameter_auto ? " (or raise bed.wall_margin_diameters)" : "") +
             " or more");
}

/// With a held far bed: how close the crater and the projectile (in the bed) came to the live
/// region's edge and floor (`live_clearance_m`); within the wall band of it, a warning (as
/// check_wall_band does for the container's wall).
void check_live_band(const Scene& scene, const LiveRegion& live, const morphology::CraterAnalysis& crater,
                     io::RunFile& rf)
{
    const double band = kWallBandDiameters * scene.grains.mean_diameter_m();
    const Reach r = reach_from(scene, crater, rf, live.center_m[0], live.center_m[1]);
    const double side_clear = live.radial ? 0.5 * live.diameter_m - std::max(r.projectile_m, r.crater_m) : HUGE_VAL;
    const double floor_clear = live.floor ? live.height_m - r.depth_m : HUGE_VAL;
    rf.run_metrics.emplace_back("live_diameter_m", live.diameter_m);
    rf.run_metrics.emplace_back("live_height_m", live.height_m);
    rf.run_metrics.emplace_back("live_clearance_m", std::min(side_clear, floor_clear));
    if (std::min(side_clear, floor_clear) > band) return;
    log_warn(std::string("run: the ") + (side_clear <= floor_clear ? "crater or projectile" : "projectile") +
             " reached the band of " + format_sig(band, 3) +
             " m along the held far bed (run.hold_far_bed: live region " + format_sig(live.diameter_m, 4) +
             " m across, " + format_sig(live.height_m, 4) +
             " m deep): the held grains may have shaped it; raise bed.wall_margin_diameters / "
             "bed.floor_margin_diameters (they size the live region) or set run.hold_far_bed = false");
}

/// The run file's contents after the impact: grains, trajectory, fate, crater, run figures.
io::RunFile assemble_run_file(const Scene& scene, const CachedBed& bed, const sim::ImpactRun& impact,
                              const SceneDerived& d, const JobOptions& o, double wall_total, double impact_wall,
                              std::uint64_t steps0, JobResult& result, morphology::CraterAnalysis& crater)
{
    const sim::ImpactStatus& st = impact.status();
    io::RunFile rf;
    rf.scene = scene;
    rf.bed = bed.bed;
    rf.grains = impact.grain_field();
    rf.snapshots = impact.snapshots();
    rf.trajectory = impact.trajectory();
    result.fate =
        morphology::classify_fate(*rf.trajectory, 0.5 * scene.projectile.diameter_m, sim::to_string(st.projectile_end));
    rf.fate = result.fate.classification();
    crater = analyze_run(rf, o.out);
    rf.elevation = crater.map;
    rf.crater_metrics = crater.metrics();
    rf.crater_class = crater.classification();

    const sim::SolverStats ss = impact.solver().stats();
    const double particle_steps =
        static_cast<double>(st.steps - steps0) * static_cast<double>(impact.solver().particles().size());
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
        {"particle_steps_per_s", impact_wall > 0.0 ? particle_steps / impact_wall : 0.0},
        {"max_overlap_fraction", ss.max_overlap_fraction},
        {"full_rebuilds", static_cast<double>(ss.full_rebuilds)},
        {"max_grain_speed_end_m_s", st.max_grain_speed_m_s},
        {"max_region_grain_speed_end_m_s", st.max_region_grain_speed_m_s},
        {"rest_region_m", impact.rest_region_m()},
        {"stragglers", static_cast<double>(st.stragglers)},
        {"straggler_max_speed_m_s", st.straggler_max_speed_m_s},
        {"straggler_mean_radius_m", st.straggler_mean_radius_m},
    };
    if (scene.run.sleeping) add_sleep_figures(impact, ss, rf);
    rf.run_notes = {
        {"end_reason", sim::to_string(st.projectile_end)},
        {"run_end", sim::to_string(st.run_end)},
        {"spin_sense", d.spin_sense},
        {"bed_file", bed.path},
        {"scene_file", o.scene_name},
    };
    return rf;
}

Report closing_summary(const Scene& scene, const SceneDerived& d, const CachedBed& bed, const sim::ImpactRun& impact,
                       const JobOptions& o, const JobResult& r, double wall_total)
{
    const sim::ImpactStatus& st = impact.status();
    const double dp = scene.projectile.diameter_m;
    Report report;
    report.add("scene_file", o.scene_name);
    report.add("run_file", o.out);
    report.add("bed_file", bed.path);
    report.add("bed_cached", bed.cached);
    report.add("grain_count", static_cast<std::int64_t>(impact.grain_count()));
    report.add("end_reason", sim::to_string(st.projectile_end));
    report.add("run_end", sim::to_string(st.run_end));
    report.add("simulated_time_s", st.time_s);
    report.add("wall_time_s", wall_total);
    report.add("fate", r.fate.classification().label);
    report.add("fate_margin", r.fate.margin);
    report.add("delta_x_over_dp", r.fate.features.delta_x_m / dp);
    report.add("delta_y_over_dp", r.fate.features.delta_y_m / dp);
    report.add("delta_z_over_dp", r.fate.features.delta_z_m / dp);
    report.add("crater_class", r.run.crater_class->label);
    report.add("crater_margin", r.run.crater_class->margin);
    Report& cm = report.child("crater");
    for (const auto& [k, v] : r.run.crater_metrics) cm.add(k, v);
    report.child("fate_features") = morphology::fate_report(r.fate);
    report.child("derived") = derived_report(d);
    return report;
}

/// The standard views beside the run file, described under "images" in the summary.
void render_standard_views(const io::RunFile& rf, const std::string& out, bool crater_found, JobResult& r)
{
    Report& images = r.summary.child("images");
    render::ViewOptions vo;
    vo.width = vo.height = 1024;
    const auto view = [&](const char* v, const char* plane) {
        try {
            render_view(rf, out, v, plane, vo, "", images);
        } catch (const InputError& e) {
            log_warn(std::string("run: no ") + v + " view: " + e.what());
        } catch (const RenderError& e) {
            log_error(std::string("run: ") + v + " view: " + e.what());
            ++r.render_failures;
        }
    };
    view("top", "top");
    view("oblique", "top");
    view("trajectory", "top");
    view("trajectory", "side");
    if (crater_found) view("outline", "top");
    if (!rf.snapshots.empty()) view("snapshots", "top");
    for (const auto& [name, entry] : images.entries())
        if (const auto* sub = std::get_if<std::unique_ptr<Report>>(&entry))
            r.images.push_back(std::get<std::string>((*sub)->entries().front().second));
}

}  // namespace

std::string result_scene_toml(Scene s)
{
    s.run.threads = 0;
    s.run.checkpoint_interval_s = 0.0;
    s.output.path.clear();
    return to_toml(s);
}

JobResult run_impact(Scene scene, const JobOptions& o, JobObserver& observer)
{
    check_run_output(o.out);
    scene.output.path = o.out;
    const std::string ckpt = io::checkpoint_path(o.out);
    std::optional<io::Checkpoint> resume_from = checkpoint_to_resume(scene, o, ckpt);

    const SceneDerived d = derive(scene);
    log_info("run: " + o.scene_name + ": alpha = " + format_sig(scene.impact.alpha_deg, 4) +
             " deg, V_p = " + format_sig(d.impact_speed_m_s, 4) + " m/s (h = " + format_sig(d.fall_height_m, 4) +
             " m), Fr = " + format_sig(d.froude, 4) + ", nu = " + format_sig(d.spin_nu, 4) + " (" + d.spin_sense + ")");

    if (const std::string w = container_fit_warning(scene, o.scene_name); !w.empty()) log_warn("run: " + w);

    CachedBed bed = prepare_or_load_bed(scene, o.cache_dir.empty() ? default_bed_cache_dir() : o.cache_dir,
                                        [&](const sim::BedProgress& p) { observer.bed_progress(p); });
    observer.bed_ready(bed);

    sim::ImpactRun impact(scene, bed.bed, bed.contacts);
    bed.contacts = ContactField{};  // the solver holds them now (~100 bytes a grain)
    if (impact.held_grains() > 0) {
        const LiveRegion& live = impact.live_region();
        log_info("run: the far bed is held (run.hold_far_bed): " + std::to_string(impact.held_grains()) + " of " +
                 std::to_string(impact.grain_count()) + " grains outside the live region (" +
                 format_sig(live.diameter_m, 4) + " m across" +
                 (live.floor ? ", " + format_sig(live.height_m, 4) + " m deep" : "") +
                 ", the container bed.diameter_m = height_m = \"auto\" would choose) never wake");
    } else if (far_bed_hold_needs_sleeping(scene)) {
        log_info(
            "run: nothing is held: run.hold_far_bed holds the far bed asleep and needs run.sleeping = true; "
            "all " +
            std::to_string(impact.grain_count()) + " grains are live");
    }
    double wall_before = 0.0;  // wall time of the interrupted part, when resuming
    const bool resumed = resume_from.has_value();
    if (resume_from) {
        sim::StateReader r(resume_from->payload.data(), resume_from->payload.size(), ckpt);
        impact.load(r);
        wall_before = resume_from->wall_time_s;
        resume_from.reset();
        log_info("run: resumed from " + ckpt + " at t = " + format_sig(impact.status().time_s, 6) + " s (step " +
                 std::to_string(impact.status().steps) + ")");
    }
    if (const double limit = impact.solver().config().stability.max_overlap_fraction; limit > 0.3)
        log_info("run: blow-up limit on overlaps raised to " + format_sig(limit, 3) +
                 " of the smaller radius: grains struck by this projectile can collide that hard (sim/README.md)");
    for (const auto& s : impact.solver().time_scales())
        log_debug("run: " + s.pair + ": T_R = " + format_sig(s.rayleigh_time_s, 3) + " s, Hertz time " +
                  format_sig(s.hertz_time_s, 3) + " s at V_p");
    observer.impact_started(impact, resumed);

    JobResult result;
    const auto t_impact = Clock::now();
    const std::uint64_t steps0 = impact.status().steps;
    auto last_ckpt = Clock::now();
    double last_ckpt_time_s = -1.0;
    // The wall time between checkpoints: run.checkpoint_interval_s, and at least
    // kCheckpointCostRatio times the last write (a 10^6-grain state is 300 MB: seconds to write).
    constexpr double kCheckpointCostRatio = 50.0;
    double ckpt_wait_s = scene.run.checkpoint_interval_s;
    try {
        std::size_t growths = impact.live_growths().size();
        while (!impact.finished()) {
            impact.advance(1);
            if (impact.live_growths().size() > growths) {
                growths = impact.live_growths().size();
                const sim::LiveGrowth& g = impact.live_growths().back();
                log_info("run: t = " + format_sig(g.time_s, 4) + " s: the projectile (x = " +
                         format_sig(g.projectile_m.x(), 4) + " m) went further than the live region was sized for; " +
                         "it grows to " + format_sig(g.diameter_m, 4) + " m across, " + format_sig(g.height_m, 4) +
                         " m deep, centred at x = " + format_sig(g.center_m[0], 4) + " m (" +
                         std::to_string(g.released) + " held grains released; run.grow_live_region)");
            }
            observer.impact_advanced(impact);
            if (observer.stop_requested()) {
                io::write_checkpoint(ckpt, make_checkpoint(impact, scene, wall_before + since(t_impact)));
                result.outcome = JobOutcome::Interrupted;
                result.checkpoint_path = ckpt;
                result.simulated_time_s = impact.status().time_s;
                log_warn("run: interrupted at t = " + format_sig(impact.status().time_s, 6) + " s; the state is in " +
                         ckpt + (o.resume_hint.empty() ? std::string() : ": continue with `" + o.resume_hint + "`"));
                return result;
            }
            if (scene.run.checkpoint_interval_s > 0.0 && since(last_ckpt) >= ckpt_wait_s) {
                const auto t_write = Clock::now();
                io::write_checkpoint(ckpt, make_checkpoint(impact, scene, wall_before + since(t_impact)));
                ckpt_wait_s = std::max(scene.run.checkpoint_interval_s, kCheckpointCostRatio * since(t_write));
                last_ckpt = Clock::now();
                last_ckpt_time_s = impact.status().time_s;
                observer.checkpoint_written(ckpt, last_ckpt_time_s);
            }
        }
    } catch (const NumericalError& e) {
        if (last_ckpt_time_s >= 0.0)
            throw NumericalError(std::string(e.what()) + ". The last checkpoint (t = " +
                                 format_sig(last_ckpt_time_s, 6) + " s) is kept: " + ckpt);
        throw;
    }
    observer.impact_finished(impact);
    const double impact_wall = since(t_impact);
    const double wall_total = wall_before + impact_wall;
    const sim::ImpactStatus& st = impact.status();

    morphology::CraterAnalysis crater;
    result.run = assemble_run_file(scene, bed, impact, d, o, wall_total, impact_wall, steps0, result, crater);
    const bool found = crater.crater.status == morphology::CraterStatus::Found;
    if (found) result.crater = crater.crater.metrics;
    else result.crater_message = crater.crater.message;
    if (st.projectile_end == sim::ImpactEnd::TimeCap || st.run_end == sim::ImpactEnd::TimeCap)
        log_warn("run: the time cap run.end_time_s = " + format_sig(scene.run.end_time_s, 4) +
                 " s came first: the projectile or the bed was still moving (raise it to run to rest)");
    check_wall_band(scene, st, crater, result.run);
    if (impact.held_grains() > 0) {
        if (!impact.live_growths().empty()) {
            const sim::LiveGrowth& g = impact.live_growths().back();
            log_info("run: the live region grew " + std::to_string(impact.live_growths().size()) +
                     " time(s) round the projectile (run.grow_live_region), to " + format_sig(g.diameter_m, 4) +
                     " m across, " + format_sig(g.height_m, 4) + " m deep; " +
                     std::to_string(impact.released_grains()) + " held grains released");
        }
        check_live_band(scene, impact.live_region(), crater, result.run);
    }
    if (st.stragglers > 0)
        log_info("run: " + std::to_string(st.stragglers) + " grain(s) still moving outside the rest region (within " +
                 format_sig(impact.rest_region_m(), 3) + " m of the projectile's path), up to " +
                 format_sig(st.straggler_max_speed_m_s, 3) + " m/s, on average " +
                 format_sig(st.straggler_mean_radius_m, 3) +
                 " m from the container's axis: not waited for (they do not reach the crater)");
    io::write_run_file(o.out, result.run);
    std::error_code ec;
    std::filesystem::remove(ckpt, ec);

    result.run_path = o.out;
    result.simulated_time_s = st.time_s;
    result.summary = closing_summary(scene, d, bed, impact, o, result, wall_total);
    if (o.render) render_standard_views(result.run, o.out, found, result);
    return result;
}

std::string summary_text(const JobResult& r, const Scene& scene)
{
    const double dp = scene.projectile.diameter_m;
    const io::RunFile& rf = r.run;
    const auto note = [&rf](const char* k) { return io::run_note(rf, k, "?"); };
    const double wall = metric(rf.run_metrics, "wall_time_s", 0.0);
    std::string s = "run file:   " + r.run_path + "\n";
    s += "ended:      " + note("end_reason") + " (run: " + note("run_end") +
         ") at t = " + format_sig(r.simulated_time_s, 4) + " s after " + clock_text(wall) + " of wall time\n";
    s += "fate:       " + r.fate.classification().label + " (margin " + format_sig(r.fate.margin, 2) +
         "); delta/D_p = (" + format_sig(r.fate.features.delta_x_m / dp, 3) + ", " +
         format_sig(r.fate.features.delta_y_m / dp, 3) + ", " + format_sig(r.fate.features.delta_z_m / dp, 3) + ")\n";
    s += "crater:     " + rf.crater_class->label + " (margin " + format_sig(rf.crater_class->margin, 2) + ")";
    if (r.crater) {
        const morphology::CraterMetrics& m = *r.crater;
        s += ": L_x = " + format_sig(m.l_x_m * 1e3, 3) + " mm, L_z = " + format_sig(m.l_z_m * 1e3, 3) +
             " mm, L_x/L_z = " + format_sig(m.aspect_ratio, 3) + ", D_eq = " + format_sig(m.d_eq_m * 1e3, 3) +
             " mm (grain-scale " + format_sig(m.d_eq_smooth_m * 1e3, 3) + " mm, area-equivalent " +
             format_sig(m.d_area_m * 1e3, 3) + " mm), depth = " + format_sig(m.max_depth_m * 1e3, 3) + " mm";
    } else {
        s += ": " + r.crater_message;
    }
    s += "\n";
    for (const std::string& image : r.images) s += "image:      " + image + "\n";
    return s;
}

std::string clock_text(double seconds)
{
    if (!(seconds >= 0.0) || !std::isfinite(seconds)) return "?";
    const auto t = static_cast<long>(std::lround(seconds));
    char b[32];
    if (t >= 3600) std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
    else std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
    return b;
}

std::string progress_line(const sim::ImpactRun& run, double rate, bool where)
{
    const sim::ImpactStatus& s = run.status();
    const double cap = run.end_time_s();
    const double dt = run.solver().config().dt_s;
    const double left = rate > 0.0 ? (cap - s.time_s) / dt / rate : -1.0;
    constexpr int kWidth = 20;
    const int filled = std::clamp(static_cast<int>(kWidth * s.time_s / cap), 0, kWidth);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kWidth, '.');
    char b[320];
    std::snprintf(b, sizeof b,
                  "run: [%s] t = %.4f / %.3g s  %5.0f steps/s  left <= %s  projectile %s %.3g m/s  grains <= %.3g m/s",
                  bar.c_str(), s.time_s, cap, rate, clock_text(left).c_str(),
                  s.projectile_active ? (s.contacted ? "in contact," : "flying,") : "gone,", s.projectile_speed_m_s,
                  s.max_region_grain_speed_m_s);
    std::string line = b;
    if (s.stragglers > 0) {
        std::snprintf(b, sizeof b, " (%zu stragglers <= %.3g m/s)", s.stragglers, s.straggler_max_speed_m_s);
        line += b;
    }
    if (!run.awake_grains().empty()) {
        std::snprintf(b, sizeof b, "  awake %.0f", run.awake_grains().back());
        line += b;
    }
    if (where) {
        const Eigen::Vector3d& g = s.fastest_grain_position_m;
        std::snprintf(b, sizeof b, " at (%.4f, %.4f, %.4f) m", g.x(), g.y(), g.z());
        line += b;
    }
    return line;
}

}  // namespace cratersim::pipeline
