// SPDX-License-Identifier: MIT
// The classifier stability sweep (see stability.h).
#include "morphology/stability.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "morphology/analyze.h"
#include "morphology/detail/stats.h"
#include "morphology/detail/text.h"

namespace cratersim::morphology {

std::vector<StabilityCase> stability_cases()
{
    const auto make = [](std::string name, OutlineShape s, ShapeClass expected, bool boundary) {
        StabilityCase c;
        c.name = std::move(name);
        c.crater.shape = s;
        c.expected = expected;
        c.near_boundary = boundary;
        return c;
    };
    OutlineShape circle, ellipse, edge_ellipse, drop, edge_drop, tadpole, transitional, edge_goutte, edge_tadpole,
        pointed20, pointed30;
    ellipse.q = 0.6;
    edge_ellipse.q = 0.87;
    drop.family = edge_drop.family = OutlineFamily::Drop;
    drop.q = edge_drop.q = 0.8;
    edge_drop.m = 0.4;
    tadpole.family = OutlineFamily::Tadpole;
    transitional.family = edge_goutte.family = edge_tadpole.family = OutlineFamily::Blend;
    transitional.q = edge_goutte.q = edge_tadpole.q = 0.8;
    transitional.lambda = 0.55;
    edge_goutte.lambda = 0.418;  // where the neck reaches convex_neck (T = 0.567)
    edge_tadpole.lambda = 0.715;
    pointed20.family = pointed30.family = OutlineFamily::PointedDrop;
    pointed20.half_angle_deg = 20.0;
    pointed30.half_angle_deg = 30.0;
    return {
        make("circle", circle, ShapeClass::Circle, false),
        make("ellipse", ellipse, ShapeClass::Ellipse, false),
        make("goutte", drop, ShapeClass::Goutte, false),
        make("tadpole", tadpole, ShapeClass::Tadpole, false),
        make("transitional", transitional, ShapeClass::Transitional, false),
        make("pointed_drop_20", pointed20, ShapeClass::Goutte, false),
        make("pointed_drop_30", pointed30, ShapeClass::Goutte, false),
        make("edge_circle_ellipse", edge_ellipse, ShapeClass::Circle, true),
        make("edge_ellipse_goutte", edge_drop, ShapeClass::Goutte, true),
        make("edge_goutte_transitional", edge_goutte, ShapeClass::Transitional, true),
        make("edge_transitional_tadpole", edge_tadpole, ShapeClass::Transitional, true),
    };
}

namespace {

CraterAnalysis run(const SyntheticCrater& c)
{
    AnalysisOptions o;
    o.crater.grain_diameter_m = c.grain_diameter_m;
    return analyze(render_synthetic(c), o);
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

void metric_errors(const StabilityCase& sc, StabilityRow& row)
{
    for (const double rot : {0.0, 0.7, 2.1}) {
        SyntheticCrater c = sc.crater;
        c.rotation_rad = rot;
        const CraterAnalysis a = run(c);
        if (a.crater.status != CraterStatus::Found) {
            row.area_error = row.perimeter_error = INFINITY;
            return;
        }
        const CraterMetrics& m = a.crater.metrics;
        const AnalyticMetrics e = analytic_metrics(c, m.threshold_m);
        row.area_error = std::max(row.area_error, rel(m.area_m2, e.area_m2));
        row.perimeter_error = std::max(row.perimeter_error, rel(m.perimeter_m, e.perimeter_m));
        row.d_eq_error = std::max(row.d_eq_error, rel(m.d_eq_m, e.d_eq_m));
        row.l_x_error = std::max(row.l_x_error, rel(m.l_x_m, e.l_x_m));
        row.l_z_error = std::max(row.l_z_error, rel(m.l_z_m, e.l_z_m));
        row.depth_error = std::max(row.depth_error, rel(m.max_depth_m, e.max_depth_m));
        row.volume_error = std::max(row.volume_error, rel(m.volume_m3, e.volume_m3));
    }
}

}  // namespace

std::vector<StabilityRow> run_stability(const StabilityOptions& options)
{
    return run_stability(options, stability_cases());
}

std::vector<StabilityRow> run_stability(const StabilityOptions& options, const std::vector<StabilityCase>& cases)
{
    std::vector<StabilityRow> rows;
    for (std::size_t ci = 0; ci < cases.size(); ++ci) {
        const StabilityCase& sc = cases[ci];
        StabilityRow row;
        row.name = sc.name;
        row.expected = sc.expected;
        row.near_boundary = sc.near_boundary;
        const CraterAnalysis ref = run(sc.crater);
        row.reference = ref.shape.shape;
        row.reference_margin = ref.shape.margin;
        metric_errors(sc, row);

        std::mt19937 rng(options.seed + static_cast<unsigned>(ci) * 7919u);
        std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), unit(-1.0, 1.0);
        std::vector<double> margins;
        for (int v = 0; v < options.variants; ++v) {
            SyntheticCrater c = sc.crater;
            const double res = options.resolutions.empty()
                                   ? 1.0
                                   : options.resolutions[static_cast<std::size_t>(v) % options.resolutions.size()];
            c.cell_size_m = c.grain_diameter_m / 4.0 / res;
            c.rotation_rad = angle(rng);
            c.centre_x_m = unit(rng) * options.max_shift_grains * c.grain_diameter_m;
            c.centre_z_m = unit(rng) * options.max_shift_grains * c.grain_diameter_m;
            const bool noisy = v % 4 != 3;
            c.noise_m = noisy ? options.noise_fraction * c.grain_diameter_m : 0.0;
            c.noise_seed = static_cast<unsigned>(rng());
            const CraterAnalysis a = run(c);
            ++row.variants;
            if (a.shape.shape == row.reference) ++row.unchanged;
            margins.push_back(a.shape.margin);
        }
        row.fraction_unchanged = row.variants ? static_cast<double>(row.unchanged) / row.variants : 0.0;
        if (!margins.empty()) {
            row.margin_min = *std::min_element(margins.begin(), margins.end());
            row.margin_median = detail::median(margins);
        }
        rows.push_back(row);
    }
    return rows;
}

Report stability_report(const std::vector<StabilityRow>& rows)
{
    Report r;
    for (const auto& row : rows) {
        Report& c = r.child(row.name);
        c.add("expected", to_string(row.expected));
        c.add("near_boundary", row.near_boundary);
        c.add("reference_class", to_string(row.reference));
        c.add("reference_margin", row.reference_margin);
        c.add("variants", row.variants);
        c.add("unchanged", row.unchanged);
        c.add("fraction_unchanged", row.fraction_unchanged);
        c.add("margin_min", row.margin_min);
        c.add("margin_median", row.margin_median);
        c.add("area_rel_error", row.area_error);
        c.add("perimeter_rel_error", row.perimeter_error);
        c.add("d_eq_rel_error", row.d_eq_error);
        c.add("l_x_rel_error", row.l_x_error);
        c.add("l_z_rel_error", row.l_z_error);
        c.add("max_depth_rel_error", row.depth_error);
        c.add("volume_rel_error", row.volume_error);
    }
    return r;
}

std::string stability_csv(const std::vector<StabilityRow>& rows)
{
    std::string out =
        "case,expected,near_boundary,reference_class,reference_margin,variants,unchanged,"
        "fraction_unchanged,margin_min,margin_median,area_rel_error,perimeter_rel_error,"
        "d_eq_rel_error,l_x_rel_error,l_z_rel_error,max_depth_rel_error,volume_rel_error\n";
    for (const auto& r : rows)
        out += detail::sformat("%s,%s,%d,%s,%.4f,%d,%d,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f\n",
                               r.name.c_str(), to_string(r.expected).c_str(), r.near_boundary ? 1 : 0,
                               to_string(r.reference).c_str(), r.reference_margin, r.variants, r.unchanged,
                               r.fraction_unchanged, r.margin_min, r.margin_median, r.area_error, r.perimeter_error,
                               r.d_eq_error, r.l_x_error, r.l_z_error, r.depth_error, r.volume_error);
    return out;
}

}  // namespace cratersim::morphology
