// SPDX-License-Identifier: MIT
// `cratersim analyze`: elevation map, crater metrics and shape class of a run or an external DEM.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "app/command.h"
#include "app/run_analysis.h"
#include "core/errors.h"
#include "core/report.h"
#include "morphology/analyze.h"
#include "morphology/dem_io.h"
#include "io/run_file.h"

namespace cratersim::app {

namespace {

struct AnalyzeOptions {
    std::string run_path;  // RUN.h5
    std::string dem_path;  // --dem FILE
    std::optional<double> pixel_size_m, z_scale_m, impact_x_m, impact_z_m;
    double z_offset_m = 0.0;
    double grain_diameter_m = 0.0;
    double threshold_m = 0.0;
    std::string out_dir;
    bool json = false;
};

void write_outputs(const morphology::CraterAnalysis& a, const Report& report, const std::string& dir)
{
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create " + dir + ": " + ec.message());
    const fs::path d(dir);
    morphology::write_geotiff(a.map, (d / "elevation.tif").string());
    morphology::write_png16(a.map, (d / "elevation_16bit.png").string());
    morphology::write_color_png(a.map, (d / "elevation_color.png").string(), a.crater.outline);
    std::ofstream json(d / "analysis.json");
    json << report.to_json();
    if (!json) throw IoError("cannot write " + (d / "analysis.json").string());
}

int analyze(const AnalyzeOptions& o)
{
    if (o.run_path.empty() == o.dem_path.empty())
        throw InputError("analyze: give either a run file (RUN.h5) or --dem FILE");
    morphology::AnalysisOptions ao;
    ao.crater.grain_diameter_m = o.grain_diameter_m;
    ao.crater.depth_threshold_m = o.threshold_m;
    if (o.impact_x_m || o.impact_z_m) ao.crater.impact_point = morphology::PlanePoint{o.impact_x_m.value_or(0.0), o.impact_z_m.value_or(0.0)};

    if (!o.run_path.empty()) {
        if (o.pixel_size_m || o.z_scale_m)
            throw InputError("analyze: --pixel-size and --z-scale apply to --dem only (a run file's grid is set by "
                             "the grains)");
        RunFile run = read_run_file(o.run_path);
        const morphology::CraterAnalysis a = analyze_run(run, o.run_path, ao);
        Report report = morphology::analysis_report(a);
        report.add("source", o.run_path);
        if (!o.out_dir.empty()) write_outputs(a, report, o.out_dir);
        run.elevation = a.map;
        run.crater_metrics = a.metrics();
        run.crater_class = a.classification();
        write_run_file(o.run_path, run);  // atomic: the old file stays whole until the new one is
        std::fputs(o.json ? report.to_json().c_str() : report.to_text().c_str(), stdout);
        return 0;
    }

    morphology::DemReadOptions read;
    read.pixel_size_m = o.pixel_size_m;
    read.png_scale_m = o.z_scale_m;
    read.png_offset_m = o.z_offset_m;
    const morphology::CraterAnalysis a = morphology::analyze(morphology::read_dem(o.dem_path, read), ao);

    Report report = morphology::analysis_report(a);
    report.add("source", o.dem_path);
    if (!o.out_dir.empty()) write_outputs(a, report, o.out_dir);
    std::fputs(o.json ? report.to_json().c_str() : report.to_text().c_str(), stdout);
    return 0;
}

}  // namespace

void add_analyze_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<AnalyzeOptions>();
    CLI::App* sub = cli.add_subcommand(
        "analyze", "Elevation map, crater region, metrics (area, perimeter, D_eq, L_x, L_z, depth, volume, rim, "
                   "ellipse, width profile) and shape class of a run file or an external elevation map");
    sub->add_option("run", o->run_path, "Run file (HDF5): the map, metrics and class are written back into it");
    sub->add_option("--dem", o->dem_path, "External elevation map: GeoTIFF (or any GDAL raster) or 16-bit PNG")
        ->check(CLI::ExistingFile);
    sub->add_option("--pixel-size", o->pixel_size_m, "Pixel size, m (overrides the file's)")->check(CLI::PositiveNumber);
    sub->add_option("--z-scale", o->z_scale_m, "PNG without metadata: elevation per count, m")->check(CLI::PositiveNumber);
    sub->add_option("--z-offset", o->z_offset_m, "PNG without metadata: elevation of count 0, m");
    sub->add_option("--grain-diameter", o->grain_diameter_m,
                    "Mean grain diameter d, m (sets the depth threshold d/2, the closing disk d and the minimum "
                    "area pi d^2); default: unknown, thresholds from the far-field roughness")
        ->check(CLI::PositiveNumber);
    sub->add_option("--threshold", o->threshold_m, "Depth below the undisturbed level that defines the crater, m")
        ->check(CLI::PositiveNumber);
    sub->add_option("--impact-x", o->impact_x_m, "Impact point x, m (default: map centre)");
    sub->add_option("--impact-z", o->impact_z_m, "Impact point z, m (default: map centre)");
    sub->add_option("--out-dir", o->out_dir,
                    "Write elevation.tif, elevation_16bit.png, elevation_color.png and analysis.json here");
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    registry.push_back({sub, [o] { return analyze(*o); }});
}

}  // namespace cratersim::app
