// SPDX-License-Identifier: MIT
#include "pipeline/sweep.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <toml++/toml.h>

#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/output_file.h"
#include "io/checkpoint.h"
#include "io/run_file.h"
#include "io/table.h"
#include "pipeline/bed_cache.h"
#include "pipeline/detail/sweep_file.h"

namespace cratersim::pipeline {

namespace {

namespace fs = std::filesystem;

using detail::at_line;
using detail::axis_values;
using detail::csv_field;
using detail::in_file_order;
using detail::number_text;
using detail::split_key;
using detail::value_text;

/// A [[case]]'s own scene file (instead of the sweep's base scene for that case).
constexpr const char* kCaseSceneKey = "scene";
/// A [[case]]'s free text for the summary (its `label` column: the paper's label, say).
constexpr const char* kCaseLabelKey = "label";
/// Keys of a [[case]] that are not scene keys.
bool case_only_key(const std::string& key) { return key == kCaseSceneKey || key == kCaseLabelKey; }

/// A case's scene file: the base included, the case's keys by section, the run file named.
std::string case_scene_text(const SweepPlan& plan, const SweepCase& c, const std::string& include)
{
    std::string t = "# Sweep " + plan.path + ", " + c.name + ": " + c.label() + " (written by cratersim sweep)\n";
    t += "include = [\"" + include + "\"]\n";
    std::vector<std::string> sections;
    for (const auto& [key, value] : c.settings) {
        if (case_only_key(key)) continue;  // the included scene itself, the summary's label
        const std::string s = split_key(key, plan.path).first;
        if (std::find(sections.begin(), sections.end(), s) == sections.end()) sections.push_back(s);
    }
    for (const std::string& s : sections) {
        t += "\n[" + s + "]\n";
        for (const auto& [key, value] : c.settings)
            if (!case_only_key(key) && split_key(key, plan.path).first == s)
                t += split_key(key, plan.path).second + " = " + value + "\n";
        if (s == "output") t += "path = \"" + c.run_path + "\"\n";  // a table is opened once
    }
    if (std::find(sections.begin(), sections.end(), "output") == sections.end())
        t += "\n[output]\npath = \"" + c.run_path + "\"\n";
    return t;
}

std::string failed_path(const SweepCase& c) { return c.run_path + ".failed"; }

std::string read_text(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

constexpr const char* kFailedSeparator = "\n--- scene ---\n";

/// The reason a case failed, when its failure note is for this scene; empty otherwise.
std::string failure_of(const SweepCase& c)
{
    if (!fs::exists(failed_path(c))) return {};
    const std::string t = read_text(failed_path(c));
    const auto sep = t.find(kFailedSeparator);
    if (sep == std::string::npos || t.substr(sep + std::strlen(kFailedSeparator)) != c.scene_text) return {};
    return t.substr(0, sep);
}

/// True when the case's run file exists, reads, and holds the case's scene.
bool complete(const SweepCase& c, io::RunFile* out = nullptr)
{
    if (!fs::exists(c.run_path)) return false;
    try {
        io::RunFile rf = io::read_run_file(c.run_path);
        if (result_scene_toml(rf.scene) != result_scene_toml(c.scene)) return false;
        if (out) *out = std::move(rf);
        return true;
    } catch (const InputError& e) {
        log_warn("sweep: " + c.run_path + " is unreadable (" + e.what() + "): the case runs again");
        return false;
    }
}

/// True when the case has a checkpoint of its own scene (one left by an edited sweep file is
/// not resumed: the case starts afresh and replaces it).
bool resumable(const SweepCase& c)
{
    const std::string ckpt = io::checkpoint_path(c.run_path);
    if (!fs::exists(ckpt)) return false;
    try {
        const io::Checkpoint k = io::read_checkpoint(ckpt);
        if (result_scene_toml(load_scene_text(k.scene_toml, ckpt + ":scene")) == result_scene_toml(c.scene))
            return true;
        log_warn("sweep: " + ckpt + " holds another scene than " + c.scene_path + ": the case starts afresh");
    } catch (const InputError& e) {
        log_warn("sweep: " + ckpt + " cannot be resumed (" + e.what() + "): the case starts afresh");
    }
    return false;
}

std::string num(double v) { return std::isfinite(v) ? number_text(v) : std::string(); }

}  // namespace

std::string SweepCase::label() const
{
    std::string s;
    for (const auto& [key, value] : settings) {
        if (!s.empty()) s += ", ";
        s += key.substr(key.rfind('.') + 1) + " = " + value;
    }
    return s.empty() ? "the base scene" : s;
}

namespace {

SweepPlan plan_from_table(const toml::table& root, const std::string& path, const std::string& out_dir);

}  // namespace

SweepPlan load_sweep(const std::string& path, const std::string& out_dir)
{
    try {
        return plan_from_table(toml::parse_file(path), path, out_dir);
    } catch (const toml::parse_error& e) {
        throw InputError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
    }
}

SweepPlan load_sweep_text(const std::string& text, const std::string& path, const std::string& out_dir)
{
    try {
        return plan_from_table(toml::parse(text, path), path, out_dir);
    } catch (const toml::parse_error& e) {
        throw InputError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
    }
}

namespace {

SweepPlan plan_from_table(const toml::table& root, const std::string& path, const std::string& out_dir)
{
    SweepPlan plan;
    plan.path = path;
    plan.out_dir = out_dir;
    for (const auto& [k, n] : root)
        if (k != "scene" && k != "axes" && k != "case")
            throw InputError(at_line(path, n) + ": unknown key \"" + std::string(k.str()) +
                             "\" (a sweep has scene, [axes] or [[case]])");
    // A scene file named in the sweep (relative to it), as the absolute path a case includes.
    const auto scene_file = [&](const toml::node& s, const std::string& where, const char* what) {
        if (!s.is_string()) throw InputError(where + ": give the " + what + "'s file name");
        const std::string name = s.as_string()->get();
        fs::path f = name;
        if (f.is_relative()) f = fs::path(path).parent_path() / f;
        if (!fs::is_regular_file(f)) throw InputError(where + " = \"" + name + "\": no such file (" + f.string() + ")");
        std::string abs = fs::absolute(f).lexically_normal().string();
        if (abs.find_first_of("\"\\") != std::string::npos)
            throw InputError(where + ": a path with quotes or backslashes");
        return abs;
    };
    std::string include = "scenes/default.toml";  // the embedded default scene
    if (const toml::node* s = root.get("scene")) {
        include = scene_file(*s, at_line(path, *s) + ": scene", "base scene");
        plan.base_scene = s->as_string()->get();
    }
    const toml::node* axes = root.get("axes");
    const toml::node* table = root.get("case");
    if (axes && table) throw InputError(path + ": give [axes] (a cross product) or [[case]] (a table), not both");
    if (!axes && !table) throw InputError(path + ": nothing to vary: give [axes] or [[case]] tables");

    std::vector<std::vector<std::pair<std::string, std::string>>> settings;
    std::vector<std::string> includes;  // per case: the base scene, or the case's own
    if (axes) {
        if (!axes->is_table()) throw InputError(at_line(path, *axes) + ": axes: give a table [axes]");
        std::vector<std::pair<std::string, std::vector<std::string>>> ax;
        for (const auto& [key, node] : in_file_order(*axes->as_table())) {
            split_key(key, at_line(path, *node) + ": [axes]");
            ax.emplace_back(key, axis_values(key, *node, path));
            plan.keys.push_back(key);
        }
        if (ax.empty()) throw InputError(at_line(path, *axes) + ": [axes] is empty");
        std::size_t n = 1;
        for (const auto& a : ax) {
            n *= a.second.size();
            if (n > 100000) throw InputError(path + ": [axes] make more than 100000 cases");
        }
        for (std::size_t k = 0; k < n; ++k) {
            std::vector<std::pair<std::string, std::string>> c;
            std::size_t rest = k, stride = n;
            for (const auto& [key, values] : ax) {
                stride /= values.size();
                c.emplace_back(key, values[rest / stride]);
                rest %= stride;
            }
            settings.push_back(std::move(c));
            includes.push_back(include);
        }
    } else {
        const toml::array* cases = table->as_array();
        if (!cases || !cases->is_array_of_tables() || cases->empty())
            throw InputError(at_line(path, *table) + ": case: give [[case]] tables");
        for (const toml::node& t : *cases) {
            std::vector<std::pair<std::string, std::string>> c;
            std::string own = include;
            for (const auto& [key, node] : in_file_order(*t.as_table())) {
                const std::string where = at_line(path, *node) + ": [[case]] \"" + key + "\"";
                if (key == kCaseSceneKey)  // this case's scene file, in place of the base scene
                    own = scene_file(*node, at_line(path, *node) + ": [[case]] scene", "case's scene");
                else if (key == kCaseLabelKey) {
                    if (!node->is_string()) throw InputError(where + ": give the label as a string");
                } else split_key(key, where);
                c.emplace_back(key, value_text(*node, where));
                if (std::find(plan.keys.begin(), plan.keys.end(), key) == plan.keys.end()) plan.keys.push_back(key);
            }
            settings.push_back(std::move(c));
            includes.push_back(own);
        }
    }
    const fs::path dir = fs::absolute(out_dir).lexically_normal();
    if (dir.string().find_first_of("\"\\") != std::string::npos)
        throw InputError("--out " + out_dir + ": a folder with quotes or backslashes in its path");
    for (std::size_t k = 0; k < settings.size(); ++k) {
        SweepCase c;
        c.index = k + 1;
        char name[32];
        std::snprintf(name, sizeof name, "case-%04zu", c.index);
        c.name = name;
        c.settings = std::move(settings[k]);
        c.scene_path = (dir / "cases" / (c.name + ".toml")).string();
        c.run_path = (dir / "runs" / (c.name + ".h5")).string();
        c.scene_text = case_scene_text(plan, c, includes[k]);
        try {
            c.scene = load_scene_text(c.scene_text, c.scene_path);
        } catch (const InputError& e) {
            throw InputError(path + ": " + c.name + " (" + c.label() + "): " + e.what());
        }
        plan.cases.push_back(std::move(c));
    }
    return plan;
}

}  // namespace

namespace {

/// The summary's columns before the crater metrics: the case, its varied keys, then what every
/// case has.
std::vector<std::string> leading_columns(const SweepPlan& plan)
{
    std::vector<std::string> head{"case", "status"};
    head.insert(head.end(), plan.keys.begin(), plan.keys.end());
    for (const char* k : {"alpha_deg",
                          "speed_m_s",
                          "fall_height_m",
                          "froude",
                          "spin_nu",
                          "spin_sense",
                          "packing_fraction",
                          "bed_seed",
                          "bed_diameter_m",
                          "bed_height_m",
                          "sleeping",
                          "dt_s",
                          "projectile_diameter_m",
                          "projectile_density_kg_m3",
                          "grain_density_kg_m3",
                          "repose_mu",
                          "uehara_prefactor",
                          "spin_axis",
                          "spin_x_rad_s",
                          "spin_y_rad_s",
                          "spin_z_rad_s",
                          "grain_count",
                          "bed_phi",
                          "fate",
                          "fate_margin",
                          "crater_class",
                          "crater_margin",
                          "delta_x_over_dp",
                          "delta_y_over_dp",
                          "delta_z_over_dp",
                          "penetration_depth_m",
                          "total_drop_m"})
        head.emplace_back(k);
    return head;
}

/// One case's row: the leading columns, then the crater metrics and the rest by name.
struct CaseRow {
    std::vector<std::string> leading;
    Metrics crater;  ///< in the run file's order
    std::map<std::string, std::string> tail;  ///< end_reason, simulated_time_s, wall_time_s, steps, ..., error
};

CaseRow case_row(const SweepPlan& plan, const SweepCase& c)
{
    CaseRow out;
    std::vector<std::string>& row = out.leading;
    row.push_back(c.name);
    io::RunFile rf;
    const bool ok = complete(c, &rf);
    const std::string why = ok ? std::string() : failure_of(c);
    row.push_back(ok ? "done" : why.empty() ? "pending" : "failed");
    for (const std::string& k : plan.keys) {
        std::string v;
        for (const auto& [key, value] : c.settings)
            if (key == k) v = value.size() >= 2 && value.front() == '"' ? value.substr(1, value.size() - 2) : value;
        row.push_back(v);
    }
    const Scene& s = c.scene;
    const SceneDerived d = derive(s);
    row.insert(row.end(),
               {num(s.impact.alpha_deg), num(d.impact_speed_m_s), num(d.fall_height_m), num(d.froude), num(d.spin_nu),
                d.spin_sense, num(s.bed.packing_fraction), std::to_string(s.run.seed), num(s.bed.diameter_m),
                num(s.bed.height_m), s.run.sleeping ? "true" : "false", num(s.run.dt_s)});
    // The Uehara et al. law (paper eq. 4) as D_c = k H^(1/4): k = 0.90 (rho_p / (rho mu_rep^2))^(1/4) D_p^(3/4).
    const double mu_rep = std::tan(s.bed.repose_angle_deg * std::numbers::pi / 180.0);
    const double rho_p = s.projectile_material().density_kg_m3, rho_g = s.grain_material().density_kg_m3;
    const double k_uehara =
        0.90 * std::pow(rho_p / (rho_g * mu_rep * mu_rep), 0.25) * std::pow(s.projectile.diameter_m, 0.75);
    row.insert(row.end(),
               {num(s.projectile.diameter_m), num(rho_p), num(rho_g), num(mu_rep), num(k_uehara),
                to_string(s.impact.spin.axis), num(d.spin_rad_s[0]), num(d.spin_rad_s[1]), num(d.spin_rad_s[2])});
    if (!ok) {
        row.resize(row.size() + 11);
        if (!why.empty()) out.tail["error"] = why;
        return out;
    }
    row.insert(row.end(),
               {num(metric(rf.run_metrics, "grain_count")), num(metric(rf.run_metrics, "bed_phi")),
                rf.fate ? rf.fate->label : "", rf.fate ? num(rf.fate->margin) : "",
                rf.crater_class ? rf.crater_class->label : "", rf.crater_class ? num(rf.crater_class->margin) : ""});
    const Metrics none;
    const Metrics& ff = rf.fate ? rf.fate->features : none;
    for (const char* k : {"delta_x_over_dp", "delta_y_over_dp", "delta_z_over_dp"}) row.push_back(num(metric(ff, k)));
    // delta_y of the paper: how far the projectile went down from first contact (y points down,
    // docs/frame.md); H = h + delta_y.
    const double penetration = metric(ff, "delta_y_over_dp") * s.projectile.diameter_m;
    row.push_back(num(penetration));
    row.push_back(num(d.fall_height_m + penetration));
    out.crater = rf.crater_metrics;
    out.tail["end_reason"] = io::run_note(rf, "end_reason");
    out.tail["simulated_time_s"] = num(metric(rf.run_metrics, "simulated_time_s"));
    out.tail["wall_time_s"] = num(metric(rf.run_metrics, "wall_time_s"));
    // What a speed-accuracy study (pipeline/study.h) weighs: the work done and where a method fails.
    const double steps = metric(rf.run_metrics, "steps");
    out.tail["steps"] = num(steps);
    out.tail["particle_steps"] = num(steps * metric(rf.run_metrics, "grain_count"));
    out.tail["awake_fraction_mean"] = num(metric(rf.run_metrics, "awake_fraction_mean"));
    out.tail["held_grains"] = num(metric(rf.run_metrics, "held_grains"));
    out.tail["live_diameter_m"] = num(metric(rf.run_metrics, "live_diameter_m"));
    out.tail["live_height_m"] = num(metric(rf.run_metrics, "live_height_m"));
    out.tail["live_clearance_m"] = num(metric(rf.run_metrics, "live_clearance_m"));
    out.tail["live_growths"] = num(metric(rf.run_metrics, "live_growths"));
    out.tail["max_overlap_fraction"] = num(metric(rf.run_metrics, "max_overlap_fraction"));
    out.tail["projectile_wall_clearance_m"] = num(metric(rf.run_metrics, "projectile_wall_clearance_m"));
    out.tail["crater_wall_clearance_m"] = num(metric(rf.run_metrics, "crater_wall_clearance_m"));
    out.tail["suggested_bed_diameter_m"] = num(metric(rf.run_metrics, "suggested_bed_diameter_m"));
    out.tail["grain_diameter_m"] = num(s.grains.mean_diameter_m());
    out.tail["map_cell_size_m"] = rf.elevation ? num(rf.elevation->cell_size_m) : "";
    return out;
}

/// Writes DIR/summary.csv; `rows[k]` caches case k's row (filled here where empty: a case's run
/// file is read once, not at every summary).
std::string write_summary(const SweepPlan& plan, std::vector<std::optional<CaseRow>>& rows)
{
    rows.resize(plan.cases.size());
    std::vector<std::string> crater_keys;
    for (std::size_t k = 0; k < plan.cases.size(); ++k) {
        if (!rows[k]) rows[k] = case_row(plan, plan.cases[k]);
        for (const auto& [name, v] : rows[k]->crater)
            if (std::find(crater_keys.begin(), crater_keys.end(), name) == crater_keys.end())
                crater_keys.push_back(name);
    }
    std::vector<std::string> head = leading_columns(plan);
    head.insert(head.end(), crater_keys.begin(), crater_keys.end());
    const std::vector<std::string> tail{"end_reason",
                                        "simulated_time_s",
                                        "wall_time_s",
                                        "steps",
                                        "particle_steps",
                                        "awake_fraction_mean",
                                        "held_grains",
                                        "live_diameter_m",
                                        "live_height_m",
                                        "live_clearance_m",
                                        "live_growths",
                                        "max_overlap_fraction",
                                        "projectile_wall_clearance_m",
                                        "crater_wall_clearance_m",
                                        "suggested_bed_diameter_m",
                                        "grain_diameter_m",
                                        "map_cell_size_m",
                                        "error"};
    head.insert(head.end(), tail.begin(), tail.end());
    std::string csv;
    io::TextTable table;
    table.columns = head;
    const auto line = [&csv](const std::vector<std::string>& fields) {
        for (std::size_t k = 0; k < fields.size(); ++k) csv += (k ? "," : "") + csv_field(fields[k]);
        csv += "\n";
    };
    line(head);
    for (const auto& r : rows) {
        std::vector<std::string> fields = r->leading;
        for (const std::string& name : crater_keys) fields.push_back(num(metric(r->crater, name)));
        for (const std::string& name : tail) {
            const auto it = r->tail.find(name);
            fields.push_back(it == r->tail.end() ? std::string() : it->second);
        }
        line(fields);
        table.rows.push_back(std::move(fields));
    }
    const std::string path = (fs::path(plan.out_dir) / "summary.csv").string();
    write_text_atomically(path, csv);
    io::write_table_h5((fs::path(plan.out_dir) / "summary.h5").string(), "summary", table,
                       "cratersim sweep " + plan.path + ": one row per case, the columns of summary.csv");
    return path;
}

}  // namespace

std::string write_sweep_summary(const SweepPlan& plan)
{
    std::vector<std::optional<CaseRow>> rows;
    return write_summary(plan, rows);
}

struct SummaryWriter::Rows {
    std::vector<std::optional<CaseRow>> rows;
};

SummaryWriter::SummaryWriter(const SweepPlan& plan) : plan_(plan), rows_(std::make_unique<Rows>()) {}
SummaryWriter::~SummaryWriter() = default;

void SummaryWriter::changed(std::size_t k)
{
    if (k < rows_->rows.size()) rows_->rows[k].reset();
}

std::string SummaryWriter::write() { return write_summary(plan_, rows_->rows); }

void prepare_sweep_folder(const SweepPlan& plan)
{
    std::error_code ec;
    for (const char* sub : {"cases", "runs"}) {
        fs::create_directories(fs::path(plan.out_dir) / sub, ec);
        if (ec) throw IoError("sweep: cannot create " + (fs::path(plan.out_dir) / sub).string() + ": " + ec.message());
    }
    for (const SweepCase& c : plan.cases)
        if (read_text(c.scene_path) != c.scene_text) write_text_atomically(c.scene_path, c.scene_text);
}

std::string case_state(const SweepPlan& plan, std::size_t k, std::string* why)
{
    const SweepCase& c = plan.cases.at(k);
    if (complete(c)) return "done";
    const std::string f = failure_of(c);
    if (why) *why = f;
    return f.empty() ? "pending" : "failed";
}

SweepState sweep_state(const SweepPlan& plan)
{
    SweepState st;
    for (std::size_t k = 0; k < plan.cases.size(); ++k) {
        const std::string state = case_state(plan, k);
        if (state == "pending") st.pending.push_back(k);
        else ++(state == "done" ? st.done : st.failed);
    }
    return st;
}

std::vector<std::size_t> pending_cases(const SweepPlan& plan) { return sweep_state(plan).pending; }

CaseOutcome run_sweep_case(const SweepPlan& plan, std::size_t k, const SweepOptions& o, SweepObserver& observer,
                           std::string* why)
{
    const SweepCase& c = plan.cases.at(k);
    if (complete(c)) return CaseOutcome::Done;
    Scene s = c.scene;
    if (o.threads >= 0) s.run.threads = o.threads;
    JobOptions jo;
    jo.out = c.run_path;
    jo.scene_name = c.scene_path;
    jo.cache_dir = o.cache_dir;
    jo.resume = resumable(c);
    jo.render = o.render;
    const auto fail = [&](const std::string& what) {
        write_text_atomically(failed_path(c), what + kFailedSeparator + c.scene_text);
        if (why) *why = what;
        return CaseOutcome::Failed;
    };
    try {
        const JobResult jr = run_impact(s, jo, observer);
        if (jr.outcome == JobOutcome::Interrupted) return CaseOutcome::Interrupted;
        if (why) *why = jr.run.fate ? jr.run.fate->label + " / " + jr.run.crater_class->label : "";
        return CaseOutcome::Done;
    } catch (const NumericalError& e) {
        return fail(e.what());
    } catch (const InputError& e) {
        return fail(e.what());
    }
}

CaseQueue::CaseQueue(const SweepPlan& plan, std::vector<std::size_t> pending, const std::string& cache_dir)
    : pending_(std::move(pending)), bed_(plan.cases.size())
{
    const std::string dir = cache_dir.empty() ? default_bed_cache_dir() : cache_dir;
    for (std::size_t k : pending_) {
        try {
            bed_[k] = bed_cache_file(plan.cases[k].scene, dir);
        } catch (const InputError&) {
            bed_[k].clear();  // the case fails at once when it runs, and prepares nothing
        }
    }
}

std::optional<std::size_t> CaseQueue::next()
{
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
        const std::size_t k = *it;
        bool waits = false;
        if (!bed_[k].empty() && !fs::exists(bed_[k]))
            for (std::size_t f : in_flight_) waits = waits || bed_[f] == bed_[k];
        if (waits) continue;
        pending_.erase(it);
        in_flight_.push_back(k);
        return k;
    }
    return std::nullopt;
}

void CaseQueue::finished(std::size_t k)
{
    in_flight_.erase(std::remove(in_flight_.begin(), in_flight_.end(), k), in_flight_.end());
}

namespace {

/// Starts `argv` with its output appended to `log`; the child dies with this process (it is
/// killed if the sweep is: a restarted sweep never meets a case still running from before).
pid_t spawn_job(const std::vector<std::string>& argv, const std::string& log)
{
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw IoError("sweep: cannot open " + log + ": " + std::strerror(errno));
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid == 0) {  // only async-signal-safe calls until exec
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (::getppid() != parent) ::_exit(127);
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
        ::execv(args[0], args.data());
        ::_exit(127);
    }
    const int err = errno;
    ::close(fd);
    if (pid < 0) throw IoError(std::string("sweep: cannot start a job: ") + std::strerror(err));
    return pid;
}

std::string exit_text(int status)
{
    if (WIFSIGNALED(status)) return "was killed by signal " + std::to_string(WTERMSIG(status));
    return "ended with exit code " + std::to_string(WEXITSTATUS(status));
}

/// The parallel sweep: `o.jobs` child processes at a time.
void run_jobs(const SweepPlan& plan, std::vector<std::size_t> pending, const SweepOptions& o, SweepObserver& observer,
              SweepResult& r, std::vector<std::optional<CaseRow>>& rows)
{
    const std::string program = o.program.empty() ? fs::read_symlink("/proc/self/exe").string() : o.program;
    CaseQueue queue(plan, std::move(pending), o.cache_dir);
    struct Job {
        pid_t pid;
        std::size_t k;
        std::chrono::steady_clock::time_point t0;
    };
    std::vector<Job> jobs;
    bool stopping = false;
    while (true) {
        if (!stopping && observer.stop_requested()) {
            stopping = true;
            r.interrupted = true;
            for (const Job& j : jobs) ::kill(j.pid, SIGTERM);  // each checkpoints its case
        }
        while (!stopping && jobs.size() < static_cast<std::size_t>(o.jobs)) {
            const auto k = queue.next();
            if (!k) break;
            const SweepCase& c = plan.cases[*k];
            std::vector<std::string> argv{
                program, "sweep", plan.path, "--out", plan.out_dir, "--case", std::to_string(c.index)};
            if (o.threads >= 0) argv.insert(argv.end(), {"--threads", std::to_string(o.threads)});
            if (!o.cache_dir.empty()) argv.insert(argv.end(), {"--cache-dir", o.cache_dir});
            if (o.render) argv.emplace_back("--render");
            observer.case_started(c, r.done + r.failed, r.total);
            jobs.push_back({spawn_job(argv, c.run_path.substr(0, c.run_path.size() - 3) + ".log"), *k,
                            std::chrono::steady_clock::now()});
            ++r.ran;
        }
        if (jobs.empty()) break;
        bool reaped = false;
        for (auto it = jobs.begin(); it != jobs.end();) {
            int status = 0;
            const pid_t p = ::waitpid(it->pid, &status, WNOHANG);
            if (p == 0 || (p < 0 && errno == EINTR)) {
                ++it;
                continue;
            }
            reaped = true;
            const SweepCase& c = plan.cases[it->k];
            const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->t0).count();
            std::string why;
            const std::string state = case_state(plan, it->k, &why);
            queue.finished(it->k);
            rows[it->k].reset();
            if (state == "done") {
                ++r.done;
                observer.case_ended(c, "done", "", wall);
            } else if (state == "failed") {
                ++r.failed;
                observer.case_ended(c, "failed", why, wall);
            } else if (p > 0 && WIFEXITED(status) && WEXITSTATUS(status) == 130) {
                observer.case_ended(c, "interrupted", "in its checkpoint", wall);
            } else {
                ++r.lost;
                observer.case_ended(c, "lost",
                                    "its process " + (p < 0 ? std::string("vanished") : exit_text(status)) + " (see " +
                                        c.run_path.substr(0, c.run_path.size() - 3) + ".log); it runs again next time",
                                    wall);
            }
            it = jobs.erase(it);
            r.summary_path = write_summary(plan, rows);
        }
        if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
}

}  // namespace

int available_cores()
{
    cpu_set_t set;
    CPU_ZERO(&set);
    if (::sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
    return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

SweepOptions resolve_jobs(const SweepOptions& o, std::size_t pending)
{
    SweepOptions r = o;
    if (o.jobs > 0) return r;
    const int cores = available_cores();
    if (o.threads > 0) r.jobs = std::max(1, cores / o.threads);
    else if (o.threads == 0) r.jobs = 1;
    else r.jobs = static_cast<int>(std::clamp<std::size_t>(pending, 1, static_cast<std::size_t>(cores)));
    if (r.jobs > 1 && o.threads < 0) r.threads = std::max(1, cores / r.jobs);
    return r;
}

SweepResult run_sweep(const SweepPlan& plan, const SweepOptions& o, SweepObserver& observer)
{
    SweepResult r;
    r.total = plan.cases.size();
    prepare_sweep_folder(plan);
    std::vector<std::optional<CaseRow>> rows(plan.cases.size());
    const SweepState st = sweep_state(plan);
    const std::vector<std::size_t>& pending = st.pending;
    r.done = st.done;
    r.failed = st.failed;
    const SweepOptions jo = resolve_jobs(o, pending.size());
    r.jobs = jo.jobs;
    r.threads = jo.threads;
    if (jo.jobs > 1 && !pending.empty()) {
        run_jobs(plan, pending, jo, observer, r, rows);
        r.summary_path = write_summary(plan, rows);
        return r;
    }
    for (std::size_t k : pending) {
        const SweepCase& c = plan.cases[k];
        observer.case_started(c, r.done + r.failed, r.total);
        const auto t0 = std::chrono::steady_clock::now();
        ++r.ran;
        std::string why;
        const CaseOutcome out = run_sweep_case(plan, k, o, observer, &why);
        if (out == CaseOutcome::Interrupted) {
            r.interrupted = true;
            break;
        }
        ++(out == CaseOutcome::Done ? r.done : r.failed);
        observer.case_ended(c, out == CaseOutcome::Done ? "done" : "failed", why,
                            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        rows[k].reset();  // its state changed
        r.summary_path = write_summary(plan, rows);
    }
    r.summary_path = write_summary(plan, rows);
    return r;
}

}  // namespace cratersim::pipeline
