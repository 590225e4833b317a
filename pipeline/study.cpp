// SPDX-License-Identifier: MIT
#include "pipeline/study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include "core/errors.h"
#include "core/format.h"
#include "core/output_file.h"
#include "pipeline/detail/sweep_file.h"

namespace cratersim::pipeline {

namespace {

namespace fs = std::filesystem;
using detail::at_line;
using detail::axis_values;
using detail::csv_field;
using detail::in_file_order;
using detail::split_key;
using detail::value_text;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxStudyCases = 10000;

std::vector<std::uint64_t> seed_list(const toml::node& n, const std::string& path, const std::string& key)
{
    const std::string where = at_line(path, n) + ": " + key;
    const toml::array* a = n.as_array();
    if (!a || a->empty()) throw InputError(where + ": give a list of bed seeds, e.g. [1, 2, 3]");
    std::vector<std::uint64_t> out;
    for (const toml::node& v : *a) {
        const auto i = v.value<std::int64_t>();
        if (!v.is_integer() || !i || *i < 0)
            throw InputError(where + ": seeds are integers >= 0 (run.seed of each case)");
        const auto s = static_cast<std::uint64_t>(*i);
        if (std::find(out.begin(), out.end(), s) != out.end())
            throw InputError(where + ": seed " + std::to_string(s) + " twice");
        out.push_back(s);
    }
    return out;
}

/// A table's scene keys (and `name`, when `named`), checked.
std::vector<std::pair<std::string, std::string>> scene_keys(const toml::table& t, const std::string& path,
                                                            const std::string& section, std::string* name)
{
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& [key, node] : in_file_order(t)) {
        const std::string where = at_line(path, *node) + ": " + section + " \"" + key + "\"";
        if (key == "name" && name) {
            if (!node->is_string() || node->as_string()->get().empty())
                throw InputError(where + ": give the setting's name as text");
            *name = node->as_string()->get();
            continue;
        }
        split_key(key, where);
        if (key == "run.seed")
            throw InputError(where + ": the study sets run.seed itself (give seeds or setting_seeds)");
        out.emplace_back(key, value_text(*node, where));
    }
    return out;
}

std::string settings_text(const std::vector<std::pair<std::string, std::string>>& keys)
{
    std::string t;
    for (const auto& [k, v] : keys) t += (t.empty() ? "" : "; ") + k + " = " + v;
    return t.empty() ? "(the base scene)" : t;
}

/// The texts joined by "; ".
std::string joined(const std::vector<std::string>& parts)
{
    std::string t;
    for (const std::string& p : parts) t += (t.empty() ? "" : "; ") + p;
    return t;
}

std::string num(double v) { return std::isfinite(v) ? detail::number_text(v) : std::string(); }

}  // namespace

StudyPlan load_study(const std::string& path, const std::string& out_dir)
{
    StudyPlan plan;
    plan.path = path;
    plan.out_dir = out_dir;
    toml::table root;
    try {
        root = toml::parse_file(path);
    } catch (const toml::parse_error& e) {
        throw InputError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
    }
    for (const auto& [k, n] : root)
        if (k != "scene" && k != "seeds" && k != "setting_seeds" && k != "reference" && k != "setting" && k != "vary")
            throw InputError(at_line(path, n) + ": unknown key \"" + std::string(k.str()) +
                             "\" (a study has scene, seeds, setting_seeds, [reference], [[setting]] and [vary])");
    std::string scene_line;
    if (const toml::node* s = root.get("scene")) {
        if (!s->is_string()) throw InputError(at_line(path, *s) + ": scene: give the base scene's file name");
        fs::path base = s->as_string()->get();
        if (base.is_relative()) base = fs::path(path).parent_path() / base;
        if (!fs::is_regular_file(base))
            throw InputError(at_line(path, *s) + ": scene = \"" + s->as_string()->get() + "\": no such file (" +
                             base.string() + ")");
        const std::string abs = fs::absolute(base).lexically_normal().string();
        if (abs.find_first_of("\"\\\n") != std::string::npos)
            throw InputError(at_line(path, *s) + ": scene: a path with quotes or backslashes");
        scene_line = "scene = \"" + abs + "\"\n";
    }
    const toml::node* seeds = root.get("seeds");
    if (!seeds) throw InputError(path + ": seeds: give the reference's bed seeds, e.g. seeds = [1, 2, 3]");
    const std::vector<std::uint64_t> ref_seeds = seed_list(*seeds, path, "seeds");
    std::vector<std::uint64_t> setting_seeds{ref_seeds.front()};
    if (const toml::node* s = root.get("setting_seeds")) setting_seeds = seed_list(*s, path, "setting_seeds");

    StudySetting reference;
    reference.name = "reference";
    reference.reference = true;
    reference.seeds = ref_seeds;
    const toml::node* ref = root.get("reference");
    if (!ref || !ref->is_table())
        throw InputError(path +
                         ": [reference]: give the most faithful setting's scene keys (e.g. \"run.sleeping\" = "
                         "false)");
    reference.keys = scene_keys(*ref->as_table(), path, "[reference]", &reference.name);
    plan.settings.push_back(reference);

    if (const toml::node* t = root.get("setting")) {
        const toml::array* a = t->as_array();
        if (!a || !a->is_array_of_tables()) throw InputError(at_line(path, *t) + ": setting: give [[setting]] tables");
        for (const toml::node& n : *a) {
            StudySetting s;
            s.keys = scene_keys(*n.as_table(), path, "[[setting]]", &s.name);
            if (s.name.empty()) throw InputError(at_line(path, n) + ": [[setting]]: give it a name");
            s.seeds = setting_seeds;
            plan.settings.push_back(std::move(s));
        }
    }
    const std::size_t first_varied = plan.settings.size();
    if (const toml::node* v = root.get("vary")) {
        if (!v->is_table()) throw InputError(at_line(path, *v) + ": vary: give a table [vary]");
        for (const auto& [key, node] : in_file_order(*v->as_table())) {
            const std::string where = at_line(path, *node) + ": [vary] \"" + key + "\"";
            split_key(key, where);
            if (key == "run.seed") throw InputError(where + ": the study sets run.seed itself (give seeds)");
            for (const std::string& value : axis_values(key, *node, path, "[vary]")) {
                StudySetting s;
                s.name = key.substr(key.rfind('.') + 1) + " = " + value;
                s.keys = {{key, value}};
                s.seeds = setting_seeds;
                plan.settings.push_back(std::move(s));
            }
        }
    }
    if (plan.settings.size() < 2)
        throw InputError(path + ": nothing to compare: give [[setting]] tables or [vary] knobs beside [reference]");
    for (std::size_t i = 0; i < plan.settings.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
            if (plan.settings[i].name == plan.settings[j].name)
                throw InputError(path + ": two settings are named \"" + plan.settings[i].name + "\"");

    // The sweep: every case a [[case]] table, run.seed last; each setting's scene checked alone
    // first, so that a knob past its range is a named result, not the end of the study.
    const std::string header = "# The cases of the study " + fs::absolute(path).lexically_normal().string() +
                               " (written by cratersim study; run by it, or by\n# cratersim sweep THIS_FILE " +
                               "--out THIS_FOLDER, also under mpirun)\n" + scene_line;
    const auto case_text = [&](const StudySetting& s, std::uint64_t seed) {
        std::string t = "\n[[case]]  # " + s.name + ", seed " + std::to_string(seed) + "\n";
        for (const auto& [k, val] : s.keys) t += "\"" + k + "\" = " + val + "\n";
        return t + "\"run.seed\" = " + std::to_string(seed) + "\n";
    };
    plan.sweep_path = (fs::path(out_dir) / "sweep.toml").string();
    std::map<std::string, std::pair<int, int>> knob_refusals;  // [vary] key: refused, values
    for (std::size_t si = 0; si < plan.settings.size(); ++si) {
        StudySetting& s = plan.settings[si];
        try {
            load_sweep_text(header + case_text(s, s.seeds.front()), plan.sweep_path, out_dir);
        } catch (const InputError& e) {
            std::string why = e.what();
            const auto close = why.find("): ");  // "DIR/sweep.toml: case-0001 (...): problem"
            if (close != std::string::npos) why = why.substr(close + 3);
            // "DIR/cases/case-0001.toml:5: run.dt_s = ...": that file is the check's, not the user's.
            const std::string cases = (fs::path(out_dir) / "cases").string();
            if (why.rfind(cases, 0) == 0 && why.find(": ") != std::string::npos) why = why.substr(why.find(": ") + 2);
            const bool varied = !s.reference && si >= first_varied;
            if (!varied)
                throw InputError(path + ": " +
                                 (s.reference ? std::string("[reference]") : "setting \"" + s.name + "\"") + " (" +
                                 settings_text(s.keys) + "): " + why);
            s.refused = why;
        }
        if (si >= first_varied) {
            auto& [refused, values] = knob_refusals[s.keys.front().first];
            refused += !s.refused.empty();
            ++values;
        }
    }
    for (const auto& [key, counts] : knob_refusals)
        if (counts.first == counts.second) {
            std::string why;
            for (const StudySetting& s : plan.settings)
                if (!s.keys.empty() && s.keys.front().first == key && !s.refused.empty()) why = s.refused;
            throw InputError(path + ": [vary] \"" + key + "\": every value is refused, e.g.: " + why);
        }
    std::string text = header;
    for (std::size_t si = 0; si < plan.settings.size(); ++si) {
        if (!plan.settings[si].refused.empty()) continue;
        for (const std::uint64_t seed : plan.settings[si].seeds) {
            if (plan.cases.size() >= kMaxStudyCases)
                throw InputError(path + ": more than " + std::to_string(kMaxStudyCases) + " cases");
            plan.cases.push_back({si, seed});
            text += case_text(plan.settings[si], seed);
        }
    }
    plan.sweep_text = text;
    plan.sweep = load_sweep_text(text, plan.sweep_path, out_dir);
    return plan;
}

void prepare_study_folder(const StudyPlan& plan)
{
    fs::create_directories(plan.out_dir);
    std::string old;
    if (fs::is_regular_file(plan.sweep_path)) {
        std::FILE* f = std::fopen(plan.sweep_path.c_str(), "rb");
        if (f) {
            char buf[4096];
            for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) old.append(buf, n);
            std::fclose(f);
        }
    }
    if (old != plan.sweep_text) write_text_atomically(plan.sweep_path, plan.sweep_text);
    prepare_sweep_folder(plan.sweep);
}

const std::vector<StudyMetric>& study_metrics()
{
    static const std::vector<StudyMetric> m{
        {"delta_x_over_dp", "δ_{x}/D_{p}", "", "projectile", true},
        {"delta_y_over_dp", "δ_{y}/D_{p}", "", "projectile", true},
        {"delta_z_over_dp", "δ_{z}/D_{p}", "", "projectile", true},
        {"l_x_m", "L_{x}", "m", "planform", false},
        {"l_z_m", "L_{z}", "m", "planform", false},
        {"aspect_ratio_lx_lz", "L_{x}/L_{z}", "", "planform", false},
        {"d_area_m", "D_{area}", "m", "planform", false},
        {"max_depth_m", "max depth", "m", "relief", false},
        {"volume_m3", "volume", "m^{3}", "relief", false},
        {"rim_height_m", "rim height", "m", "relief", false},
    };
    return m;
}

const std::vector<std::string>& study_metric_groups()
{
    static const std::vector<std::string> g{"projectile", "planform", "relief"};
    return g;
}

namespace {

/// An error's fields from its value and reference: the difference, relative and over its tolerance
/// (the reference's seed spread or 3 % of the reference, of D_p for a displacement over D_p).
void judge(MetricError& e, const StudyMetric& metric, double spread)
{
    e.error = e.value - e.reference;
    e.relative = std::abs(e.reference) > 0 ? e.error / std::abs(e.reference) : kNaN;
    const double scale = metric.per_dp ? std::max(std::abs(e.reference), 1.0) : std::abs(e.reference);
    e.tolerance = std::max(std::isfinite(spread) ? spread : 0.0, kRelativeTolerance * scale);
    e.normalized = e.tolerance > 0 ? std::abs(e.error) / e.tolerance : kNaN;
}

}  // namespace

StudyResult evaluate_study(const StudyPlan& plan, const SummaryTable& summary)
{
    const std::string why = "the study's errors";
    const std::size_t c_case = summary.column("case", why), c_status = summary.column("status", why);
    const std::size_t c_fate = summary.column("fate", why), c_class = summary.column("crater_class", why);
    const auto opt = [&](const char* name) { return summary.find(name); };
    const auto c_wall = opt("wall_time_s"), c_ps = opt("particle_steps"), c_error = opt("error");
    const auto c_band = opt("suggested_bed_diameter_m"), c_cell = opt("map_cell_size_m"), c_d = opt("grain_diameter_m");
    const auto c_end = opt("end_reason"), c_margin = opt("crater_margin");
    const auto c_live = opt("live_clearance_m");
    const std::vector<StudyMetric>& metrics = study_metrics();
    std::vector<std::optional<std::size_t>> c_metric;
    for (const StudyMetric& m : metrics)
        c_metric.push_back(m.column == "aspect_ratio_lx_lz" ? std::nullopt : summary.find(m.column));
    const auto c_lx = summary.find("l_x_m"), c_lz = summary.find("l_z_m");

    std::map<std::string, const SummaryTable::Row*> by_name;
    for (const SummaryTable::Row& r : summary.rows) by_name[summary.text(r, c_case)] = &r;
    const auto value = [&](const SummaryTable::Row& r, std::size_t k) {
        if (metrics[k].column == "aspect_ratio_lx_lz") {
            if (!c_lx || !c_lz) return kNaN;
            const double lz = summary.number(r, *c_lz);
            return lz > 0 ? summary.number(r, *c_lx) / lz : kNaN;
        }
        return c_metric[k] ? summary.number(r, *c_metric[k]) : kNaN;
    };

    StudyResult out;
    out.study_path = plan.path;
    const std::size_t nm = metrics.size();
    // The reference on each seed.
    std::map<std::uint64_t, std::vector<double>> ref_values;
    std::map<std::uint64_t, std::pair<std::string, std::string>> ref_labels;  // fate, class
    std::set<std::string> ref_fates, ref_classes;
    std::map<std::uint64_t, std::string> ref_ends;  // how the reference's run on each seed ended
    for (std::size_t k = 0; k < plan.cases.size(); ++k) {
        if (plan.cases[k].setting != 0) continue;
        const auto it = by_name.find(plan.sweep.cases[k].name);
        if (it == by_name.end() || summary.text(*it->second, c_status) != "done") continue;
        std::vector<double> v(nm);
        for (std::size_t m = 0; m < nm; ++m) v[m] = value(*it->second, m);
        ref_values[plan.cases[k].seed] = v;
        const std::string fate = summary.text(*it->second, c_fate), cls = summary.text(*it->second, c_class);
        ref_labels[plan.cases[k].seed] = {fate, cls};
        ref_fates.insert(fate);
        ref_classes.insert(cls);
        if (c_end) ref_ends[plan.cases[k].seed] = summary.text(*it->second, *c_end);
    }
    out.spread.assign(nm, kNaN);
    out.reference_mean.assign(nm, kNaN);
    for (std::size_t m = 0; m < nm; ++m) {
        double lo = INFINITY, hi = -INFINITY, sum = 0;
        int n = 0;
        for (const auto& [seed, v] : ref_values)
            if (std::isfinite(v[m])) lo = std::min(lo, v[m]), hi = std::max(hi, v[m]), sum += v[m], ++n;
        if (n > 0) out.spread[m] = hi - lo, out.reference_mean[m] = sum / n;
    }

    for (std::size_t k = 0; k < plan.cases.size(); ++k) {
        StudyCaseResult c;
        c.name = plan.sweep.cases[k].name;
        c.setting = plan.cases[k].setting;
        c.seed = plan.cases[k].seed;
        const auto it = by_name.find(c.name);
        const SummaryTable::Row* row = it == by_name.end() ? nullptr : it->second;
        c.status = row ? summary.text(*row, c_status) : "pending";
        c.wall_time_s = row && c_wall ? summary.number(*row, *c_wall) : kNaN;
        c.particle_steps = row && c_ps ? summary.number(*row, *c_ps) : kNaN;
        const auto ref_it = ref_values.find(c.seed);
        const auto lab_it = ref_labels.find(c.seed);
        if (lab_it != ref_labels.end())
            c.reference_fate = lab_it->second.first, c.reference_class = lab_it->second.second;
        c.errors.resize(nm);
        c.normalized_error = kNaN;
        if (c.status == "failed") {
            const std::string e = row && c_error ? summary.text(*row, *c_error) : std::string();
            c.failures.push_back("run failed" + (e.empty() ? std::string() : ": " + e));
        } else if (c.status != "done") {
            c.failures.push_back("not run yet");
        }
        if (c.status == "done") {
            c.fate = summary.text(*row, c_fate);
            c.crater_class = summary.text(*row, c_class);
            double worst = 0;
            bool any = false;
            for (std::size_t m = 0; m < nm; ++m) {
                MetricError& e = c.errors[m];
                e.value = value(*row, m);
                e.reference = ref_it != ref_values.end() ? ref_it->second[m] : out.reference_mean[m];
                judge(e, metrics[m], out.spread[m]);
                if (std::isfinite(e.normalized)) worst = std::max(worst, e.normalized), any = true;
            }
            if (any) c.normalized_error = worst;
            if (c_band && std::isfinite(summary.number(*row, *c_band)))
                c.failures.push_back("reached the wall band: bed too small (use bed.diameter_m >= " +
                                     format_sig(summary.number(*row, *c_band), 4) + " m)");
            if (c_live && c_d && summary.number(*row, *c_live) <= kWallBandDiameters * summary.number(*row, *c_d))
                c.failures.push_back(
                    "reached the band of the held far bed (live region too small: raise "
                    "bed.wall_margin_diameters or set run.hold_far_bed = false)");
            if (c.crater_class.empty() || c.crater_class == "none") c.failures.push_back("no crater found");
            else if (!ref_classes.empty() && !ref_classes.count(c.crater_class))
                c.failures.push_back("class flip: " + c.crater_class +
                                     (c_margin && std::isfinite(summary.number(*row, *c_margin))
                                          ? " (margin " + format_sig(summary.number(*row, *c_margin), 2) + ")"
                                          : std::string()) +
                                     ", reference: " + c.reference_class);
            if (!ref_fates.empty() && !ref_fates.count(c.fate))
                c.failures.push_back("fate flip: " + c.fate + " (reference: " + c.reference_fate + ")");
            if (c_cell && c_d) {
                const double cell = summary.number(*row, *c_cell), d = summary.number(*row, *c_d);
                if (cell > 0.5 * d)
                    c.failures.push_back("map too coarse: cell " + format_sig(cell / d, 3) + " d > d/2");
            }
            // Never at rest: a reference case at the time cap, or a setting's where the reference
            // on its bed came to rest (a setting that rests where the reference did not is no worse).
            if (c_end && summary.text(*row, *c_end) == "time_cap") {
                const auto end_it = ref_ends.find(c.seed);
                if (c.setting == 0) c.failures.push_back("never came to rest (ended at the time cap, run.end_time_s)");
                else if (end_it == ref_ends.end() || end_it->second != "time_cap")
                    c.failures.push_back(
                        "never came to rest (ended at the time cap, run.end_time_s; the reference "
                        "on this seed: " +
                        (end_it == ref_ends.end() ? std::string("not run") : end_it->second) + ")");
            }
        }
        out.cases.push_back(std::move(c));
    }

    const std::vector<std::string>& groups = study_metric_groups();
    for (std::size_t si = 0; si < plan.settings.size(); ++si) {
        StudySettingResult s;
        s.name = plan.settings[si].name;
        s.reference = plan.settings[si].reference;
        s.group_error.assign(groups.size(), kNaN);
        s.normalized_error = kNaN;
        if (!plan.settings[si].refused.empty()) s.failures.push_back("refused: " + plan.settings[si].refused);
        double wall = 0;
        int done = 0;
        // Per metric: the sums of its cases' values and of the reference's on the same seeds.
        std::vector<double> sum(nm, 0.0), ref_sum(nm, 0.0);
        std::vector<int> count(nm, 0);
        for (std::size_t k = 0; k < out.cases.size(); ++k) {
            const StudyCaseResult& c = out.cases[k];
            if (c.setting != si) continue;
            s.cases.push_back(k);
            for (const std::string& f : c.failures)
                if (std::find(s.failures.begin(), s.failures.end(), f) == s.failures.end()) s.failures.push_back(f);
            if (c.status != "done") continue;
            if (std::isfinite(c.wall_time_s)) wall += c.wall_time_s, ++done;
            for (std::size_t m = 0; m < nm; ++m)
                if (std::isfinite(c.errors[m].value) && std::isfinite(c.errors[m].reference))
                    sum[m] += c.errors[m].value, ref_sum[m] += c.errors[m].reference, ++count[m];
        }
        bool within = true;
        s.errors.resize(nm);
        for (std::size_t m = 0; m < nm; ++m) {
            MetricError& e = s.errors[m];
            e.value = e.reference = e.error = e.relative = e.tolerance = e.normalized = kNaN;
            if (count[m] == 0) continue;
            e.value = sum[m] / count[m];
            e.reference = ref_sum[m] / count[m];
            judge(e, metrics[m], out.spread[m]);
            if (!std::isfinite(e.normalized)) continue;
            if (e.normalized > 1.0) within = false;
            s.normalized_error =
                std::isfinite(s.normalized_error) ? std::max(s.normalized_error, e.normalized) : e.normalized;
            const std::size_t g =
                static_cast<std::size_t>(std::find(groups.begin(), groups.end(), metrics[m].group) - groups.begin());
            s.group_error[g] =
                std::isfinite(s.group_error[g]) ? std::max(s.group_error[g], e.normalized) : e.normalized;
        }
        s.wall_time_s = done ? wall / done : kNaN;
        s.free = within && s.failures.empty() && std::isfinite(s.normalized_error);
        out.settings.push_back(std::move(s));
    }
    const double ref_wall = out.settings.front().wall_time_s;
    for (StudySettingResult& s : out.settings) s.speedup = s.wall_time_s > 0 ? ref_wall / s.wall_time_s : kNaN;
    // Pareto front over the usable settings (the reference included): none faster and at most as wrong.
    for (StudySettingResult& s : out.settings) {
        if (!s.failures.empty() || !std::isfinite(s.wall_time_s) || !std::isfinite(s.normalized_error)) continue;
        s.pareto = true;
        for (const StudySettingResult& o : out.settings) {
            if (&o == &s || !o.failures.empty() || !std::isfinite(o.wall_time_s) || !std::isfinite(o.normalized_error))
                continue;
            const bool no_worse = o.wall_time_s <= s.wall_time_s && o.normalized_error <= s.normalized_error;
            const bool better = o.wall_time_s < s.wall_time_s || o.normalized_error < s.normalized_error;
            if (no_worse && better) s.pareto = false;
        }
    }
    return out;
}

std::string study_csv(const StudyResult& r)
{
    const std::vector<StudyMetric>& metrics = study_metrics();
    std::string csv =
        "case,setting,reference,seed,status,wall_time_s,particle_steps,speedup,fate,reference_fate,"
        "crater_class,reference_class";
    for (const StudyMetric& m : metrics)
        for (const char* suffix : {"", "_reference", "_error", "_relative_error", "_tolerance"})
            csv += "," + m.column + suffix;
    csv += ",normalized_error,setting_free,failures\n";
    for (const StudyCaseResult& c : r.cases) {
        const StudySettingResult& s = r.settings[c.setting];
        const std::string failures = joined(c.failures);
        const double speedup = c.wall_time_s > 0 ? r.settings.front().wall_time_s / c.wall_time_s : kNaN;
        std::vector<std::string> f{c.name,
                                   s.name,
                                   s.reference ? "1" : "0",
                                   std::to_string(c.seed),
                                   c.status,
                                   num(c.wall_time_s),
                                   num(c.particle_steps),
                                   num(speedup),
                                   c.fate,
                                   c.reference_fate,
                                   c.crater_class,
                                   c.reference_class};
        for (const MetricError& e : c.errors) {
            const bool done = c.status == "done";
            for (double v : {e.value, e.reference, e.error, e.relative, e.tolerance}) f.push_back(done ? num(v) : "");
        }
        f.push_back(num(c.normalized_error));
        f.push_back(s.free ? "1" : "0");
        f.push_back(failures);
        for (std::size_t k = 0; k < f.size(); ++k) csv += (k ? "," : "") + csv_field(f[k]);
        csv += "\n";
    }
    for (const StudySettingResult& s : r.settings) {  // refused settings: no case, the reason
        if (!s.cases.empty()) continue;
        const std::string failures = joined(s.failures);
        csv += "," + csv_field(s.name) + ",0,,refused" + std::string(7 + 5 * study_metrics().size() + 3, ',') +
               csv_field(failures) + "\n";
    }
    return csv;
}

namespace {

/// Where a setting's point sits on the log error axis: errors below the floor at the floor.
constexpr double kErrorFloor = 0.01;

}  // namespace

void write_study_chart(const StudyResult& r, const std::string& path, const std::string& command)
{
    using render::FigurePanel;
    using render::FigureSeries;
    using render::LegendEntry;
    using render::Marker;
    render::Figure fig;
    fig.title = "Speed against accuracy: " + fs::path(r.study_path).filename().string();
    const std::vector<std::string>& groups = study_metric_groups();
    std::vector<std::string> titles{"all metrics"};
    for (const std::string& g : groups) titles.push_back(g);
    std::vector<std::string> what{"largest of the metrics below", "δ_{x}, δ_{y}, δ_{z} over D_{p}",
                                  "L_{x}, L_{z}, L_{x}/L_{z}, D_{area}", "max depth, volume, rim height"};
    double top = 1.0;
    for (const StudySettingResult& s : r.settings)
        if (std::isfinite(s.normalized_error)) top = std::max(top, s.normalized_error);
    const double fail_y = top * 2.0;
    static const Marker markers[] = {Marker::Circle,       Marker::Square,     Marker::TriangleUp, Marker::Diamond,
                                     Marker::TriangleDown, Marker::OpenCircle, Marker::OpenSquare};
    for (std::size_t p = 0; p < titles.size(); ++p) {
        FigurePanel panel;
        panel.title = titles[p] + ": " + what[p];
        panel.x_label = "wall time (s)";
        panel.y_label = "error / tolerance";
        panel.log_x = panel.log_y = true;
        panel.y_references = {1.0};
        panel.y_bands = {{kErrorFloor, 1.0}};
        FigureSeries front;
        front.marker = Marker::None;
        front.line = true;
        front.color = -1;
        std::vector<std::pair<double, double>> front_points;
        for (std::size_t si = 0; si < r.settings.size(); ++si) {
            const StudySettingResult& s = r.settings[si];
            if (!std::isfinite(s.wall_time_s)) continue;
            const double e = p == 0 ? s.normalized_error : s.group_error[p - 1];
            const bool failed = !s.failures.empty();
            FigureSeries pt;
            pt.x = {s.wall_time_s};
            pt.y = {std::isfinite(e) ? std::max(e, kErrorFloor) : fail_y};
            pt.marker = s.reference ? Marker::Star : failed ? Marker::Cross : markers[(si - 1) % std::size(markers)];
            pt.color = s.reference ? -2 : static_cast<int>((si - 1) % render::kFigurePaletteSize);
            pt.marker_scale = s.reference ? 1.6 : 1.2;
            panel.series.push_back(pt);
            if (p == 0 && s.pareto) front_points.emplace_back(s.wall_time_s, std::max(s.normalized_error, kErrorFloor));
        }
        if (p == 0 && front_points.size() > 1) {
            std::sort(front_points.begin(), front_points.end());
            for (const auto& [x, y] : front_points) front.x.push_back(x), front.y.push_back(y);
            panel.series.push_back(front);
        }
        fig.panels.push_back(std::move(panel));
    }
    fig.columns = 2;
    fig.legend.push_back({"settings", Marker::None, false, false, -2});
    for (std::size_t si = 0; si < r.settings.size(); ++si) {
        const StudySettingResult& s = r.settings[si];
        LegendEntry e;
        e.label = s.name + (s.reference ? " (reference)" : "") +
                  (std::isfinite(s.speedup) && !s.reference ? ", " + format_sig(s.speedup, 3) + "x" : "") +
                  (s.free && !s.reference ? ", free" : "");
        e.marker = s.reference           ? Marker::Star
                   : !s.failures.empty() ? Marker::Cross
                                         : markers[(si - 1) % std::size(markers)];
        e.color = s.reference ? -2 : static_cast<int>((si - 1) % render::kFigurePaletteSize);
        fig.legend.push_back(e);
    }
    fig.legend.push_back({"Pareto front", Marker::None, true, false, -1});
    fig.legend.push_back({"error / tolerance = 1", Marker::None, true, true, -1});
    fig.footer.push_back(
        "tolerance: the reference's seed spread (max - min over its seeds) or 3 % (of D_{p} for δ), "
        "whichever is larger; shaded: inside it.");
    for (const std::string& line : render::wrap_text(
             "A setting's error: its mean over its seeds against the reference's over the same seeds. Errors below " +
                 format_sig(kErrorFloor, 2) + " are drawn at " + format_sig(kErrorFloor, 2) +
                 "; failed settings are crosses (refused ones have no point).",
             130, "    "))
        fig.footer.push_back(line);
    for (const StudySettingResult& s : r.settings)
        if (!s.failures.empty()) {
            for (const std::string& line : render::wrap_text("x " + s.name + ": " + joined(s.failures), 130, "    "))
                fig.footer.push_back(line);
        }
    fig.metadata = {{"Title", fig.title}, {"Comment", command}};
    fig.height_px = 960;
    write_figure(fig, path);
}

Report study_report(const StudyResult& r)
{
    Report rep;
    rep.add("study", r.study_path);
    rep.add("cases", static_cast<std::int64_t>(r.cases.size()));
    std::int64_t done = 0, failed = 0;
    for (const StudyCaseResult& c : r.cases) done += c.status == "done", failed += c.status == "failed";
    rep.add("done", done);
    rep.add("failed", failed);
    Report& spread = rep.child("reference_seed_spread");
    for (std::size_t m = 0; m < study_metrics().size(); ++m) spread.add(study_metrics()[m].column, r.spread[m]);
    Report& settings = rep.child("settings");
    for (const StudySettingResult& s : r.settings) {
        Report& e = settings.child(s.name);
        e.add("reference", s.reference);
        e.add("wall_time_s", s.wall_time_s);
        e.add("speedup", s.speedup);
        e.add("normalized_error", s.normalized_error);
        // Each metric's mean over the setting's seeds against the reference's on the same seeds.
        Report& per_metric = e.child("mean_error_over_tolerance");
        for (std::size_t m = 0; m < study_metrics().size() && m < s.errors.size(); ++m)
            per_metric.add(study_metrics()[m].column, s.errors[m].normalized);
        for (std::size_t g = 0; g < study_metric_groups().size(); ++g)
            e.add(study_metric_groups()[g] + "_error", s.group_error[g]);
        e.add("free", s.free);
        e.add("pareto", s.pareto);
        e.add("failures", joined(s.failures));
    }
    return rep;
}

}  // namespace cratersim::pipeline
