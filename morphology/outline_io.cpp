// SPDX-License-Identifier: MIT
// Crater outlines from GIS vector files (OGR) and mask rasters (see outline_io.h).
#include "morphology/outline_io.h"

#include <cmath>
#include <memory>

#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_geometry.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include "core/errors.h"
#include "morphology/crater.h"
#include "morphology/dem_io.h"
#include "morphology/detail/text.h"

namespace cratersim::morphology {

namespace {

[[noreturn]] void refuse(const std::string& path, const std::string& why) { throw InputError(path + ": " + why); }

/// GDAL's messages kept off stderr while it is asked what a file is.
struct QuietErrors {
    QuietErrors() { CPLPushErrorHandler(CPLQuietErrorHandler); }
    ~QuietErrors() { CPLPopErrorHandler(); }
    QuietErrors(const QuietErrors&) = delete;
    QuietErrors& operator=(const QuietErrors&) = delete;
};

struct DatasetCloser {
    void operator()(GDALDataset* d) const { GDALClose(d); }
};

/// The exterior ring of a polygon, or of a multipolygon's largest part; nullptr for other geometry.
const OGRLinearRing* exterior_ring(const OGRGeometry* g)
{
    if (!g) return nullptr;
    switch (wkbFlatten(g->getGeometryType())) {
        case wkbPolygon: return g->toPolygon()->getExteriorRing();
        case wkbMultiPolygon: {
            const OGRMultiPolygon* mp = g->toMultiPolygon();
            const OGRPolygon* best = nullptr;
            for (const OGRPolygon* p : *mp)
                if (!best || p->get_Area() > best->get_Area()) best = p;
            return best ? best->getExteriorRing() : nullptr;
        }
        default: return nullptr;
    }
}

std::vector<PlanePoint> read_vector(const std::string& path, GDALDataset* ds, const OutlineReadOptions& o,
                                    OutlineInfo& info)
{
    info.kind = "vector";
    info.driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "";
    if (ds->GetLayerCount() < 1) refuse(path, "a vector file without layers: no outline in it");
    OGRLayer* layer = ds->GetLayer(0);
    std::unique_ptr<OGRFeature> feature;
    const OGRLinearRing* ring = nullptr;
    if (o.feature) {
        feature.reset(layer->GetFeature(*o.feature));
        if (!feature)
            refuse(path, detail::sformat("--feature %lld: no such feature in layer '%s'",
                                         static_cast<long long>(*o.feature), layer->GetName()));
        ring = exterior_ring(feature->GetGeometryRef());
        if (!ring) refuse(path, detail::sformat("--feature %lld is no polygon", static_cast<long long>(*o.feature)));
    } else {
        layer->ResetReading();
        while (true) {
            feature.reset(layer->GetNextFeature());
            if (!feature) break;
            if ((ring = exterior_ring(feature->GetGeometryRef()))) break;
        }
        if (!ring) refuse(path, std::string("no polygon in layer '") + layer->GetName() + "' (the crater's outline)");
    }
    info.feature = feature->GetFID();
    const int n = ring->getNumPoints();
    std::vector<double> x(static_cast<std::size_t>(n)), y(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        x[static_cast<std::size_t>(i)] = ring->getX(i);
        y[static_cast<std::size_t>(i)] = ring->getY(i);
        if (!std::isfinite(x[static_cast<std::size_t>(i)]) || !std::isfinite(y[static_cast<std::size_t>(i)]))
            refuse(path, detail::sformat("point %d of the outline is not finite", i));
    }
    const OGRSpatialReference* layer_srs = layer->GetSpatialRef();
    info.crs = layer_srs && layer_srs->GetName() ? layer_srs->GetName() : "none";
    if (layer_srs && layer_srs->IsGeographic()) {
        OGRSpatialReference src(*layer_srs);
        src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);  // x = longitude, y = latitude
        double lon0 = 0, lat0 = 0;
        for (int i = 0; i < n; ++i) lon0 += x[static_cast<std::size_t>(i)], lat0 += y[static_cast<std::size_t>(i)];
        lon0 /= n, lat0 /= n;
        const std::string proj =
            detail::sformat("+proj=aeqd +lat_0=%.12g +lon_0=%.12g +x_0=0 +y_0=0 +R=%.12g +units=m +no_defs", lat0, lon0,
                            src.GetSemiMajor());
        OGRSpatialReference dst;
        if (dst.importFromProj4(proj.c_str()) != OGRERR_NONE) refuse(path, "cannot build the projection " + proj);
        dst.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&src, &dst));
        if (!ct || !ct->Transform(n, x.data(), y.data()))
            refuse(path, "geographic outline (degrees): OGR could not project it to metres (" + proj + ")");
        info.projection = detail::sformat(
            "projected by OGR from degrees to an azimuthal equidistant projection centred on lon %.8g, lat %.8g "
            "deg on a sphere of R = %.10g m",
            lon0, lat0, src.GetSemiMajor());
    } else if (layer_srs && layer_srs->IsProjected()) {
        const double unit = layer_srs->GetLinearUnits();
        if (!(unit > 0)) refuse(path, "projected CRS without a linear unit");
        for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] *= unit, y[static_cast<std::size_t>(i)] *= unit;
        info.projection = detail::sformat("projected CRS, linear unit %.10g m", unit);
    } else {
        info.projection = "no CRS: coordinates taken as metres";
    }
    std::vector<PlanePoint> out;
    out.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) out.push_back({x[static_cast<std::size_t>(i)], y[static_cast<std::size_t>(i)]});
    return out;
}

std::vector<PlanePoint> read_mask(const std::string& path, const OutlineReadOptions& o, OutlineInfo& info)
{
    info.kind = "mask";
    DemReadOptions read;
    read.pixel_size_m = o.pixel_size_m;
    read.z_scale_m = 1.0;  // counts: zero outside, anything else inside
    DemInfo dem;
    ElevationMap map = read_dem(path, read, &dem);
    info.driver = dem.driver;
    info.crs = dem.crs.empty() ? "none" : dem.crs;
    info.projection = dem.reprojection.empty() ? "pixel size " + dem.pixel_size_source : dem.reprojection;
    std::size_t inside = 0;
    for (float& v : map.elevation_m) {
        const bool in = std::isfinite(v) && v > 0.0f;
        v = in ? -1.0f : 0.0f;
        inside += in;
    }
    if (inside == 0) refuse(path, "the mask has no non-zero cell: no crater in it");
    map.reference_level_m = 0.0;
    CraterOptions co;
    co.depth_threshold_m = 0.5;  // the crossing halfway between an inside and an outside cell centre
    co.closing_diameter_m = map.cell_size_m;  // the mask as drawn
    co.min_area_m2 = map.cell_size_m * map.cell_size_m;
    CraterMeasurement m = measure_crater(map, co);
    if (m.status != CraterStatus::Found) refuse(path, "no outline in the mask: " + m.message);
    return m.outline;
}

}  // namespace

std::vector<PlanePoint> read_outline(const std::string& path, const OutlineReadOptions& options, OutlineInfo* info)
{
    OutlineInfo local;
    OutlineInfo& i = info ? *info : local;
    GDALAllRegister();
    std::unique_ptr<GDALDataset, DatasetCloser> ds;
    {
        QuietErrors quiet;
        ds.reset(static_cast<GDALDataset*>(
            GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
    }
    std::vector<PlanePoint> out;
    if (ds && ds->GetLayerCount() > 0) out = read_vector(path, ds.get(), options, i);
    else out = read_mask(path, options, i);  // a raster, or refused by read_dem with its reason
    i.points = out.size();
    return out;
}

}  // namespace cratersim::morphology
