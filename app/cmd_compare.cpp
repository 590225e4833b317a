// SPDX-License-Identifier: MIT
// `cratersim compare CRATER --sweep SUMMARY.csv [--top K] [--figure FILE]`: the simulated craters
// of a sweep ranked by their likeness to a crater (an external elevation map or a run file), the
// impact conditions of the best with a rough interval, and the outlines side by side.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/command.h"
#include "app/validators.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/log.h"
#include "core/output_file.h"
#include "core/report.h"
#include "io/run_file.h"
#include "morphology/analyze.h"
#include "morphology/dem_io.h"
#include "morphology/outline_io.h"
#include "morphology/shape_class.h"
#include "pipeline/compare.h"
#include "pipeline/run_analysis.h"
#include "pipeline/sweep_charts.h"

namespace cratersim::app {

namespace {

struct CompareOptions {
    std::string crater_path;
    std::string summary_path;
    int top = 5;
    std::string figure = "compare.png";
    std::optional<double> pixel_size_m, radius_m;
    std::string grain_diameter = "auto";  // --grain-diameter D | auto | none
    std::vector<double> center_m;
    bool json = false;
    bool outline = false;  // --outline: CRATER is a GIS polygon or a mask
};

int compare(const CompareOptions& o)
{
    const std::string ext = std::filesystem::path(o.figure).extension().string();
    if (ext != ".png" && ext != ".svg")
        throw InputError(std::vector<Diagnostic>{
            Diagnostic{"", 0, "--figure", o.figure + ": unknown file type '" + ext + "' (allowed .png, .svg)"}});
    check_output_file(o.figure, "--figure");
    const pipeline::SummaryTable summary = pipeline::read_summary_csv(o.summary_path);

    morphology::AnalysisOptions ao;
    ao.crater.grain_diameter_m = grain_diameter_value(o.grain_diameter);
    ao.estimate_grain_diameter = o.grain_diameter == "auto";
    if (!o.center_m.empty()) ao.crater.impact_point = morphology::PlanePoint{o.center_m[0], o.center_m[1]};
    ao.window_radius_m = o.radius_m;
    morphology::CraterAnalysis a;
    if (o.outline) {
        morphology::OutlineReadOptions read;
        read.pixel_size_m = o.pixel_size_m;
        a = morphology::analyze(morphology::read_outline(o.crater_path, read), ao.crater.grain_diameter_m);
    } else if (io::is_hdf5_file(o.crater_path)) {
        if (o.pixel_size_m) throw InputError("compare: --pixel-size applies to elevation maps, not run files");
        io::RunFile run = io::read_run_file(o.crater_path);
        a = pipeline::analyze_run(run, o.crater_path, ao);
    } else {
        // Real terrain slopes; a grain bed, given or found (auto), is level (as in analyze).
        ao.reference.fit_plane = !(ao.crater.grain_diameter_m > 0);
        morphology::DemReadOptions read;
        read.pixel_size_m = o.pixel_size_m;
        read.window_radius_m = o.radius_m;  // only the window is read (as in analyze)
        if (ao.crater.impact_point)
            read.window_centre_m = std::array<double, 2>{ao.crater.impact_point->x_m, ao.crater.impact_point->z_m};
        const ElevationMap map = morphology::read_dem(o.crater_path, read);
        try {
            a = morphology::analyze(map, ao);
        } catch (const InputError& e) {  // the one refusal analyze has for a read map: a window off it
            throw InputError("compare: " + o.crater_path + ": --radius: " + e.what());
        }
    }
    if (a.crater.status != morphology::CraterStatus::Found)
        throw InputError("compare: " + o.crater_path + ": no crater to compare: " + a.crater.message);

    const auto query = pipeline::crater_descriptors(a.crater.metrics);
    const pipeline::CompareResult r = pipeline::compare_with_summary(query, summary, o.top);
    pipeline::write_compare_figure(a.crater, std::filesystem::path(o.crater_path).filename().string(), r, o.figure);

    Report report;
    report.add("crater", o.crater_path);
    report.add("summary", o.summary_path);
    report.add("figure", o.figure);
    report.add("shape_class", a.classification().label);
    report.add("candidates", static_cast<std::int64_t>(r.candidates));
    Report& d = report.child("descriptors");
    for (int k = 0; k < pipeline::kCompareDescriptors; ++k) {
        Report& e = d.child(pipeline::compare_descriptor_names()[static_cast<std::size_t>(k)]);
        e.add("value", r.query[static_cast<std::size_t>(k)]);
        e.add("scale", r.scale[static_cast<std::size_t>(k)]);
    }
    Report& iv = report.child("interval");
    for (std::size_t k = 0; k < 4; ++k)
        iv.add(pipeline::kCompareConditions[k], std::vector<double>{r.interval[k].first, r.interval[k].second});
    Report& list = report.child("matches");
    for (std::size_t i = 0; i < r.matches.size(); ++i) {
        const pipeline::CompareMatch& m = r.matches[i];
        Report& e = list.child(std::to_string(i + 1));
        e.add("case", m.case_name);
        e.add("distance", m.distance);
        e.add("crater_class", m.crater_class);
        e.add("fate", m.fate);
        for (std::size_t k = 0; k < 4; ++k) e.add(pipeline::kCompareConditions[k], m.conditions[k]);
    }
    if (o.json) {
        std::fputs(report.to_json().c_str(), stdout);
        return 0;
    }
    std::printf("crater:     %s: %s, D_area %s m\n", o.crater_path.c_str(), a.classification().label.c_str(),
                format_sig(a.crater.metrics.d_area_m, 3).c_str());
    std::printf("compared:   %zu simulated craters of %s\n", r.candidates, o.summary_path.c_str());
    for (std::size_t i = 0; i < r.matches.size(); ++i) {
        const pipeline::CompareMatch& m = r.matches[i];
        std::printf("#%-3zu %-12s distance %-7s %-13s %-18s alpha %s deg, Fr %s, phi %s, spin %s\n", i + 1,
                    m.case_name.c_str(), format_sig(m.distance, 3).c_str(), m.crater_class.c_str(), m.fate.c_str(),
                    format_sig(m.conditions[0], 3).c_str(), format_sig(m.conditions[1], 3).c_str(),
                    format_sig(m.conditions[2], 3).c_str(), format_sig(m.conditions[3], 3).c_str());
    }
    std::printf("interval:   over the top %zu:", r.matches.size());
    for (std::size_t k = 0; k < 4; ++k)
        std::printf(" %s %s..%s", pipeline::kCompareConditions[k], format_sig(r.interval[k].first, 3).c_str(),
                    format_sig(r.interval[k].second, 3).c_str());
    std::printf("\nfigure:     %s\n", o.figure.c_str());
    return 0;
}

}  // namespace

void add_compare_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<CompareOptions>();
    CLI::App* sub = cli.add_subcommand(
        "compare",
        "Which simulated impacts of a sweep made a crater most like this one (an elevation map or a run file): "
        "ranked by scale- and orientation-free descriptors, with the best impacts' conditions and the outlines "
        "side by side");
    sub->add_option("crater", o->crater_path, "The crater: an elevation map (GeoTIFF or any GDAL raster) or a run file")
        ->required()
        ->check(readable_file());
    sub->add_option("--sweep", o->summary_path, "Sweep summary (DIR/summary.csv; its run files in DIR/runs)")
        ->required()
        ->check(readable_file());
    sub->add_option("--top", o->top, "How many matches to list (the interval is over them)")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    sub->add_option("--figure", o->figure, "The outlines side by side: .png or .svg")->capture_default_str();
    sub->add_option("--pixel-size", o->pixel_size_m, "Elevation maps: pixel size, m (overrides the file's)")
        ->check(finite_in(1e-9, 1e5, "m"));
    sub->add_option("--grain-diameter", o->grain_diameter,
                    "Mean grain diameter, m (grain-field maps); auto: read from the map when it is a grain "
                    "field; none: unknown, thresholds from the roughness (as in analyze)")
        ->check(grain_diameter_choice())
        ->capture_default_str();
    sub->add_option("--center", o->center_m, "The crater sought: X,Z in the map's frame, m (as in analyze)")
        ->delimiter(',')
        ->expected(2)
        ->check(finite_in(-1e12, 1e12, "m"));
    sub->add_option("--radius", o->radius_m, "Analyse only the square of side 2 R about it, m (as in analyze)")
        ->check(finite_in(1e-9, 1e12, "m"));
    sub->add_flag("--outline", o->outline,
                  "CRATER is an outline (a GIS polygon or a mask raster, as analyze --outline): only the three "
                  "planform descriptors are compared");
    sub->add_flag("--json", o->json, "Print the matches, interval and descriptors as one JSON object on stdout");
    registry.push_back({sub, [o] { return compare(*o); }});
}

}  // namespace cratersim::app
