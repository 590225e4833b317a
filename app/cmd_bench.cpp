// SPDX-License-Identifier: MIT
// `cratersim bench`: throughput of the DEM step on a settled bed (paper's materials and contact
// model), at several thread counts. Speed is reported, never asserted.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "app/command.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/output_file.h"
#include "core/report.h"
#include "core/scene.h"
#include "io/checkpoint.h"
#include "pipeline/bed_cache.h"
#include "pipeline/progress.h"
#include "render/chart.h"
#include "sim/bed.h"
#include "sim/impact.h"
#include "sim/solver.h"
#include "sim/state_archive.h"

namespace cratersim::app {

namespace {

struct BenchOptions {
    bool json = false;
    std::size_t grains = 100000;
    std::uint64_t steps = 500;
    std::string threads_list = "1,2";
    std::string bed_cache;  // settled bed file (read if present, else written)
    std::string liggghts_dir;  // write bed.data and bench.vars there for the LIGGGHTS deck
    double settle_time_s = 0.15;  // simulated settling cap
    std::string moving_fractions;  // with sleeping grains: step cost against the awake fraction
    std::string chart_path;  // with --moving-fraction: that as a PNG chart
    std::string impact_scene;  // --impact: time this scene's impact instead of the bench bed
    std::string checkpoint;  // --checkpoint: time the run saved there, from where it stopped
    std::string cache_dir;  // --impact, --checkpoint: bed cache folder (empty: default_bed_cache_dir())
};

/// The bench bed: the default scene's grains in a cylinder as wide as the bed is high.
struct BenchBed {
    Scene scene;
    double radius_m = 0.0;
    double floor_y_m = 0.0;
};

BenchBed bench_bed(std::size_t grains)
{
    BenchBed b;
    b.scene = load_default_scene();
    const double v = static_cast<double>(grains) * b.scene.grains.mean_volume_m3() / 0.6;
    b.radius_m = std::cbrt(v / std::numbers::pi);
    b.floor_y_m = b.radius_m;  // floor at depth R, bed roughly from y = 0 down to y = R
    b.scene.bed.diameter_m = 2.0 * b.radius_m;
    b.scene.bed.height_m = b.floor_y_m;
    return b;
}

constexpr char kCacheMagic[8] = {'C', 'R', 'B', 'E', 'D', '0', '0', '1'};

bool read_cache(const std::string& path, std::size_t n, sim::Particles& p)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    char magic[8];
    std::uint64_t count = 0;
    in.read(magic, 8);
    in.read(reinterpret_cast<char*>(&count), sizeof count);
    if (!in || std::string(magic, 8) != std::string(kCacheMagic, 8) || count != n) return false;
    std::vector<double> rec(4 * n);
    in.read(reinterpret_cast<char*>(rec.data()), static_cast<std::streamsize>(rec.size() * sizeof(double)));
    if (!in) return false;
    std::vector<sim::Sphere> s(n);
    const double rho = load_default_scene().grain_material().density_kg_m3;
    for (std::size_t i = 0; i < n; ++i)
        s[i] = sim::Sphere{
            {rec[4 * i], rec[4 * i + 1], rec[4 * i + 2]}, {0, 0, 0}, {0, 0, 0}, rec[4 * i + 3], rho, sim::kGrainType};
    p = sim::Particles{};
    p.append(s);
    return true;
}

void write_cache(const std::string& path, const sim::Particles& p)
{
    std::ofstream out(path + ".tmp", std::ios::binary);
    const std::uint64_t n = p.size();
    out.write(kCacheMagic, 8);
    out.write(reinterpret_cast<const char*>(&n), sizeof n);
    for (std::size_t i = 0; i < p.size(); ++i) {
        const double rec[4] = {p.position_m(0, static_cast<Eigen::Index>(i)),
                               p.position_m(1, static_cast<Eigen::Index>(i)),
                               p.position_m(2, static_cast<Eigen::Index>(i)), p.radius_m[i]};
        out.write(reinterpret_cast<const char*>(rec), sizeof rec);
    }
    out.close();
    if (!out || std::rename((path + ".tmp").c_str(), path.c_str()) != 0) throw IoError("cannot write " + path);
}

/// One line of a LIGGGHTS `read_data` Atoms section (atom_style granular: id type diameter density
/// x y z) for body i of `p`.
void write_liggghts_atom(std::ostream& out, std::uint64_t atom_id, int type, const sim::Particles& p, std::size_t i)
{
    const auto c = static_cast<Eigen::Index>(i);
    out << atom_id << " " << type << " " << 2.0 * p.radius_m[i] << " "
        << p.mass_kg[i] / (4.0 / 3.0 * std::numbers::pi * std::pow(p.radius_m[i], 3)) << " " << p.position_m(0, c)
        << " " << p.position_m(1, c) << " " << p.position_m(2, c) << "\n";
}

/// LIGGGHTS `read_data` file (atom_style granular: id type diameter density x y z), grains type 1.
void write_liggghts_data(const std::string& dir, const BenchBed& b, const sim::Particles& p)
{
    const std::string path = dir + "/bed.data";
    std::ofstream out(path);
    double top = 0.0;
    for (Eigen::Index i = 0; i < p.position_m.cols(); ++i) top = std::min(top, p.position_m(1, i));
    const double r = b.radius_m * 1.001;
    out << "LIGGGHTS data file: cratersim bench bed, " << p.size() << " grains\n\n";
    out << p.size() << " atoms\n2 atom types\n\n";
    out.precision(17);
    out << -r << " " << r << " xlo xhi\n"
        << top - 0.01 << " " << b.floor_y_m + 0.001 << " ylo yhi\n"
        << -r << " " << r << " zlo zhi\n\nAtoms\n\n";
    for (std::size_t i = 0; i < p.size(); ++i) write_liggghts_atom(out, i + 1, 1, p, i);
    std::ofstream vars(dir + "/bench.vars");
    vars.precision(17);
    vars << "variable floor equal " << b.floor_y_m << "\nvariable radius equal " << b.radius_m << "\nvariable dt equal "
         << b.scene.run.dt_s << "\n";
    if (!out || !vars) throw IoError("cannot write LIGGGHTS data in " + dir);
}

/// The impact for LIGGGHTS (bench/impact.in): every body of `p` (grains type 1, the projectile,
/// id `projectile_id`, type 2; type 3 is the walls' steel) with its velocity and spin, and impact.vars
/// (container, dt, the projectile's id).
void write_liggghts_impact(const std::string& dir, const Scene& scene, const sim::Particles& p,
                           std::uint64_t projectile_id)
{
    const std::string path = dir + "/impact.data";
    std::ofstream out(path);
    const double r = 0.5 * scene.bed.diameter_m * 1.001;
    double top = 0.0;
    for (Eigen::Index i = 0; i < p.position_m.cols(); ++i)
        top = std::min(top, p.position_m(1, i) - p.radius_m[static_cast<std::size_t>(i)]);
    out << "LIGGGHTS data file: cratersim bench --impact, " << p.size() - 1 << " grains and the projectile\n\n";
    out << p.size() << " atoms\n3 atom types\n\n";
    out.precision(17);
    out << -r << " " << r << " xlo xhi\n"
        << top - 0.01 << " " << scene.bed.height_m + 0.001 << " ylo yhi\n"
        << -r << " " << r << " zlo zhi\n\nAtoms\n\n";
    // Atom ids from 1 in our id order (the projectile last).
    for (std::size_t i = 0; i < p.size(); ++i)
        write_liggghts_atom(out, p.id[i] + 1, p.id[i] == projectile_id ? 2 : 1, p, i);
    out << "\nVelocities\n\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        out << p.id[i] + 1 << " " << p.velocity_m_s(0, c) << " " << p.velocity_m_s(1, c) << " " << p.velocity_m_s(2, c)
            << " " << p.angular_velocity_rad_s(0, c) << " " << p.angular_velocity_rad_s(1, c) << " "
            << p.angular_velocity_rad_s(2, c) << "\n";
    }
    std::ofstream vars(dir + "/impact.vars");
    vars.precision(17);
    vars << "variable floor equal " << scene.bed.height_m << "\nvariable radius equal " << 0.5 * scene.bed.diameter_m
         << "\nvariable dt equal " << scene.run.dt_s << "\nvariable projectile equal " << projectile_id + 1 << "\n";
    if (!out || !vars) throw IoError("cannot write LIGGGHTS data in " + dir);
}

/// `--impact SCENE`: the scene's impact from its launch (the projectile half a grain above the
/// surface), on its bed from the bed cache (prepared when missing), as `cratersim run` builds it;
/// one trajectory interval of warm-up, then --steps steps timed at each thread count.
/// `--checkpoint FILE`: the same from the state an interrupted run saved (its scene, its bed from
/// the cache), so that a real moment of a long run (a paper case's settling) can be timed.
int bench_impact(const BenchOptions& o, const std::vector<int>& threads)
{
    std::optional<io::Checkpoint> ckpt;
    if (!o.checkpoint.empty()) ckpt = io::read_checkpoint(o.checkpoint);
    const std::string what = ckpt ? o.checkpoint : o.impact_scene;
    Scene scene = ckpt ? load_scene_text(ckpt->scene_toml, o.checkpoint + ":scene") : load_scene(o.impact_scene);
    pipeline::StderrProgress progress;  // the bed's preparation, when it is not cached
    const pipeline::CachedBed bed =
        pipeline::prepare_or_load_bed(scene, o.cache_dir.empty() ? pipeline::default_bed_cache_dir() : o.cache_dir,
                                      [&](const sim::BedProgress& p) { progress.bed_progress(p); });
    const auto every = static_cast<std::uint64_t>(scene.run.trajectory_every_steps);
    const std::uint64_t samples = std::max<std::uint64_t>(1, (o.steps + every - 1) / every);
    const std::size_t bodies = bed.bed.size() + 1;
    Report r;
    if (ckpt) r.add("checkpoint", o.checkpoint);
    else r.add("scene", o.impact_scene);
    r.add("grains", static_cast<std::int64_t>(bed.bed.size()));
    r.add("bed_from_cache", bed.cached);
    r.add("dt_s", scene.run.dt_s);
    r.add("sleeping", scene.run.sleeping);
    r.add("hold_far_bed", scene.run.hold_far_bed);
    Report& rate = r.child("particle_steps_per_s");
    Report& step_rate = r.child("steps_per_s");
    Report& awake = r.child("awake_fraction_mean");
    Report& listed = r.child("listed_fraction_mean");
    Report& rebuilds = r.child("full_rebuilds");
    Report& speed = r.child("projectile_speed_end_m_s");
    // The projectile's speed after the warm-up and each trajectory interval, at the first thread
    // count (the others give the same bits): where two codes' runs of this impact part
    // (bench/run_liggghts_comparison.sh --impact puts LIGGGHTS's beside it).
    std::vector<double> series_steps, series_speed;
    std::int64_t steps_run = 0;
    for (std::size_t k = 0; k < threads.size(); ++k) {
        scene.run.threads = threads[k];
        sim::ImpactRun run(scene, bed.bed);
        if (ckpt) {
            sim::StateReader in(ckpt->payload.data(), ckpt->payload.size(), o.checkpoint);
            run.load(in);
            if (k == 0) r.add("start_time_s", run.status().time_s);
        }
        if (k == 0 && !o.liggghts_dir.empty())
            write_liggghts_impact(o.liggghts_dir, scene, run.solver().particles(), run.grain_count());
        run.advance(1);  // warm-up: the projectile's lists at size, caches warm
        const std::uint64_t s0 = run.status().steps;
        const std::uint64_t rebuilds0 = run.solver().stats().full_rebuilds;
        double awake_sum = 0.0, listed_sum = 0.0;
        const auto t0 = std::chrono::steady_clock::now();
        // The run's own sample of the projectile's speed, taken after each interval.
        if (k == 0) {
            series_steps.push_back(static_cast<double>(s0));
            series_speed.push_back(run.status().projectile_speed_m_s);
        }
        for (std::uint64_t q = 0; q < samples && !run.finished(); ++q) {
            run.advance(1);
            if (k == 0) {
                series_steps.push_back(static_cast<double>(run.status().steps));
                series_speed.push_back(run.status().projectile_speed_m_s);
            }
            const sim::SolverStats st = run.solver().stats();
            const double awake_now = static_cast<double>(scene.run.sleeping ? st.awake_grains : bed.bed.size());
            awake_sum += awake_now;
            listed_sum += awake_now + static_cast<double>(st.listed_sleepers);
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const std::uint64_t steps = run.status().steps - s0;
        if (run.finished())
            throw InputError(what + ": the impact ended after " + std::to_string(steps) +
                             " timed steps: ask for fewer --steps");
        steps_run = static_cast<std::int64_t>(steps);
        const double ps = static_cast<double>(bodies) * static_cast<double>(steps) / wall;
        const std::string key = "threads_" + std::to_string(threads[k]);
        rate.add(key, ps);
        step_rate.add(key, static_cast<double>(steps) / wall);
        awake.add(key, awake_sum / static_cast<double>(samples) / static_cast<double>(bed.bed.size()));
        listed.add(key, listed_sum / static_cast<double>(samples) / static_cast<double>(bed.bed.size()));
        rebuilds.add(key, static_cast<std::int64_t>(run.solver().stats().full_rebuilds - rebuilds0));
        speed.add(key, run.status().projectile_speed_m_s);
        log_info("bench: impact, " + std::to_string(threads[k]) + " thread(s): " + std::to_string(ps) +
                 " particle-steps/s over " + std::to_string(steps) + " steps");
    }
    r.add("steps", steps_run);
    Report& series = r.child("projectile_speed_series");
    series.add("steps", series_steps);  // steps since the launch
    series.add("speed_m_s", series_speed);
    if (o.json) std::fputs(r.to_json().c_str(), stdout);
    else std::fputs(r.to_text().c_str(), stdout);
    return 0;
}

std::vector<int> parse_threads(const std::string& s)
{
    std::vector<int> out;
    std::stringstream in(s);
    std::string item;
    while (std::getline(in, item, ',')) {
        const int t = std::atoi(item.c_str());
        if (t < 1) throw InputError("--threads-list: '" + item + "' is not a thread count >= 1");
        out.push_back(t);
    }
    if (out.empty()) throw InputError("--threads-list is empty");
    return out;
}

std::vector<double> parse_fractions(const std::string& s)
{
    std::vector<double> out;
    std::stringstream in(s);
    std::string item;
    while (std::getline(in, item, ',')) {
        char* end = nullptr;
        const double f = std::strtod(item.c_str(), &end);
        if (end == item.c_str() || *end != '\0' || !(f > 0.0 && f <= 1.0))
            throw InputError("--moving-fraction: '" + item + "' is not a fraction in (0, 1]");
        out.push_back(f);
    }
    if (out.empty()) throw InputError("--moving-fraction is empty");
    return out;
}

/// Step cost against the number of awake grains, with sleeping grains (sim/README.md): the grains
/// nearest the middle of the surface, a fraction F of the bed, are awake (at rest, so awake for the
/// hold time and pushing no sleeper), the rest asleep. Each fraction's steps are timed against the
/// same bed all awake without sleeping, run just before; the awake count is measured while they run.
void bench_moving(const BenchOptions& o, const BenchBed& b, const sim::Particles& bed, const sim::SolverConfig& config,
                  int threads, Report& r)
{
    const std::vector<double> fractions = parse_fractions(o.moving_fractions);
    const std::size_t n = bed.size();
    // Grains by distance from the middle of the surface.
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) {
        return bed.position_m.col(static_cast<Eigen::Index>(a)).squaredNorm() <
               bed.position_m.col(static_cast<Eigen::Index>(c)).squaredNorm();
    });
    std::uint64_t rebuilds = 0;
    auto timed = [&](const sim::SolverConfig& c, const sim::Particles& p, double& awake_mean, double& listed_mean) {
        sim::Solver s(c, p);
        s.step(20);
        const std::uint64_t r0 = s.stats().full_rebuilds;
        double awake = 0.0, listed = 0.0;
        int samples = 0;
        s.on_step(
            [&](sim::Solver& sv) {
                awake += static_cast<double>(sv.awake_grains());
                listed += static_cast<double>(sv.neighbor_lists().active_count());
                ++samples;
            },
            10);
        const auto t0 = std::chrono::steady_clock::now();
        s.step(o.steps);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        awake_mean = awake / std::max(samples, 1) / static_cast<double>(n);
        listed_mean = listed / std::max(samples, 1) / static_cast<double>(n);
        rebuilds = s.stats().full_rebuilds - r0;
        return wall / static_cast<double>(o.steps);
    };
    sim::SolverConfig all = config;
    all.threads = threads;
    double a0 = 0.0, l0 = 0.0;
    sim::SolverConfig sleeping = all;
    sleeping.sleep = sim::scene_sleep_settings(b.scene);
    sleeping.sleep.enabled = true;
    Report& m = r.child("moving_fraction");
    m.add("threads", threads);
    m.add("sleep_speed_m_s", sleeping.sleep.speed_m_s);
    m.add("sleep_hold_s", sleeping.sleep.hold_s);
    std::vector<double> target, awake, listed, cost, ratio, versus_ideal;
    for (const double f : fractions) {
        sim::Particles p = bed;
        const auto moving = static_cast<std::size_t>(std::llround(f * static_cast<double>(n)));
        for (std::size_t k = 0; k < n; ++k) {
            const std::size_t i = order[k];
            if (k >= moving) p.asleep[i] = 2;  // asleep, wake reference taken at its first evaluation
        }
        // The all-awake reference just before each fraction: the machine's speed drifts.
        const double all_step = timed(all, p, a0, l0);
        double am = 0.0, lm = 0.0;
        const double step = timed(sleeping, p, am, lm);
        target.push_back(f);
        awake.push_back(am);
        listed.push_back(lm);
        cost.push_back(step);
        ratio.push_back(step / all_step);
        versus_ideal.push_back(am > 0.0 ? step / all_step / am : 0.0);
        log_info("bench: moving " + format_sig(f, 3) + ": awake " + format_sig(am, 3) + ", listed " +
                 format_sig(lm, 3) + ", step cost " + format_sig(step / all_step, 3) + " x the all-awake step (" +
                 format_sig(step / all_step / std::max(am, 1e-12), 3) + " x the awake fraction), " +
                 std::to_string(rebuilds) + " rebuilds");
    }
    m.add("target_fraction", target);
    m.add("awake_fraction", awake);
    m.add("listed_fraction", listed);
    m.add("step_s", cost);
    m.add("cost_ratio", ratio);
    m.add("cost_over_awake_fraction", versus_ideal);
    if (!o.chart_path.empty()) {
        render::Chart c;
        c.title = "Step cost with sleeping grains (" + std::to_string(n) + " grains, " + std::to_string(threads) +
                  " thread" + (threads == 1 ? "" : "s") + ")";
        c.x_label = "awake grains / all grains";
        c.y_label = "step time / all-awake step time";
        c.log_x = c.log_y = true;
        c.legend = render::Chart::Legend::BottomRight;  // below the lines, which rise to the right
        render::ChartSeries measured{"measured (cratersim bench --moving-fraction)", awake, ratio,
                                     render::ChartSeries::Style::LinesAndPoints};
        std::vector<double> ends{std::min(1e-2, *std::min_element(awake.begin(), awake.end())), 1.0};
        render::ChartSeries ideal{"proportional: cost = awake fraction", ends, ends, render::ChartSeries::Style::Line};
        render::ChartSeries bound{
            "target bound: 2 x awake fraction", ends, {2.0 * ends[0], 2.0}, render::ChartSeries::Style::DashedLine};
        c.series = {measured, ideal, bound};
        render::write_chart_png(c, o.chart_path);
        log_info("bench: chart written to " + o.chart_path);
    }
}

int bench(const BenchOptions& o)
{
    if (!o.chart_path.empty()) {
        if (o.moving_fractions.empty())
            throw InputError("--chart needs --moving-fraction (it draws the step cost against it)");
        check_output_file(o.chart_path, "--chart");
    }
    const std::vector<int> threads = parse_threads(o.threads_list);
    if (!o.impact_scene.empty() || !o.checkpoint.empty()) {
        if (!o.impact_scene.empty() && !o.checkpoint.empty())
            throw InputError("--impact and --checkpoint do not go together (a checkpoint holds its scene)");
        if (!o.moving_fractions.empty())
            throw InputError(std::string(o.checkpoint.empty() ? "--impact" : "--checkpoint") +
                             " and --moving-fraction do not go together");
        if (!o.checkpoint.empty() && !o.liggghts_dir.empty())
            throw InputError("--write-liggghts-data goes with --impact or the bench bed, not --checkpoint");
        return bench_impact(o, threads);
    }
    if (o.grains < 10) throw InputError("--grains must be >= 10");
    BenchBed b = bench_bed(o.grains);
    sim::SolverConfig config = sim::scene_solver_config(b.scene);
    sim::Particles bed;
    double settle_wall_s = 0.0, settle_sim_s = 0.0;
    bool settled = true;
    const bool cached = !o.bed_cache.empty() && read_cache(o.bed_cache, o.grains, bed);
    if (!cached) {
        sim::PackingSpec ps;
        ps.container_radius_m = b.radius_m;
        ps.floor_y_m = b.floor_y_m;
        ps.grain_count = o.grains;
        ps.diameters_m = b.scene.grains.diameters_m;
        ps.number_weights = b.scene.grains.number_weights;
        ps.density_kg_m3 = b.scene.grain_material().density_kg_m3;
        ps.seed = b.scene.run.seed;
        bed.append(sim::lattice_packing(ps));
        // Settle at 0.17 T_R (inside the validated range) to save time; timing uses the scene's dt.
        sim::SolverConfig sc = config;
        sc.dt_s = 5e-6;
        sc.threads = *std::max_element(threads.begin(), threads.end());
        const auto t0 = std::chrono::steady_clock::now();
        sim::Solver s(sc, bed);
        const sim::SettleResult r = sim::settle(s, b.scene.bed.settle_kinetic_energy_j * 100.0, o.settle_time_s, 1000);
        settle_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        settle_sim_s = r.time_s;
        settled = r.settled;
        bed = s.particles();
        for (Eigen::Index i = 0; i < bed.velocity_m_s.cols(); ++i) {
            bed.velocity_m_s.col(i).setZero();
            bed.angular_velocity_rad_s.col(i).setZero();
        }
        if (!o.bed_cache.empty()) write_cache(o.bed_cache, bed);
        log_info("bench: bed of " + std::to_string(o.grains) + " grains settled in " + std::to_string(settle_wall_s) +
                 " s");
    }
    if (!o.liggghts_dir.empty()) write_liggghts_data(o.liggghts_dir, b, bed);

    Report r;
    r.add("grains", static_cast<std::int64_t>(o.grains));
    r.add("steps", static_cast<std::int64_t>(o.steps));
    r.add("dt_s", config.dt_s);
    r.add("contact_model", describe(config.contacts.model()));
    r.add("bed_from_cache", cached);
    r.add("settle_wall_s", settle_wall_s);
    r.add("settle_simulated_s", settle_sim_s);
    r.add("settled", settled);
    Report& rate = r.child("particle_steps_per_s");
    Report& rebuild = r.child("neighbor_rebuild_fraction");
    double bytes_per_grain = 0.0, contacts_per_grain = 0.0;
    for (const int t : threads) {
        sim::SolverConfig c = config;
        c.threads = t;
        sim::Solver s(c, bed);
        s.step(20);  // warm-up: lists at size, caches warm
        const auto before = s.stats();
        const auto t0 = std::chrono::steady_clock::now();
        s.step(o.steps);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const auto after = s.stats();
        const double ps = static_cast<double>(o.grains) * static_cast<double>(o.steps) / wall;
        rate.add("threads_" + std::to_string(t), ps);
        rebuild.add("threads_" + std::to_string(t),
                    static_cast<double>(after.full_rebuilds - before.full_rebuilds) / static_cast<double>(o.steps));
        bytes_per_grain = static_cast<double>(s.memory_bytes()) / static_cast<double>(o.grains);
        contacts_per_grain = static_cast<double>(s.neighbor_lists().pair_j.size()) / static_cast<double>(o.grains);
        log_info("bench: " + std::to_string(t) + " thread(s): " + std::to_string(ps) + " particle-steps/s");
    }
    r.add("bytes_per_grain", bytes_per_grain);
    r.add("neighbor_pairs_per_grain", contacts_per_grain);
    if (!o.moving_fractions.empty()) bench_moving(o, b, bed, config, threads.front(), r);
    if (o.json) std::fputs(r.to_json().c_str(), stdout);
    else std::fputs(r.to_text().c_str(), stdout);
    return 0;
}

}  // namespace

void add_bench_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<BenchOptions>();
    CLI::App* sub =
        cli.add_subcommand("bench",
                           "Time the DEM step on a settled bed (paper's materials, Hertz-Mindlin + rolling friction): "
                           "particle-steps per second per thread count, memory per grain, neighbour rebuild fraction");
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    sub->add_option("--grains", o->grains, "Grains in the bed")->capture_default_str();
    sub->add_option("--steps", o->steps, "Timed steps per thread count")->capture_default_str();
    sub->add_option("--threads-list", o->threads_list, "Thread counts, comma-separated")->capture_default_str();
    sub->add_option("--bed-cache", o->bed_cache, "Settled-bed file: read if it holds --grains grains, else written");
    sub->add_option("--write-liggghts-data", o->liggghts_dir,
                    "Write the bed as a LIGGGHTS data file (bed.data, bench.vars) into this folder")
        ->check(CLI::ExistingDirectory);
    sub->add_option("--settle-time", o->settle_time_s, "Simulated settling time cap, in s")->capture_default_str();
    sub->add_option("--moving-fraction", o->moving_fractions,
                    "With sleeping grains: step cost against the awake fraction, for these fractions of the bed "
                    "set moving (comma-separated, e.g. 0.01,0.05,0.2,1); the first thread count of --threads-list");
    sub->add_option("--chart", o->chart_path,
                    "With --moving-fraction: draw the step cost against the awake fraction "
                    "into this PNG file");
    sub->add_option("--impact", o->impact_scene,
                    "Time this scene's impact instead (its bed from the bed cache, prepared if missing): the "
                    "first --steps steps after the launch; with --write-liggghts-data, the impact for "
                    "bench/impact.in (impact.data, impact.vars)")
        ->check(CLI::ExistingFile);
    sub->add_option("--checkpoint", o->checkpoint,
                    "Time the run saved in this checkpoint (RUN.h5.checkpoint of an interrupted or running "
                    "`cratersim run`) from where it stands: its scene, its bed from the bed cache, --steps steps")
        ->check(CLI::ExistingFile);
    sub->add_option("--cache-dir", o->cache_dir,
                    "With --impact or --checkpoint: bed cache folder (default: $CRATERSIM_BED_CACHE, else "
                    "~/.cache/cratersim/beds)");
    registry.push_back({sub, [o] { return bench(*o); }});
}

}  // namespace cratersim::app
