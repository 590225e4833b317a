// SPDX-License-Identifier: MIT
// The morphology pipeline (see analyze.h).
#include "morphology/analyze.h"

#include <cmath>

namespace cratersim::morphology {

std::string to_string(GrainDiameterSource source)
{
    switch (source) {
        case GrainDiameterSource::Given: return "given";
        case GrainDiameterSource::Estimated: return "estimated";
        case GrainDiameterSource::Unknown: return "unknown";
    }
    return "unknown";
}

CraterAnalysis analyze(const GrainField& grains, const AnalysisOptions& options)
{
    AnalysisOptions o = options;
    if (!(o.crater.grain_diameter_m > 0)) o.crater.grain_diameter_m = mean_grain_diameter(grains);
    if (!o.crater.impact_point) o.crater.impact_point = PlanePoint{0.0, 0.0};
    return analyze(rasterize_top_surface(grains, o.raster), o);
}

CraterAnalysis analyze(ElevationMap map, const AnalysisOptions& options)
{
    if (options.window_radius_m) {
        const PlanePoint centre = options.crater.impact_point.value_or(PlanePoint{
            map.origin_x_m + 0.5 * map.cols * map.cell_size_m, map.origin_z_m + 0.5 * map.rows * map.cell_size_m});
        map = crop_map(map, centre, *options.window_radius_m);
    }
    CraterAnalysis a;
    ReferenceOptions ro = options.reference;
    if (!ro.centre) ro.centre = options.crater.impact_point;
    a.reference = measure_reference_level(map, ro);
    CraterOptions co = options.crater;
    if (co.grain_diameter_m > 0) {
        a.grain_diameter_source = GrainDiameterSource::Given;
    } else if (options.estimate_grain_diameter && a.reference.valid) {
        a.grain_scale = estimate_grain_scale(map, a.reference);
        if (a.grain_scale->grain_field) {
            a.grain_diameter_source = GrainDiameterSource::Estimated;
            co.grain_diameter_m = a.grain_scale->diameter_m;
            if (ro.fit_plane && !options.plane_for_grain_fields) {
                ro.fit_plane = false;
                a.reference = measure_reference_level(map, ro);
            }
        }
    }
    a.grain_diameter_m = co.grain_diameter_m;
    a.map = std::move(map);
    if (!a.reference.valid) {
        a.crater.status = CraterStatus::NoData;
        a.crater.message = "undisturbed level not measurable: " + a.reference.message;
        return a;
    }
    level_map(a.map, a.reference);
    if (!(co.roughness_m > 0)) co.roughness_m = a.reference.roughness_m;
    a.crater = measure_crater(a.map, co);
    if (a.crater.status == CraterStatus::Found) a.shape = classify_shape(a.crater.metrics, options.shape);
    return a;
}

CraterAnalysis analyze(const std::vector<PlanePoint>& outline, double grain_diameter_m, const ShapeThresholds& shape)
{
    CraterAnalysis a;
    a.crater = measure_outline(outline, grain_diameter_m);
    if (grain_diameter_m > 0) {
        a.grain_diameter_source = GrainDiameterSource::Given;
        a.grain_diameter_m = grain_diameter_m;
    }
    if (a.crater.status == CraterStatus::Found) a.shape = classify_shape(a.crater.metrics, shape);
    return a;
}

Metrics CraterAnalysis::metrics() const
{
    Metrics m = {{"reference_level_m", reference.level_m}, {"reference_roughness_m", reference.roughness_m}};
    if (crater.status != CraterStatus::Found) return m;
    for (auto& kv : to_metrics(crater.metrics)) m.push_back(std::move(kv));
    return m;
}

Classification CraterAnalysis::classification() const
{
    Classification c = shape.to_classification();
    if (crater.status != CraterStatus::Found) c.label = to_string(ShapeClass::None);
    return c;
}

Report analysis_report(const CraterAnalysis& a)
{
    Report r;
    r.add("status", to_string(a.crater.status));
    r.add("message", a.crater.message);
    r.add("shape_class", a.classification().label);
    r.add("shape_margin", a.shape.margin);
    r.add("nearest_boundary", a.shape.nearest_boundary);
    for (const auto& [k, v] : a.metrics()) r.add(k, v);
    Report& gd = r.child("grain_diameter");
    gd.add("source", to_string(a.grain_diameter_source));
    gd.add("diameter_m", a.grain_diameter_m);
    if (a.grain_scale) {
        const GrainScale& g = *a.grain_scale;
        gd.add("grain_field", g.grain_field);
        gd.add("estimated_m", g.diameter_m);
        gd.add("caps", static_cast<std::int64_t>(g.caps));
        gd.add("cap_radius_m", g.cap_radius_m);
        gd.add("cap_radius_q25_m", g.cap_radius_q25_m);
        gd.add("cap_radius_q75_m", g.cap_radius_q75_m);
        gd.add("relief_ratio", g.relief_ratio);
        gd.add("message", g.message);
    }
    Report& map = r.child("map");
    map.add("rows", a.map.rows);
    map.add("cols", a.map.cols);
    map.add("cell_size_m", a.map.cell_size_m);
    map.add("origin_x_m", a.map.origin_x_m);
    map.add("origin_z_m", a.map.origin_z_m);
    map.add("reference_inner_radius_m", a.reference.inner_radius_m);
    map.add("reference_outer_radius_m", a.reference.outer_radius_m);
    map.add("reference_cells", static_cast<std::int64_t>(a.reference.cells));
    map.add("reference_surface", a.reference.plane ? "plane" : "level");
    if (a.reference.plane) {
        map.add("reference_slope_x", a.reference.slope_x);
        map.add("reference_slope_z", a.reference.slope_z);
        map.add("reference_slope_percent", 100.0 * std::hypot(a.reference.slope_x, a.reference.slope_z));
        map.add("reference_plane_cells", static_cast<std::int64_t>(a.reference.plane_inliers));
        map.add("reference_residual_m", a.reference.roughness_m);
    }
    if (a.crater.status == CraterStatus::Found) {
        Report& f = r.child("shape_features");
        for (const auto& [k, v] : a.classification().features) f.add(k, v);
        Report& p = r.child("width_profile");
        p.add("axis_x", a.crater.metrics.profile.axis_x);
        p.add("axis_z", a.crater.metrics.profile.axis_z);
        p.add("s_m", a.crater.metrics.profile.s_m);
        p.add("width_m", a.crater.metrics.profile.width_m);
    }
    return r;
}

}  // namespace cratersim::morphology
