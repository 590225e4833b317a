// SPDX-License-Identifier: MIT
// `cratersim analyze`: elevation map, crater metrics and shape class of a run or an external DEM.
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/command.h"
#include "app/validators.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/output_file.h"
#include "core/report.h"
#include "io/run_file.h"
#include "morphology/analyze.h"
#include "morphology/dem_io.h"
#include "morphology/outline_io.h"
#include "morphology/shape_class.h"
#include "pipeline/run_analysis.h"

namespace cratersim::app {

namespace {

namespace fs = std::filesystem;

struct AnalyzeOptions {
    std::string run_path;  // RUN.h5
    std::string dem_path;  // --dem FILE
    std::string outline_path;  // --outline FILE
    std::optional<std::int64_t> feature;  // --feature FID
    std::optional<double> pixel_size_m, z_scale_m, impact_x_m, impact_z_m;
    std::vector<double> center_lonlat_deg;  // --center-lonlat LON,LAT
    std::vector<double> center_m;  // --center X,Z
    std::optional<double> radius_m;  // --radius R
    double z_offset_m = 0.0;
    std::string grain_diameter = "auto";  // --grain-diameter D | auto | none
    double threshold_m = 0.0;
    double max_cells = static_cast<double>(morphology::kDefaultMaxDemCells);
    std::string out_dir;
    bool json = false;
    bool level_only = false;  // --level: a level, not a plane, for --dem
    bool plane = false;  // --plane: a plane even for a grain-field map (--grain-diameter)
};

constexpr const char* kOutputs[] = {"elevation.tif", "elevation_16bit.png", "elevation_color.png", "analysis.json"};

/// Refuses, before any work, an --out-dir that could not be made or written: a file in its
/// place, or no writable folder to create it in.
void check_out_dir(const std::string& dir)
{
    if (dir.empty()) throw InputError("--out-dir: empty folder name");
    fs::path p = resolve_links(dir);
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    if (fs::exists(st)) {
        if (!fs::is_directory(st)) throw InputError("--out-dir " + dir + ": exists and is not a folder");
        if (::access(p.c_str(), W_OK | X_OK) != 0) throw InputError("--out-dir " + dir + ": folder is not writable");
        for (const char* name : kOutputs) check_output_file((p / name).string(), "--out-dir " + dir + ":");
        return;
    }
    // To be created: the nearest existing ancestor must be a writable folder.
    fs::path up = p.parent_path();
    while (!up.empty() && !fs::exists(fs::symlink_status(up, ec))) up = up.parent_path();
    const fs::path base = up.empty() ? fs::path(".") : up;
    if (!fs::is_directory(base, ec)) throw InputError("--out-dir " + dir + ": " + base.string() + " is not a folder");
    if (::access(base.c_str(), W_OK | X_OK) != 0)
        throw InputError("--out-dir " + dir + ": cannot create it: " + base.string() + " is not writable");
}

/// The four outputs, written into a temporary folder first and moved into `dir` only when all
/// are complete: a failure leaves `dir` as it was.
void write_outputs(const morphology::CraterAnalysis& a, const Report& report, const std::string& dir)
{
    const fs::path final = resolve_links(dir);
    std::error_code ec;
    const bool existed = fs::is_directory(final, ec);
    // Inside the folder when it exists (renames stay on its file system), else beside it.
    const fs::path staging_name = existed ? final / ".cratersim" : final;
    remove_stale_temporaries(staging_name.string());
    if (!existed && final.has_parent_path()) {
        fs::create_directories(final.parent_path(), ec);
        if (ec) throw IoError("cannot create " + final.parent_path().string() + ": " + ec.message());
    }
    Temporary staging(temporary_path(staging_name.string()), true);
    if (!fs::create_directory(staging.path(), ec) || ec)
        throw IoError("cannot create " + staging.path() + ": " + (ec ? ec.message() : "it exists"));
    const fs::path s(staging.path());
    for (const char* name : kOutputs) staging.add_file((s / name).string());
    morphology::write_geotiff(a.map, (s / "elevation.tif").string());
    morphology::write_png16(a.map, (s / "elevation_16bit.png").string());
    morphology::write_color_png(a.map, (s / "elevation_color.png").string(), a.crater.outline);
    write_text_atomically((s / "analysis.json").string(), report.to_json());
    if (existed) {
        for (const char* name : kOutputs) {
            const fs::path target = final / name;
            copy_mode(target.string(), (s / name).string());
            fs::rename(s / name, target, ec);
            if (ec)
                throw IoError("cannot move " + (s / name).string() + " to " + target.string() + ": " + ec.message());
        }
    } else {
        fs::rename(s, final, ec);
        if (ec) throw IoError("cannot move " + s.string() + " to " + final.string() + ": " + ec.message());
        staging.release();
    }
}

/// A run file that analyze may rewrite: writable, in a writable folder, its sidecar too.
void check_rewritable(const std::string& run_path)
{
    // Missing, foreign or damaged files are refused by read_run_file with their reason.
    if (::access(run_path.c_str(), F_OK) != 0) return;
    check_output_file(run_path, "");
    const std::string real = resolve_links(run_path);
    check_output_file(io::xdmf_path(real), "");
    struct stat st {};
    if (::stat(real.c_str(), &st) == 0 && st.st_nlink > 1)
        log_warn("analyze: " + run_path + " has " + std::to_string(st.st_nlink) +
                 " hard links: the rewritten file takes this name only; the other names keep the file as it was");
}

/// `--outline FILE`: the planform metrics and class of a crater mapped elsewhere.
int analyze_outline(const AnalyzeOptions& o)
{
    if (!o.out_dir.empty())
        throw InputError("analyze: --out-dir writes maps; an --outline has none (use --json for its metrics)");
    if (o.z_scale_m || o.threshold_m > 0 || o.radius_m || !o.center_m.empty() || !o.center_lonlat_deg.empty())
        throw InputError(
            "analyze: --z-scale, --threshold, --center, --center-lonlat and --radius apply to maps, not to an "
            "--outline");
    morphology::OutlineReadOptions read;
    read.feature = o.feature;
    read.pixel_size_m = o.pixel_size_m;
    morphology::OutlineInfo info;
    const std::vector<morphology::PlanePoint> outline = morphology::read_outline(o.outline_path, read, &info);
    const morphology::CraterAnalysis a = morphology::analyze(outline, grain_diameter_value(o.grain_diameter));
    if (a.crater.status != morphology::CraterStatus::Found)
        throw InputError("analyze: " + o.outline_path + ": " + a.crater.message);
    log_info("analyze: " + o.outline_path + ": " + info.kind + " (" + info.driver + "), " + info.projection);
    Report report = morphology::analysis_report(a);
    report.add("source", o.outline_path);
    Report& src = report.child("outline_source");
    src.add("kind", info.kind);
    src.add("driver", info.driver);
    src.add("crs", info.crs);
    src.add("feature", static_cast<std::int64_t>(info.feature));
    src.add("points", static_cast<std::int64_t>(info.points));
    src.add("projection", info.projection);
    std::fputs(o.json ? report.to_json().c_str() : report.to_text().c_str(), stdout);
    return 0;
}

int analyze(const AnalyzeOptions& o)
{
    if (!o.run_path.empty() + !o.dem_path.empty() + !o.outline_path.empty() != 1)
        throw InputError("analyze: give one of a run file (RUN.h5), --dem FILE or --outline FILE");
    if (!o.outline_path.empty()) return analyze_outline(o);
    morphology::AnalysisOptions ao;
    ao.crater.grain_diameter_m = grain_diameter_value(o.grain_diameter);
    ao.crater.depth_threshold_m = o.threshold_m;
    if (o.impact_x_m || o.impact_z_m)
        ao.crater.impact_point = morphology::PlanePoint{o.impact_x_m.value_or(0.0), o.impact_z_m.value_or(0.0)};
    if (!o.center_m.empty()) ao.crater.impact_point = morphology::PlanePoint{o.center_m[0], o.center_m[1]};
    ao.window_radius_m = o.radius_m;

    if (!o.run_path.empty()) {
        if (o.pixel_size_m || o.z_scale_m)
            throw InputError(
                "analyze: --pixel-size and --z-scale apply to --dem only (a run file's grid is set by "
                "the grains)");
        check_rewritable(o.run_path);
        if (!o.out_dir.empty()) check_out_dir(o.out_dir);
        io::RunFile run = io::read_run_file(o.run_path);
        const morphology::CraterAnalysis a = pipeline::analyze_run(run, o.run_path, ao);
        Report report = morphology::analysis_report(a);
        report.add("source", o.run_path);
        const std::optional<morphology::FateDecision> fate = pipeline::run_fate(run);
        if (fate) report.child("fate") = morphology::fate_report(*fate);
        if (!o.out_dir.empty()) write_outputs(a, report, o.out_dir);
        run.elevation = a.map;
        run.crater_metrics = a.metrics();
        run.crater_class = a.classification();
        if (fate) run.fate = fate->classification();
        io::write_run_file(o.run_path, run);  // atomic: the old file stays whole until the new one is
        std::fputs(o.json ? report.to_json().c_str() : report.to_text().c_str(), stdout);
        return 0;
    }

    if (!o.out_dir.empty()) check_out_dir(o.out_dir);
    // Real terrain slopes; a grain-field map (its grain size given) is of a bed level by
    // construction, whose far field a plane would tilt towards the ejecta (3.5 % on the default
    // scene's crater, which then measures 7 % larger).
    // A map of unknown grain size is read for one (`auto`): a grain field found there is levelled
    // as a bed unless --plane.
    ao.reference.fit_plane = o.plane || (!o.level_only && !(ao.crater.grain_diameter_m > 0));
    ao.estimate_grain_diameter = o.grain_diameter == "auto";
    ao.plane_for_grain_fields = o.plane;
    morphology::DemReadOptions read;
    read.pixel_size_m = o.pixel_size_m;
    read.z_scale_m = o.z_scale_m;
    read.z_offset_m = o.z_offset_m;
    read.max_cells = static_cast<std::uint64_t>(o.max_cells);
    if (!o.center_lonlat_deg.empty()) {
        read.center_lonlat_deg = std::array<double, 2>{o.center_lonlat_deg[0], o.center_lonlat_deg[1]};
        // The map is reprojected about that point: the crater sought is at the origin.
        if (!ao.crater.impact_point) ao.crater.impact_point = morphology::PlanePoint{0.0, 0.0};
    }
    // --radius: only the window is read (a mosaic larger than memory), about the crater sought.
    read.window_radius_m = o.radius_m;
    if (ao.crater.impact_point)
        read.window_centre_m = std::array<double, 2>{ao.crater.impact_point->x_m, ao.crater.impact_point->z_m};
    morphology::DemInfo info;
    const ElevationMap map = morphology::read_dem(o.dem_path, read, &info);
    for (const std::string& n : info.notes) log_info("analyze: " + o.dem_path + ": " + n);
    if (!info.reprojection.empty()) log_info("analyze: " + o.dem_path + ": " + info.reprojection);
    morphology::CraterAnalysis a;
    try {
        a = morphology::analyze(map, ao);
    } catch (const InputError& e) {  // the one refusal analyze has for a read map: a window off it
        throw InputError("analyze: " + o.dem_path + ": --radius: " + e.what());
    }

    Report report = morphology::analysis_report(a);
    report.add("source", o.dem_path);
    report.child("dem").append(morphology::dem_report(info));
    if (!o.out_dir.empty()) write_outputs(a, report, o.out_dir);
    std::fputs(o.json ? report.to_json().c_str() : report.to_text().c_str(), stdout);
    return 0;
}

}  // namespace

void add_analyze_command(CLI::App& cli, Registry& registry)
{
    auto o = std::make_shared<AnalyzeOptions>();
    CLI::App* sub = cli.add_subcommand(
        "analyze",
        "Elevation map, crater region, metrics (area, perimeter, D_eq, L_x, L_z, depth, volume, rim, "
        "ellipse, width profile) and shape class of a run file or an external elevation map");
    sub->add_option("run", o->run_path,
                    "Run file (HDF5): the map, metrics, class and the projectile's fate (by this build's rules) are "
                    "written back into it");
    sub->add_option("--dem", o->dem_path,
                    "External elevation map: GeoTIFF (or any GDAL raster) or 16-bit PNG; 8-bit images need --z-scale")
        ->check(readable_file());
    sub->add_option("--outline", o->outline_path,
                    "A crater outline mapped elsewhere: a polygon in a GIS vector file (GeoJSON, Shapefile, "
                    "GeoPackage, ...) or a mask raster (non-zero cells: the crater); planform metrics and class")
        ->check(readable_file());
    sub->add_option("--feature", o->feature, "With --outline (vector files): the feature (FID) whose polygon to read")
        ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 52));
    sub->add_option("--pixel-size", o->pixel_size_m, "Pixel size, m (overrides the file's)")
        ->check(finite_in(1e-9, 1e5, "m"));
    CLI::Option* z_scale =
        sub->add_option("--z-scale", o->z_scale_m,
                        "Elevation per count, m (any raster; replaces the file's scale; required for 8-bit images "
                        "and PNGs without our metadata)")
            ->check(finite_in(1e-12, 1e4, "m"));
    sub->add_option("--z-offset", o->z_offset_m, "With --z-scale: elevation of count 0, m")
        ->check(finite_in(-1e7, 1e7, "m"))
        ->needs(z_scale);
    sub->add_option("--grain-diameter", o->grain_diameter,
                    "Mean grain diameter d, m (sets the depth threshold d/2, the closing disk d and the minimum "
                    "area pi d^2); auto: read from the map's far-field grain caps when it is a grain field "
                    "(reported under grain_diameter), else unknown; none: unknown, thresholds from the far-field "
                    "roughness (terrain). Run files: the grains' mean")
        ->check(grain_diameter_choice())
        ->capture_default_str();
    sub->add_option("--threshold", o->threshold_m, "Depth below the undisturbed level that defines the crater, m")
        ->check(finite_in(1e-12, 1e4, "m"));
    CLI::Option* impact_x = sub->add_option("--impact-x", o->impact_x_m, "Impact point x, m (default: map centre)")
                                ->check(finite_in(-1e12, 1e12, "m"));
    CLI::Option* impact_z = sub->add_option("--impact-z", o->impact_z_m, "Impact point z, m (default: map centre)")
                                ->check(finite_in(-1e12, 1e12, "m"));
    CLI::Option* center =
        sub->add_option("--center", o->center_m,
                        "The crater sought: X,Z in the map's frame, m (as --json reports centroid_x_m, "
                        "centroid_z_m); the region there or nearest it is measured (default: the map's centre)")
            ->delimiter(',')
            ->expected(2)
            ->check(finite_in(-1e12, 1e12, "m"))
            ->excludes(impact_x)
            ->excludes(impact_z);
    sub->add_option("--radius", o->radius_m,
                    "Analyse only the square of side 2 R about the crater sought (--center, --center-lonlat, "
                    "else the map's centre), so that one crater of a large tile is measured, m; the level is "
                    "measured 0.70-0.95 R from it: give three to four crater radii (beyond the continuous ejecta)")
        ->check(finite_in(1e-9, 1e12, "m"));
    CLI::Option* center_lonlat =
        sub->add_option(
               "--center-lonlat", o->center_lonlat_deg,
               "Geographic rasters (degrees): the crater's longitude and latitude, deg; the map is reprojected "
               "to metres about it (default: about the raster's centre) and the crater there is measured")
            ->delimiter(',')
            ->expected(2)
            ->check(finite_in(-360.0, 360.0, "deg"));
    center_lonlat->excludes(center);
    sub->add_option(
           "--max-cells", o->max_cells,
           "Largest external raster read, cells (rows x cols; about 35 bytes each in the analysis; with --radius, "
           "the window's)")
        ->check(finite_in(1.0, 1e10, "cells"))
        ->capture_default_str();
    sub->add_option("--out-dir", o->out_dir,
                    "Write elevation.tif, elevation_16bit.png, elevation_color.png and analysis.json here");
    CLI::Option* level = sub->add_flag(
        "--level", o->level_only,
        "With --dem: take the undisturbed surface as a level (the far field's median), not the robust plane "
        "fitted there (a regional slope removed), which is the default unless --grain-diameter gives, or finds "
        "(auto), that the map is of a grain bed");
    sub->add_flag("--plane", o->plane, "With --dem: fit the plane even for a grain-field map (--grain-diameter)")
        ->excludes(level);
    sub->add_flag("--json", o->json, "Print one JSON object on stdout");
    registry.push_back({sub, [o] { return analyze(*o); }});
}

}  // namespace cratersim::app
