// SPDX-License-Identifier: MIT
// Crater extraction (OpenCV: closing, connected components, contours, distance transform) and
// metrics (CGAL: simplicity of the sub-cell outline and its convex hull, with exact predicates).
#include "morphology/crater.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/convex_hull_2.h>
#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "morphology/detail/cv_adapters.h"
#include "morphology/detail/polygon.h"
#include "morphology/detail/stats.h"
#include "morphology/detail/text.h"

namespace cratersim::morphology {

std::string to_string(CraterStatus status)
{
    switch (status) {
        case CraterStatus::Found: return "found";
        case CraterStatus::NoCrater: return "no_crater";
        case CraterStatus::NoData: return "no_data";
    }
    return "unknown";
}

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

/// Width of the band along no-data and the map's edge kept out of the region's growth, in closing
/// diameters (d, or 3 cells when d is unknown): a wall's looser grain or so, with room.
constexpr double kWallBandClosings = 1.5;

struct Derived {
    double threshold_m, closing_cells, min_area_m2;
};

Derived derive(const ElevationMap& map, const CraterOptions& o)
{
    const double d = o.grain_diameter_m, cell = map.cell_size_m;
    const double side = std::max(map.rows, map.cols) * cell;
    Derived r{};
    r.threshold_m = o.depth_threshold_m > 0 ? o.depth_threshold_m
                    : d > 0                 ? 0.5 * d
                                            : std::max(4.0 * o.roughness_m, 1e-6 * side);
    const double close_m = o.closing_diameter_m > 0 ? o.closing_diameter_m : d > 0 ? d : 3.0 * cell;
    r.closing_cells = close_m / cell;
    r.min_area_m2 = o.min_area_m2 > 0 ? o.min_area_m2 : d > 0 ? M_PI * d * d : 16.0 * cell * cell;
    return r;
}

/// Bilinear sample of `g` at (col, row) in cell units (cell centres at integers); outside: `outside`.
double sample(const cv::Mat& g, double col, double row, double outside)
{
    const int c0 = static_cast<int>(std::floor(col)), r0 = static_cast<int>(std::floor(row));
    const double fc = col - c0, fr = row - r0;
    const auto at = [&](int r, int c) {
        return (r < 0 || c < 0 || r >= g.rows || c >= g.cols) ? outside : static_cast<double>(g.at<float>(r, c));
    };
    return (1 - fr) * ((1 - fc) * at(r0, c0) + fc * at(r0, c0 + 1)) +
           fr * ((1 - fc) * at(r0 + 1, c0) + fc * at(r0 + 1, c0 + 1));
}

/// Moves every contour point (a boundary cell of the region) along the outline's outward normal to
/// where g = depth - threshold crosses zero, the crossing nearest the cell edge (offset 0.5).
std::vector<cv::Point2d> refine_outline(const std::vector<cv::Point>& chain, const cv::Mat& region, const cv::Mat& g)
{
    const std::size_t n = chain.size();
    std::vector<cv::Point2d> normal(n);
    int outward_votes = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const cv::Point& a = chain[(i + n - 2) % n];
        const cv::Point& b = chain[(i + 2) % n];
        cv::Point2d t(b.x - a.x, b.y - a.y);
        const double len = std::hypot(t.x, t.y);
        normal[i] = len > 0 ? cv::Point2d(t.y / len, -t.x / len) : cv::Point2d(0, 0);
        const int c = static_cast<int>(std::lround(chain[i].x + 1.2 * normal[i].x));
        const int r = static_cast<int>(std::lround(chain[i].y + 1.2 * normal[i].y));
        const bool inside = r >= 0 && c >= 0 && r < region.rows && c < region.cols && region.at<std::uint8_t>(r, c);
        outward_votes += inside ? -1 : 1;
    }
    const double sign = outward_votes >= 0 ? 1.0 : -1.0;
    std::vector<cv::Point2d> out(n);
    for (std::size_t i = 0; i < n; ++i) {
        const cv::Point2d nn = normal[i] * sign;
        const cv::Point2d p(chain[i].x, chain[i].y);
        double best = 0.5, best_gap = std::numeric_limits<double>::infinity();
        double s_prev = -1.0, g_prev = sample(g, p.x + s_prev * nn.x, p.y + s_prev * nn.y, -1.0);
        for (int j = 1; j <= 10 && (nn.x != 0 || nn.y != 0); ++j) {
            const double s = -1.0 + 0.25 * j, gs = sample(g, p.x + s * nn.x, p.y + s * nn.y, -1.0);
            if (g_prev > 0 && gs <= 0) {
                const double cross = s_prev + (s - s_prev) * g_prev / (g_prev - gs);
                if (std::abs(cross - 0.5) < best_gap) best = cross, best_gap = std::abs(cross - 0.5);
            }
            s_prev = s, g_prev = gs;
        }
        out[i] = p + nn * best;
    }
    return out;
}

WidthProfile width_profile(const detail::Polygon& outline, const detail::PolygonMoments& mom, double orientation,
                           int stations)
{
    WidthProfile w;
    w.axis_x = std::cos(orientation);
    w.axis_z = std::sin(orientation);
    const PlanePoint c{mom.centroid_x_m, mom.centroid_z_m};
    detail::Polygon rel;
    rel.reserve(outline.size());
    for (const auto& q : outline) rel.push_back({q.x_m - c.x_m, q.z_m - c.z_m});
    const auto [lo, hi] = detail::projection_range(rel, w.axis_x, w.axis_z);
    w.start_x_m = c.x_m + lo * w.axis_x;
    w.start_z_m = c.z_m + lo * w.axis_z;
    for (int k = 0; k < stations; ++k) {
        const double s = lo + (k + 0.5) / stations * (hi - lo);
        w.s_m.push_back(s - lo);
        w.width_m.push_back(detail::chord_length(outline, c, w.axis_x, w.axis_z, s));
    }
    return w;
}

/// The crater's perimeter at the grain scale (CraterMetrics::perimeter_smooth_m): the map averaged
/// with a Gaussian of sigma = half the closing diameter (normalised over the valid cells), cut at the
/// same threshold, the cut's region that overlaps the crater most, its contour (through the centres
/// of its border cells, so pi cell is added: the parallel curve half a cell out, exact when convex)
/// smoothed along its arc over one closing diameter. -1 when the averaged map leaves no region
/// there (a crater of a few grains).
double grain_scale_perimeter(const ElevationMap& map, const cv::Mat& elev_full, const cv::Mat& valid_full,
                             const cv::Mat& region_full, const Derived& der)
{
    // Only the crater's surroundings: its bounding box and a margin of the averaging's reach (a
    // planetary map may hold 1e8 cells for one crater).
    const double sigma = 0.5 * der.closing_cells;
    const int margin = static_cast<int>(std::ceil(4.0 * sigma)) + 2;
    const cv::Rect box = cv::boundingRect(region_full);
    const cv::Rect roi = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
                         cv::Rect(0, 0, map.cols, map.rows);
    const cv::Mat elev = elev_full(roi), valid = valid_full(roi), region = region_full(roi);
    const int rows = roi.height, cols = roi.width;
    const double cell = map.cell_size_m;
    cv::Mat value(rows, cols, CV_32F), weight(rows, cols, CV_32F);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const float e = elev.at<float>(r, c);
            value.at<float>(r, c) = std::isnan(e) ? 0.0f : e;
            weight.at<float>(r, c) = std::isnan(e) ? 0.0f : 1.0f;
        }
    cv::GaussianBlur(value, value, cv::Size(0, 0), sigma);
    cv::GaussianBlur(weight, weight, cv::Size(0, 0), sigma);
    cv::Mat below = cv::Mat::zeros(rows, cols, CV_8U);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const float w = weight.at<float>(r, c);
            if (valid.at<std::uint8_t>(r, c) && w > 0.5f && value.at<float>(r, c) / w < -der.threshold_m)
                below.at<std::uint8_t>(r, c) = 255;
        }
    cv::Mat labels;
    const int n = cv::connectedComponents(below, labels, 8, CV_32S);
    std::vector<int> overlap(static_cast<std::size_t>(n), 0);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c)
            if (region.at<std::uint8_t>(r, c)) ++overlap[static_cast<std::size_t>(labels.at<int>(r, c))];
    overlap[0] = 0;
    const auto best = std::max_element(overlap.begin(), overlap.end());
    if (*best == 0) return -1.0;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(labels == static_cast<int>(best - overlap.begin()), contours, cv::RETR_EXTERNAL,
                     cv::CHAIN_APPROX_NONE);
    const auto longest = std::max_element(contours.begin(), contours.end(),
                                          [](const auto& a, const auto& b) { return a.size() < b.size(); });
    if (longest == contours.end() || longest->size() < 3) return -1.0;
    detail::Polygon outline;
    for (const auto& q : *longest) outline.push_back(cell_centre(map, q.y + roi.y, q.x + roi.x));
    return detail::smoothed_perimeter(outline, der.closing_cells * cell) + M_PI * cell;
}

/// The rim crest as crater databases record it (Robbins & Hynek): the highest point of each of
/// the rim band's sectors that is raised above the threshold, a circle fitted to them (least
/// squares, algebraic: Kasa) and an ellipse (OpenCV fitEllipse), their mean height and the depth
/// from it to the floor. Left at 0 when fewer than a third of the sectors are raised (no rim to
/// speak of, or a crater cut by the map's edge).
void measure_rim_crest(const std::vector<double>& height, const std::vector<PlanePoint>& where, double threshold_m,
                       CraterMetrics& m)
{
    std::vector<PlanePoint> crest;
    double sum = 0.0;
    for (std::size_t s = 0; s < height.size(); ++s)
        if (std::isfinite(height[s]) && height[s] > threshold_m) {
            crest.push_back(where[s]);
            sum += height[s];
        }
    m.rim_crest_sectors = static_cast<int>(crest.size());
    if (3 * crest.size() < height.size() || crest.size() < 6) return;
    // Centred on the crater's centroid: well conditioned at planetary coordinates too.
    const double ox = m.centroid_x_m, oz = m.centroid_z_m;
    Eigen::MatrixXd a(static_cast<Eigen::Index>(crest.size()), 3);
    Eigen::VectorXd b(static_cast<Eigen::Index>(crest.size()));
    std::vector<cv::Point2f> pts;
    for (std::size_t i = 0; i < crest.size(); ++i) {
        const double x = crest[i].x_m - ox, z = crest[i].z_m - oz;
        a.row(static_cast<Eigen::Index>(i)) << x, z, 1.0;
        b[static_cast<Eigen::Index>(i)] = -(x * x + z * z);
        pts.emplace_back(static_cast<float>(x), static_cast<float>(z));
    }
    const Eigen::Vector3d k = a.colPivHouseholderQr().solve(b);  // x^2 + z^2 + k0 x + k1 z + k2 = 0
    const double cx = -0.5 * k[0], cz = -0.5 * k[1], r2 = cx * cx + cz * cz - k[2];
    if (!(r2 > 0)) return;
    m.rim_crest_diameter_m = 2.0 * std::sqrt(r2);
    m.rim_crest_x_m = cx + ox;
    m.rim_crest_z_m = cz + oz;
    const cv::RotatedRect e = cv::fitEllipse(pts);
    const bool wide = e.size.width >= e.size.height;
    m.rim_ellipse_major_m = std::max(e.size.width, e.size.height);
    m.rim_ellipse_minor_m = std::min(e.size.width, e.size.height);
    // OpenCV's angle turns the box's width axis from +x towards +y (here +z), in degrees.
    double angle = (e.angle + (wide ? 0.0 : 90.0)) * M_PI / 180.0;
    angle = std::remainder(angle, M_PI);
    if (angle <= -M_PI / 2) angle += M_PI;
    m.rim_ellipse_angle_rad = angle;
    m.rim_crest_height_m = sum / static_cast<double>(crest.size());
    m.rim_to_floor_depth_m = m.rim_crest_height_m + m.max_depth_m;
}

/// The metrics of the outline alone (CraterMetrics' planform part): simplicity and Feret diameter
/// (CGAL), area, perimeter, D_eq, D_area, extents, moments, ellipse, width profile.
void planform_metrics(const std::vector<PlanePoint>& outline, int stations, CraterMetrics& m)
{
    // Exact predicates (CGAL) for what pixels cannot tell: is the sub-cell outline simple, and its hull.
    std::vector<Kernel::Point_2> pts;
    pts.reserve(outline.size());
    for (const auto& q : outline) pts.emplace_back(q.x_m, q.z_m);
    m.outline_simple = CGAL::Polygon_2<Kernel>(pts.begin(), pts.end()).is_simple();
    std::vector<Kernel::Point_2> hull;
    CGAL::convex_hull_2(pts.begin(), pts.end(), std::back_inserter(hull));
    for (std::size_t i = 0; i < hull.size(); ++i)
        for (std::size_t j = i + 1; j < hull.size(); ++j)
            m.feret_max_m =
                std::max(m.feret_max_m, std::sqrt(CGAL::to_double(CGAL::squared_distance(hull[i], hull[j]))));

    const detail::PolygonMoments mom = detail::polygon_moments(outline);
    const detail::EquivalentEllipse ell = detail::equivalent_ellipse(mom);
    m.area_m2 = mom.area_m2;
    m.perimeter_m = detail::polygon_perimeter(outline);
    m.d_eq_m = m.perimeter_m > 0 ? 4.0 * m.area_m2 / m.perimeter_m : 0.0;
    m.d_area_m = std::sqrt(4.0 * std::max(m.area_m2, 0.0) / std::numbers::pi);
    const auto [x0, x1] = detail::projection_range(outline, 1.0, 0.0);
    const auto [z0, z1] = detail::projection_range(outline, 0.0, 1.0);
    m.l_x_m = x1 - x0;
    m.l_z_m = z1 - z0;
    m.aspect_ratio = m.l_z_m > 0 ? m.l_x_m / m.l_z_m : 0.0;
    m.centroid_x_m = mom.centroid_x_m;
    m.centroid_z_m = mom.centroid_z_m;
    m.semi_major_m = ell.semi_major_m;
    m.semi_minor_m = ell.semi_minor_m;
    m.orientation_rad = ell.orientation_rad;
    m.ellipticity = ell.semi_minor_m > 0 ? ell.semi_major_m / ell.semi_minor_m : 0.0;
    m.eccentricity =
        ell.semi_major_m > 0 ? std::sqrt(std::max(0.0, 1.0 - std::pow(ell.semi_minor_m / ell.semi_major_m, 2))) : 0.0;
    m.profile = width_profile(outline, mom, ell.orientation_rad, std::max(4, stations));
}

}  // namespace

CraterMeasurement measure_crater(const ElevationMap& input, const CraterOptions& options)
{
    // Narrow data gaps (stripes, dropouts) are filled: they must not cut the crater apart.
    const ElevationMap map = detail::fill_small_gaps(input);
    CraterMeasurement out;
    const int rows = map.rows, cols = map.cols;
    if (rows <= 0 || cols <= 0 || map.elevation_m.size() != static_cast<std::size_t>(rows) * cols ||
        !(map.cell_size_m > 0)) {
        out.status = CraterStatus::NoData;
        out.message = "empty or malformed elevation map";
        return out;
    }
    const double cell = map.cell_size_m, cell2 = cell * cell;
    const Derived der = derive(map, options);
    const cv::Mat elev = detail::to_mat(map);
    const cv::Mat valid = detail::valid_mask(map);
    out.labels.assign(static_cast<std::size_t>(rows) * cols, 0);
    if (cv::countNonZero(valid) == 0) {
        out.status = CraterStatus::NoData;
        out.message = "every cell is no-data";
        return out;
    }

    // Deeper than the threshold, then closed with a one-grain disk (grain-scale holes and notches).
    cv::Mat below = cv::Mat::zeros(rows, cols, CV_8U);
    double deepest = 0.0;
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const float v = elev.at<float>(r, c);
            if (std::isnan(v)) continue;
            deepest = std::min(deepest, static_cast<double>(v));
            if (v < -der.threshold_m) below.at<std::uint8_t>(r, c) = 255;
        }
    }
    const int k = std::max(1, static_cast<int>(std::lround(der.closing_cells))) | 1;
    cv::Mat closed;
    cv::morphologyEx(below, closed, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    closed &= valid;

    // The band along no-data and the map's edge (a container wall, where the packing is looser and
    // the surface lower) takes no part in the region's growth: the pits are found without it, and
    // it joins the chosen one only within one band width of it. A crater that reaches the wall keeps
    // its cells up to the wall; a low band cannot carry it around the container (and, its holes
    // filled, over the whole map). A map whose pits all lie in the band is measured without this.
    const int band_cells = std::max(2, static_cast<int>(std::lround(kWallBandClosings * der.closing_cells)));
    const cv::Mat band = detail::distance_to_invalid(map) <= band_cells;
    cv::Mat comp, stats, centroids;
    std::vector<int> candidates;
    bool banded = true;
    for (const cv::Mat& grow : {cv::Mat(closed & ~band), closed}) {
        const int n_comp = cv::connectedComponentsWithStats(grow, comp, stats, centroids, 8, CV_32S);
        for (int i = 1; i < n_comp; ++i)
            if (stats.at<int>(i, cv::CC_STAT_AREA) * cell2 >= der.min_area_m2) candidates.push_back(i);
        if (!candidates.empty()) break;
        banded = false;
    }
    out.metrics.pit_count = static_cast<int>(candidates.size());
    out.metrics.threshold_m = der.threshold_m;
    if (candidates.empty()) {
        out.status = CraterStatus::NoCrater;
        out.message =
            detail::sformat("no region deeper than %g m over at least %g m^2 (deepest cell %g m below the level)",
                            der.threshold_m, der.min_area_m2, -deepest);
        return out;
    }

    // The region at the impact point, else the nearest one.
    const PlanePoint ip = options.impact_point.value_or(
        PlanePoint{map.origin_x_m + 0.5 * cols * cell, map.origin_z_m + 0.5 * rows * cell});
    const double ic = (ip.x_m - map.origin_x_m) / cell - 0.5, ir = (ip.z_m - map.origin_z_m) / cell - 0.5;
    int chosen = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const int l = comp.at<int>(r, c);
            if (l == 0 || std::find(candidates.begin(), candidates.end(), l) == candidates.end()) continue;
            const double d2 = (c - ic) * (c - ic) + (r - ir) * (r - ir);
            if (d2 < best) best = d2, chosen = l;
        }
    }
    cv::Mat region = (comp == chosen);
    if (banded) {
        cv::Mat near;
        cv::dilate(region, near,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * band_cells + 1, 2 * band_cells + 1}));
        region |= closed & band & near;
    }

    // Outline (OpenCV contours) and holes filled: the crater is everything inside its outer contour.
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(region.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    const auto longest = std::max_element(contours.begin(), contours.end(),
                                          [](const auto& a, const auto& b) { return a.size() < b.size(); });
    region = cv::Mat::zeros(rows, cols, CV_8U);
    cv::drawContours(region, contours, static_cast<int>(longest - contours.begin()), 255, cv::FILLED);
    region &= valid;

    CraterMetrics& m = out.metrics;
    m.mask_area_m2 = cv::countNonZero(region) * cell2;
    // Sub-cell outline: threshold crossings of g = depth - threshold along the outline's normal.
    cv::Mat g(rows, cols, CV_32F);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const float v = elev.at<float>(r, c);
            g.at<float>(r, c) =
                std::isnan(v) ? static_cast<float>(-der.threshold_m) : static_cast<float>(-v - der.threshold_m);
        }
    const std::vector<cv::Point2d> sub =
        longest->size() >= 3 ? refine_outline(*longest, region, g) : std::vector<cv::Point2d>{};
    for (const auto& p : sub)
        out.outline.push_back({map.origin_x_m + (p.x + 0.5) * cell, map.origin_z_m + (p.y + 0.5) * cell});
    if (out.outline.size() < 3) {  // a region of one or two cells: its cell squares
        out.outline.clear();
        const PlanePoint c0 = cell_centre(map, longest->front().y, longest->front().x);
        for (const auto& [dx, dz] : {std::pair{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}})
            out.outline.push_back({c0.x_m + dx * cell, c0.z_m + dz * cell});
    }

    planform_metrics(out.outline, options.profile_stations, m);
    m.perimeter_smooth_m = grain_scale_perimeter(map, elev, valid, region, der);
    if (m.perimeter_smooth_m <= 0)
        m.perimeter_smooth_m = detail::smoothed_perimeter(out.outline, der.closing_cells * cell);
    m.d_eq_smooth_m = m.perimeter_smooth_m > 0 ? 4.0 * m.area_m2 / m.perimeter_smooth_m : 0.0;
    {
        // Hu's invariants are scale-free: take the outline in cells about its first point.
        std::vector<cv::Point2f> rel;
        for (const auto& p : sub)
            rel.emplace_back(static_cast<float>(p.x - sub[0].x), static_cast<float>(p.y - sub[0].y));
        if (rel.size() >= 3) cv::HuMoments(cv::moments(rel), m.hu_moments.data());
    }

    // Depth, volume, flags.
    m.max_depth_m = -std::numeric_limits<double>::infinity();
    cv::Mat grown;
    cv::dilate(region, grown, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            if (grown.at<std::uint8_t>(r, c) && !valid.at<std::uint8_t>(r, c)) m.touches_no_data = true;
            if (!region.at<std::uint8_t>(r, c)) continue;
            out.labels[static_cast<std::size_t>(r) * cols + c] = 1;
            if (r == 0 || c == 0 || r == rows - 1 || c == cols - 1) m.touches_map_edge = true;
            const double depth = -static_cast<double>(elev.at<float>(r, c));
            if (depth > 0) m.volume_m3 += depth * cell2;
            if (depth > m.max_depth_m) {
                m.max_depth_m = depth;
                const PlanePoint p = cell_centre(map, r, c);
                m.max_depth_x_m = p.x_m;
                m.max_depth_z_m = p.z_m;
            }
        }
    }

    // Rim band: outside the crater, within a quarter of the crater's length of it. Ejecta: raised
    // cells beyond the band, connected to the raised cells of the band.
    cv::Mat dist;
    cv::distanceTransform(255 - region, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    m.rim_band_m = std::max(0.5 * m.semi_major_m, 2.0 * cell);
    constexpr int kSectors = 72;
    std::vector<double> sector_max(kSectors, -std::numeric_limits<double>::infinity());
    std::vector<PlanePoint> sector_crest(kSectors);  // where each sector's highest point lies
    cv::Mat raised = cv::Mat::zeros(rows, cols, CV_8U);
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const float v = elev.at<float>(r, c);
            if (region.at<std::uint8_t>(r, c) || std::isnan(v)) continue;
            if (v > der.threshold_m) raised.at<std::uint8_t>(r, c) = 255;
            if (dist.at<float>(r, c) * cell > m.rim_band_m) continue;
            const PlanePoint p = cell_centre(map, r, c);
            const double th = std::atan2(p.z_m - m.centroid_z_m, p.x_m - m.centroid_x_m);
            const int s = std::clamp(static_cast<int>((th + M_PI) / (2 * M_PI) * kSectors), 0, kSectors - 1);
            if (v > sector_max[static_cast<std::size_t>(s)]) {
                sector_max[static_cast<std::size_t>(s)] = v;
                sector_crest[static_cast<std::size_t>(s)] = p;
            }
            m.rim_height_max_m = std::max(m.rim_height_max_m, static_cast<double>(v));
            if (v > der.threshold_m) {
                m.rim_area_m2 += cell2;
                out.labels[static_cast<std::size_t>(r) * cols + c] = 2;
            }
        }
    }
    std::vector<double> finite;
    for (double s : sector_max)
        if (std::isfinite(s)) finite.push_back(s);
    m.rim_height_m = detail::median(std::move(finite));
    measure_rim_crest(sector_max, sector_crest, der.threshold_m, m);
    cv::Mat raised_comp;
    const int n_raised = cv::connectedComponents(raised, raised_comp, 8, CV_32S);
    std::vector<char> touches_rim(static_cast<std::size_t>(n_raised), 0);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c)
            if (out.labels[static_cast<std::size_t>(r) * cols + c] == 2)
                touches_rim[static_cast<std::size_t>(raised_comp.at<int>(r, c))] = 1;
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const int l = raised_comp.at<int>(r, c);
            if (l == 0 || !touches_rim[static_cast<std::size_t>(l)] ||
                out.labels[static_cast<std::size_t>(r) * cols + c] != 0)
                continue;
            if (dist.at<float>(r, c) * cell <= m.rim_band_m) continue;
            out.labels[static_cast<std::size_t>(r) * cols + c] = 3;
            m.ejecta_area_m2 += cell2;
            m.ejecta_volume_m3 += elev.at<float>(r, c) * cell2;
            const PlanePoint p = cell_centre(map, r, c);
            m.ejecta_extent_m = std::max(m.ejecta_extent_m, std::hypot(p.x_m - m.centroid_x_m, p.z_m - m.centroid_z_m));
        }
    }

    out.status = CraterStatus::Found;
    out.message = detail::sformat("crater of %g m^2 (D_eq %g m, depth %g m)%s%s%s", m.area_m2, m.d_eq_m, m.max_depth_m,
                                  m.touches_map_edge ? ", touching the map edge" : "",
                                  m.touches_no_data ? ", touching no-data (wall?)" : "",
                                  m.pit_count > 1 ? detail::sformat(", %d separate pits", m.pit_count).c_str() : "");
    return out;
}

CraterMeasurement measure_outline(const std::vector<PlanePoint>& outline, double grain_scale_m, int profile_stations)
{
    CraterMeasurement out;
    out.outline = outline;
    if (outline.size() > 1 && outline.front().x_m == outline.back().x_m && outline.front().z_m == outline.back().z_m)
        out.outline.pop_back();  // a closed ring repeats its first point
    if (out.outline.size() < 3) {
        out.status = CraterStatus::NoCrater;
        out.message = "an outline needs at least 3 points";
        return out;
    }
    CraterMetrics& m = out.metrics;
    planform_metrics(out.outline, profile_stations, m);
    if (!(m.area_m2 > 0)) {
        out.status = CraterStatus::NoCrater;
        out.message = "the outline encloses no area";
        return out;
    }
    m.mask_area_m2 = m.area_m2;
    m.perimeter_smooth_m = detail::smoothed_perimeter(out.outline, grain_scale_m);
    m.d_eq_smooth_m = m.perimeter_smooth_m > 0 ? 4.0 * m.area_m2 / m.perimeter_smooth_m : 0.0;
    m.pit_count = 1;
    // Hu's invariants are scale-free: the outline about its centroid in units of sqrt(area), as floats.
    const double unit = std::sqrt(m.area_m2);
    std::vector<cv::Point2f> rel;
    for (const auto& p : out.outline)
        rel.emplace_back(static_cast<float>((p.x_m - m.centroid_x_m) / unit),
                         static_cast<float>((p.z_m - m.centroid_z_m) / unit));
    cv::HuMoments(cv::moments(rel), m.hu_moments.data());
    out.status = CraterStatus::Found;
    out.message = detail::sformat("outline of %g m^2 (D_area %g m, %zu points)%s", m.area_m2, m.d_area_m,
                                  out.outline.size(), m.outline_simple ? "" : ", not a simple polygon");
    return out;
}

Metrics to_metrics(const CraterMetrics& m)
{
    Metrics out = {
        {"threshold_m", m.threshold_m},
        {"area_m2", m.area_m2},
        {"mask_area_m2", m.mask_area_m2},
        {"perimeter_m", m.perimeter_m},
        {"d_eq_m", m.d_eq_m},
        {"perimeter_smooth_m", m.perimeter_smooth_m},
        {"d_eq_smooth_m", m.d_eq_smooth_m},
        {"d_area_m", m.d_area_m},
        {"l_x_m", m.l_x_m},
        {"l_z_m", m.l_z_m},
        {"aspect_ratio", m.aspect_ratio},
        {"feret_max_m", m.feret_max_m},
        {"centroid_x_m", m.centroid_x_m},
        {"centroid_z_m", m.centroid_z_m},
        {"semi_major_m", m.semi_major_m},
        {"semi_minor_m", m.semi_minor_m},
        {"orientation_rad", m.orientation_rad},
        {"ellipticity", m.ellipticity},
        {"eccentricity", m.eccentricity},
        {"max_depth_m", m.max_depth_m},
        {"max_depth_x_m", m.max_depth_x_m},
        {"max_depth_z_m", m.max_depth_z_m},
        {"volume_m3", m.volume_m3},
        {"rim_height_m", m.rim_height_m},
        {"rim_height_max_m", m.rim_height_max_m},
        {"rim_crest_diameter_m", m.rim_crest_diameter_m},
        {"rim_crest_x_m", m.rim_crest_x_m},
        {"rim_crest_z_m", m.rim_crest_z_m},
        {"rim_ellipse_major_m", m.rim_ellipse_major_m},
        {"rim_ellipse_minor_m", m.rim_ellipse_minor_m},
        {"rim_ellipse_angle_rad", m.rim_ellipse_angle_rad},
        {"rim_crest_height_m", m.rim_crest_height_m},
        {"rim_to_floor_depth_m", m.rim_to_floor_depth_m},
        {"rim_crest_sectors", static_cast<double>(m.rim_crest_sectors)},
        {"rim_area_m2", m.rim_area_m2},
        {"rim_band_m", m.rim_band_m},
        {"ejecta_area_m2", m.ejecta_area_m2},
        {"ejecta_volume_m3", m.ejecta_volume_m3},
        {"ejecta_extent_m", m.ejecta_extent_m},
        {"touches_map_edge", m.touches_map_edge ? 1.0 : 0.0},
        {"touches_no_data", m.touches_no_data ? 1.0 : 0.0},
        {"outline_simple", m.outline_simple ? 1.0 : 0.0},
        {"pit_count", static_cast<double>(m.pit_count)},
    };
    for (std::size_t i = 0; i < m.hu_moments.size(); ++i)
        out.emplace_back("hu_" + std::to_string(i + 1), m.hu_moments[i]);
    return out;
}

}  // namespace cratersim::morphology
