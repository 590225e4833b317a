// SPDX-License-Identifier: MIT
// Views: choosing what to draw (visibility culling), cameras, colouring the float surface buffer
// from the OpenGL pass, and the annotations (colour bar, scale bar, overlays, legends; OpenCV).
#include "render/views.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "render/detail/sphere_pass.h"

namespace cratersim::render {

std::array<double, 2> PlotFrame::to_pixel(double u, double v) const
{
    return {x0 + (u - u_min_m) / (u_max_m - u_min_m) * width, y0 + (v_max_m - v) / (v_max_m - v_min_m) * height};
}

namespace {

using detail::Camera;
using detail::SphereBatch;
using detail::SurfaceBuffer;

// Extra depth, in grain diameters, a grain may lie under the floor and still be drawn in
// oblique views (their rays are slanted).
constexpr double kObliqueSlackDiameters = 1.0;
const Rgb kSteel{176, 180, 188};
const Rgb kPathColor{200, 30, 30};
// Surface outside the colour range (stragglers: grains in flight, on the wall): marked, not clamped.
const Rgb kAboveRange{255, 0, 200};
const Rgb kBelowRange{0, 170, 255};

// ---------------------------------------------------------------------------------------------
// Cameras (OpenGL conventions: view looks along -z, column-major matrices)

Eigen::Matrix4f look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& forward, const Eigen::Vector3d& up)
{
    const Eigen::Vector3d f = forward.normalized();
    const Eigen::Vector3d s = f.cross(up).normalized();
    const Eigen::Vector3d u = s.cross(f);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.block<1, 3>(0, 0) = s.transpose();
    m.block<1, 3>(1, 0) = u.transpose();
    m.block<1, 3>(2, 0) = -f.transpose();
    m(0, 3) = -s.dot(eye);
    m(1, 3) = -u.dot(eye);
    m(2, 3) = f.dot(eye);
    return m.cast<float>();
}

Eigen::Matrix4f orthographic(double l, double r, double b, double t, double n, double f)
{
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    m(0, 0) = 2 / (r - l);
    m(1, 1) = 2 / (t - b);
    m(2, 2) = -2 / (f - n);
    m(0, 3) = -(r + l) / (r - l);
    m(1, 3) = -(t + b) / (t - b);
    m(2, 3) = -(f + n) / (f - n);
    m(3, 3) = 1;
    return m.cast<float>();
}

Eigen::Matrix4f perspective(double fov_y_rad, double aspect, double n, double f)
{
    const double t = 1.0 / std::tan(fov_y_rad / 2);
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    m(0, 0) = t / aspect;
    m(1, 1) = t;
    m(2, 2) = (f + n) / (n - f);
    m(2, 3) = 2 * f * n / (n - f);
    m(3, 2) = -1;
    return m.cast<float>();
}

// ---------------------------------------------------------------------------------------------
// Visibility. On a grid of cells half the smallest radius wide, each cell gets a floor: the
// lowest height over the cell of the highest sphere whose disc covers the whole cell. A grain
// whose highest point lies below the floor of every cell it overlaps cannot be seen from above:
// culling by this rule leaves a top view unchanged. Oblique views add `slack` (m) to the test,
// since their rays are not vertical, and keep every grain near the container's side.

std::vector<GrainIndex> visible_grains(const GrainField& g, bool cull, double slack_diameters)
{
    const std::size_t n = g.size();
    std::vector<GrainIndex> out;
    if (n == 0) return out;
    if (!cull) {
        out.resize(n);
        for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<GrainIndex>(i);
        return out;
    }
    double x0 = HUGE_VAL, x1 = -HUGE_VAL, z0 = HUGE_VAL, z1 = -HUGE_VAL, rmin = HUGE_VAL, rmax = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        const double r = g.radius_m[c];
        x0 = std::min(x0, g.position_m(0, c) - r), x1 = std::max(x1, g.position_m(0, c) + r);
        z0 = std::min(z0, g.position_m(2, c) - r), z1 = std::max(z1, g.position_m(2, c) + r);
        rmin = std::min(rmin, r), rmax = std::max(rmax, r);
    }
    const double cell = std::max(0.5 * rmin, std::max(x1 - x0, z1 - z0) / 4096.0);
    const int nx = static_cast<int>((x1 - x0) / cell) + 1;
    const int nz = static_cast<int>((z1 - z0) / cell) + 1;
    std::vector<float> floor(static_cast<std::size_t>(nx) * nz, -std::numeric_limits<float>::infinity());
    // Visits the cells a grain's bounding square overlaps, with the farthest corner's distance.
    const auto for_cells = [&](std::size_t i, auto&& fn) {
        const auto c = static_cast<Eigen::Index>(i);
        const double r = g.radius_m[c], px = g.position_m(0, c), pz = g.position_m(2, c);
        const int i0 = std::clamp(static_cast<int>((px - r - x0) / cell), 0, nx - 1);
        const int i1 = std::clamp(static_cast<int>((px + r - x0) / cell), 0, nx - 1);
        const int k0 = std::clamp(static_cast<int>((pz - r - z0) / cell), 0, nz - 1);
        const int k1 = std::clamp(static_cast<int>((pz + r - z0) / cell), 0, nz - 1);
        for (int k = k0; k <= k1; ++k)
            for (int ii = i0; ii <= i1; ++ii) {
                const double cx0 = x0 + ii * cell, cz0 = z0 + k * cell;
                const double dx = std::max(std::abs(cx0 - px), std::abs(cx0 + cell - px));
                const double dz = std::max(std::abs(cz0 - pz), std::abs(cz0 + cell - pz));
                fn(floor[static_cast<std::size_t>(k) * nx + ii], dx * dx + dz * dz);
            }
    };
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        const double r = g.radius_m[c], y = g.position_m(1, c);
        for_cells(i, [&](float& f, double far2) {
            if (far2 < r * r) f = std::max(f, static_cast<float>(-y + std::sqrt(r * r - far2)));
        });
    }
    const double slack = slack_diameters * 2 * rmax;
    const double side = 2.5 * 2 * rmax;
    const double cx = 0.5 * (x0 + x1), cz = 0.5 * (z0 + z1);
    const double outer = 0.5 * std::max(x1 - x0, z1 - z0);
    for (std::size_t i = 0; i < n; ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        const double top = -g.position_m(1, c) + g.radius_m[c] + slack;
        bool seen = false;
        for_cells(i, [&](float& f, double) { seen = seen || top >= f; });
        if (!seen && slack > 0)
            seen = std::hypot(g.position_m(0, c) - cx, g.position_m(2, c) - cz) + g.radius_m[c] >= outer - side;
        if (seen) out.push_back(static_cast<GrainIndex>(i));
    }
    return out;
}

SphereBatch make_batch(const GrainField& g, const std::vector<GrainIndex>& which)
{
    SphereBatch b;
    b.xyzr.reserve(which.size() * 4 + 4);
    b.material.reserve(which.size() + 1);
    for (GrainIndex i : which) {
        const auto c = static_cast<Eigen::Index>(i);
        b.xyzr.insert(b.xyzr.end(), {static_cast<float>(g.position_m(0, c)), static_cast<float>(g.position_m(1, c)),
                                     static_cast<float>(g.position_m(2, c)), static_cast<float>(g.radius_m[c])});
        b.material.push_back(0);
    }
    return b;
}

void add_sphere(SphereBatch& b, const SphereShape& s)
{
    b.xyzr.insert(b.xyzr.end(), {static_cast<float>(s.center_m[0]), static_cast<float>(s.center_m[1]),
                                 static_cast<float>(s.center_m[2]), static_cast<float>(s.radius_m)});
    b.material.push_back(1);
}

// Extent of the spheres in the (u, v) plane of a view; u = x, v = z (top) or elevation (side).
std::array<double, 4> extent(const SphereBatch& b, bool side)
{
    std::array<double, 4> e{HUGE_VAL, -HUGE_VAL, HUGE_VAL, -HUGE_VAL};
    for (std::size_t i = 0; i < b.size(); ++i) {
        const float* s = &b.xyzr[4 * i];
        const double v = side ? -s[1] : s[2];
        e[0] = std::min(e[0], double(s[0] - s[3]));
        e[1] = std::max(e[1], double(s[0] + s[3]));
        e[2] = std::min(e[2], v - s[3]);
        e[3] = std::max(e[3], v + s[3]);
    }
    return e;
}

// ---------------------------------------------------------------------------------------------
// Layout of the image: title band, plot rectangle with the region's aspect, colour-bar band.

struct Layout {
    PlotFrame frame;
    int bar_band = 0;
    int title_band = 0;
    int margin = 0;
};

// Checks the image size and sets the bands and margin every view shares. Small images drop the
// colour bar, then the title, rather than leave no room for the plot (16 x 16 is a plot alone).
Layout bands(const ViewOptions& o)
{
    if (o.width < kMinImageSide || o.height < kMinImageSide || o.width > kMaxImageSide || o.height > kMaxImageSide)
        throw InputError("image size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                         " is not supported: allowed " + std::to_string(kMinImageSide) + " to " +
                         std::to_string(kMaxImageSide) + " pixels a side");
    Layout l;
    l.margin = std::max(4, std::min(o.width, o.height) / 64);
    l.title_band = o.title.empty() ? 0 : std::max(14, o.height / 28);
    l.bar_band = o.color_bar ? std::max(48, o.width / 9) : 0;
    constexpr int kMinPlot = 8;
    if (o.width - 2 * l.margin - l.bar_band < 4 * kMinPlot) l.bar_band = 0;
    if (o.height - 2 * l.margin - l.title_band < 4 * kMinPlot) l.title_band = 0;
    return l;
}

Layout layout(const ViewOptions& o, const std::array<double, 4>& region)
{
    Layout l = bands(o);
    const int margin = l.margin;
    const int avail_w = o.width - 2 * margin - l.bar_band;
    const int avail_h = o.height - 2 * margin - l.title_band;
    if (avail_w < 1 || avail_h < 1)
        throw InputError("image size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                         " leaves no room for the plot");
    const double aspect = (region[1] - region[0]) / (region[3] - region[2]);
    int w = avail_w, h = static_cast<int>(std::lround(avail_w / aspect));
    if (h > avail_h) {
        h = avail_h;
        w = std::max(1, static_cast<int>(std::lround(avail_h * aspect)));
    }
    h = std::max(h, 1);
    l.frame.width = w;
    l.frame.height = h;
    l.frame.x0 = margin + (avail_w - w) / 2;
    l.frame.y0 = margin + l.title_band + (avail_h - h) / 2;
    l.frame.u_min_m = region[0];
    l.frame.u_max_m = region[1];
    l.frame.v_min_m = region[2];
    l.frame.v_max_m = region[3];
    return l;
}

int supersample_factor(const ViewOptions& o, const PlotFrame& f)
{
    int s = o.supersample > 0 ? o.supersample : (std::max(f.width, f.height) <= 2048 ? 2 : 1);
    while (s > 1 && std::max(f.width, f.height) * s > kMaxImageSide) --s;
    return s;
}

// Renders a batch through an orthographic camera over `frame`'s region, looking along `forward`
// with `up` as the screen's up direction; `depth_from` is the eye's position along `forward`.
SurfaceBuffer ortho_pass(const SphereBatch& batch, const PlotFrame& f, int ss, bool side, double& seconds)
{
    // Eye plane behind everything along the view axis.
    double near_coord = HUGE_VAL, far_coord = -HUGE_VAL;  // along the view axis, world units
    for (std::size_t i = 0; i < batch.size(); ++i) {
        const float* s = &batch.xyzr[4 * i];
        const double along = side ? s[2] : s[1];  // side: looking along +z; top: along +y (down)
        near_coord = std::min(near_coord, along - s[3]);
        far_coord = std::max(far_coord, along + s[3]);
    }
    if (batch.size() == 0) near_coord = -1, far_coord = 1;
    const double pad = 1e-3 + 0.01 * (far_coord - near_coord);
    const double eye_along = near_coord - pad;
    const double cu = 0.5 * (f.u_min_m + f.u_max_m), cv = 0.5 * (f.v_min_m + f.v_max_m);
    Camera cam;
    cam.orthographic = true;
    if (side) {
        // u = x, v = elevation = -y; looking along +z.
        cam.view = look_at({cu, -cv, eye_along}, {0, 0, 1}, {0, -1, 0});
    } else {
        // u = x, v = z; looking down (+y).
        cam.view = look_at({cu, eye_along, cv}, {0, 1, 0}, {0, 0, 1});
    }
    const double hu = 0.5 * (f.u_max_m - f.u_min_m), hv = 0.5 * (f.v_max_m - f.v_min_m);
    cam.proj = orthographic(-hu, hu, -hv, hv, 0.0, far_coord - eye_along + pad);
    const auto t0 = std::chrono::steady_clock::now();
    SurfaceBuffer buf =
        detail::render_spheres(batch, cam, f.width * ss, f.height * ss, Eigen::Vector3f(0.35f, 0.45f, 1.0f));
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return buf;
}

// Largest grain radius of a batch (the projectile, material 1, excluded).
double largest_grain_radius(const SphereBatch& b)
{
    double r = 0.0;
    for (std::size_t i = 0; i < b.size(); ++i)
        if (b.material[i] == 0) r = std::max(r, double(b.xyzr[4 * i + 3]));
    return r;
}

// The range of the surface that matters among `v` (consumed): the 1st and 99th percentiles,
// extended towards the extremes through values that follow one another within two grain diameters
// (`grain_radius_m` the largest radius): a packed surface (rim, crater floor, its layers) has no
// larger gap; a grain in flight or on the wall, separated from the surface by more, stays out.
std::array<double, 2> surface_range(std::vector<float>& v, double grain_radius_m)
{
    if (v.empty()) return {-1e-3, 1e-3};
    if (v.size() < 200) {
        const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
        return {*mn, *mx};
    }
    const auto at = [&](double q) {
        return v.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
    };
    const auto p01 = at(0.01), p99 = at(0.99);
    std::nth_element(v.begin(), p01, v.end());
    const float q_lo = *p01;  // read now: the next partition moves what lies at p01
    std::nth_element(p01 + 1, p99, v.end());
    const float q_hi = *p99;
    // The tails, sorted away from the middle.
    std::vector<float> upper(p99, v.end()), lower(v.begin(), p01);
    std::sort(upper.begin(), upper.end());
    std::sort(lower.begin(), lower.end(), std::greater<>());
    const double gap = std::max({4.0 * grain_radius_m, 0.05 * (double(q_hi) - q_lo), 1e-6});
    double top = q_hi, bottom = q_lo;
    for (float e : upper) {
        if (e - top > gap) break;
        top = std::max(top, double(e));
    }
    for (float e : lower) {
        if (bottom - e > gap) break;
        bottom = std::min(bottom, double(e));
    }
    return {bottom, top};
}

// Colour range: the options' bounds, else `surface_range` of the elevation-coloured pixels; what
// falls outside is marked. With `edge_band_px` > 0 (top views: two grain diameters in pixels), the
// pixels that close to the edge of the drawn bed may widen the range of the others by one grain
// diameter at most: down the gap between the container's wall and its outermost grains one sees
// grains at every depth, without a gap (a 400 mm bed's bar ran to -119 mm for a crater 44 mm deep).
void colour_range(const SurfaceBuffer& buf, const ViewOptions& o, double grain_radius_m, RenderInfo& info,
                  double edge_band_px = 0.0)
{
    cv::Mat near_edge;
    if (edge_band_px > 0.0 && buf.width > 0 && buf.height > 0) {
        cv::Mat drawn(buf.height, buf.width, CV_8U), padded, to_edge;
        for (int y = 0; y < buf.height; ++y)
            for (int x = 0; x < buf.width; ++x)
                drawn.at<std::uint8_t>(y, x) = buf.hit[static_cast<std::size_t>(y) * buf.width + x] ? 255 : 0;
        cv::copyMakeBorder(drawn, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
        cv::distanceTransform(padded, to_edge, cv::DIST_L2, 3);
        near_edge = to_edge(cv::Rect(1, 1, buf.width, buf.height)) <= edge_band_px;
    }
    std::vector<float> all, inner;
    all.reserve(buf.hit.size() / 2);
    for (std::size_t i = 0; i < buf.hit.size(); ++i) {
        if (!buf.hit[i] || buf.material[i] != 0) continue;
        all.push_back(buf.elevation_m[i]);
        if (!near_edge.empty() &&
            !near_edge.at<std::uint8_t>(static_cast<int>(i / buf.width), static_cast<int>(i % buf.width)))
            inner.push_back(buf.elevation_m[i]);
    }
    auto [lo, hi] = surface_range(all, grain_radius_m);
    if (!inner.empty()) {
        const auto [in_lo, in_hi] = surface_range(inner, grain_radius_m);
        lo = std::max(lo, in_lo - 2.0 * grain_radius_m);
        hi = std::min(hi, in_hi + 2.0 * grain_radius_m);
    }
    if (hi - lo < 1e-9) lo -= 5e-4, hi += 5e-4;
    info.elevation_min_m = o.elevation_min_m.value_or(lo);
    info.elevation_max_m = o.elevation_max_m.value_or(hi);
    if (!(info.elevation_max_m > info.elevation_min_m))
        throw InputError("colour range [" + std::to_string(info.elevation_min_m) + ", " +
                         std::to_string(info.elevation_max_m) + "] m is empty: the maximum must exceed the minimum");
}

// Colours the supersampled buffer, averages it down to the plot, pastes it into `canvas`, and
// stores the plot-resolution elevation in `info`. `fade` in [0, 1] blends grains towards white.
void compose(const SurfaceBuffer& buf, int ss, double relief, double fade, Image& canvas, RenderInfo& info)
{
    const ColorMap cmap = ColorMap::viridis();
    const PlotFrame& f = info.frame;
    const double range = info.elevation_max_m - info.elevation_min_m;
    cv::Mat hi(buf.height, buf.width, CV_32FC3);
    for (int y = 0; y < buf.height; ++y) {
        for (int x = 0; x < buf.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * buf.width + x;
            cv::Vec3f c(255.f, 255.f, 255.f);
            if (buf.hit[i]) {
                const double t = (buf.elevation_m[i] - info.elevation_min_m) / range;
                const bool above = buf.material[i] == 0 && t > 1.0 + 1e-6, below = buf.material[i] == 0 && t < -1e-6;
                info.pixels_above_range += above ? 1 : 0;
                info.pixels_below_range += below ? 1 : 0;
                const Rgb base = buf.material[i] == 1 ? kSteel : above ? kAboveRange : below ? kBelowRange : cmap.at(t);
                const double k = 1.0 - relief * (1.0 - buf.shade[i]);
                for (int ch = 0; ch < 3; ++ch) {
                    const double v = base[static_cast<std::size_t>(ch)] * k;
                    c[ch] = static_cast<float>((1 - fade) * v + fade * 255.0);
                }
            }
            hi.at<cv::Vec3f>(y, x) = c;
        }
    }
    cv::Mat lo;
    if (ss > 1) cv::resize(hi, lo, cv::Size(f.width, f.height), 0, 0, cv::INTER_AREA);
    else lo = hi;
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const cv::Vec3f c = lo.at<cv::Vec3f>(y, x);
            canvas.set(f.x0 + x, f.y0 + y,
                       {static_cast<std::uint8_t>(std::clamp(std::lround(c[0]), 0L, 255L)),
                        static_cast<std::uint8_t>(std::clamp(std::lround(c[1]), 0L, 255L)),
                        static_cast<std::uint8_t>(std::clamp(std::lround(c[2]), 0L, 255L))});
        }
    // Plot-resolution surface elevation: mean of the covered sub-pixels.
    info.elevation_m.assign(static_cast<std::size_t>(f.width) * f.height, std::numeric_limits<float>::quiet_NaN());
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            double sum = 0;
            int count = 0;
            for (int sy = 0; sy < ss; ++sy)
                for (int sx = 0; sx < ss; ++sx) {
                    const std::size_t i = static_cast<std::size_t>(y * ss + sy) * buf.width + (x * ss + sx);
                    if (buf.hit[i] && buf.material[i] == 0) sum += buf.elevation_m[i], ++count;
                }
            if (count) info.elevation_m[static_cast<std::size_t>(y) * f.width + x] = static_cast<float>(sum / count);
        }
}

// ---------------------------------------------------------------------------------------------
// Annotations (OpenCV drawing on the RGB canvas)

cv::Mat as_mat(Image& img) { return cv::Mat(img.height, img.width, CV_8UC3, img.rgb.data()); }

double font_scale(const Image& img) { return std::max(0.35, std::min(img.width, img.height) / 1400.0); }
int thickness(const Image& img) { return std::max(1, std::min(img.width, img.height) / 700); }

void text(Image& img, const std::string& s, cv::Point at, double scale, cv::Scalar colour = {0, 0, 0})
{
    cv::Mat m = as_mat(img);
    cv::putText(m, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness(img), cv::LINE_AA);
}

std::string mm_label(double metres)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", metres * 1e3);
    return std::string(buf) == "-0" ? "0" : buf;
}

void draw_color_bar(Image& img, const Layout& l, RenderInfo& info, const std::string& quantity)
{
    const ColorMap cmap = ColorMap::viridis();
    const PlotFrame& f = l.frame;
    const int bar_w = std::max(10, l.bar_band / 5);
    const int x0 = f.x0 + f.width + std::max(8, l.bar_band / 8);
    const int y0 = f.y0 + f.height / 10;
    const int y1 = f.y0 + f.height - f.height / 10;
    for (int y = y0; y <= y1; ++y) {
        const Rgb c = cmap.at(double(y1 - y) / double(y1 - y0));
        for (int x = x0; x < x0 + bar_w; ++x) img.set(x, y, c);
    }
    cv::Mat m = as_mat(img);
    cv::rectangle(m, cv::Point(x0 - 1, y0 - 1), cv::Point(x0 + bar_w, y1 + 1), cv::Scalar(0, 0, 0), 1);
    const double fs = font_scale(img);
    for (int k = 0; k <= 4; ++k) {
        const int y = y1 - (y1 - y0) * k / 4;
        const double v = info.elevation_min_m + (info.elevation_max_m - info.elevation_min_m) * k / 4.0;
        cv::line(m, cv::Point(x0 + bar_w, y), cv::Point(x0 + bar_w + 4, y), cv::Scalar(0, 0, 0), 1);
        text(img, mm_label(v), cv::Point(x0 + bar_w + 6, y + static_cast<int>(5 * fs)), fs);
    }
    // The quantity above the bar, kept inside the image and clear of the top tick label.
    const std::string label = quantity + " (mm)";
    int base = 0;
    const cv::Size ts = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, fs, thickness(img), &base);
    const int lx = std::clamp(x0 + bar_w / 2 - ts.width / 2, 0, std::max(0, img.width - ts.width - 2));
    text(img, label, cv::Point(lx, std::max(ts.height + 2, y0 - ts.height - base - 4)), fs);
    info.color_bar_px = {x0, y0, x0 + bar_w - 1, y1};
    // Marked stragglers: a triangle of their colour beyond the end of the bar they passed.
    const int tri = std::max(4, bar_w / 2);
    const auto extension = [&](int base_y, int dir, Rgb c) {
        const std::vector<cv::Point> pts{{x0, base_y}, {x0 + bar_w - 1, base_y}, {x0 + bar_w / 2, base_y + dir * tri}};
        cv::fillConvexPoly(m, pts, cv::Scalar(c[0], c[1], c[2]), cv::LINE_AA);
        cv::polylines(m, pts, true, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    };
    if (info.pixels_above_range > 0 && y0 - tri - 2 >= 0) extension(y0 - 2, -1, kAboveRange);
    if (info.pixels_below_range > 0 && y1 + tri + 2 < img.height) extension(y1 + 2, 1, kBelowRange);
}

// A round length (1, 2 or 5 x 10^k m) of at most a quarter of the region's width.
double nice_length(double width_m)
{
    const double target = 0.25 * width_m;
    const double p = std::pow(10.0, std::floor(std::log10(target)));
    for (double m : {5.0, 2.0, 1.0})
        if (m * p <= target) return m * p;
    return p;
}

void draw_scale_bar(Image& img, const PlotFrame& f, RenderInfo& info)
{
    const double len = nice_length(f.u_max_m - f.u_min_m);
    const int px = static_cast<int>(std::lround(len * f.pixels_per_m()));
    const int h = std::max(4, f.height / 80);
    const int x0 = f.x0 + f.width / 20;
    const int y0 = f.y0 + f.height - f.height / 20 - h;
    cv::Mat m = as_mat(img);
    cv::rectangle(m, cv::Point(x0 - 2, y0 - 2), cv::Point(x0 + px + 1, y0 + h + 1), cv::Scalar(255, 255, 255),
                  cv::FILLED);
    cv::rectangle(m, cv::Point(x0, y0), cv::Point(x0 + px - 1, y0 + h - 1), cv::Scalar(0, 0, 0), cv::FILLED);
    const double fs = font_scale(img);
    const std::string label = mm_label(len) + " mm";
    int base = 0;
    const cv::Size ts = cv::getTextSize(label, cv::FONT_HERSHEY_SIMPLEX, fs, thickness(img), &base);
    const cv::Point at(x0, y0 - 6);
    cv::rectangle(m, cv::Point(at.x - 2, at.y - ts.height - 2), cv::Point(at.x + ts.width + 2, at.y + base),
                  cv::Scalar(255, 255, 255), cv::FILLED);
    text(img, label, at, fs);
    info.scale_bar_m = len;
    info.scale_bar_px = px;
}

void draw_title(Image& img, const Layout& l, const std::string& title)
{
    if (title.empty()) return;
    text(img, title, cv::Point(l.frame.x0, std::max(12, l.title_band - 4)), font_scale(img) * 1.2);
}

cv::Point px(const PlotFrame& f, double u, double v)
{
    const auto p = f.to_pixel(u, v);
    // Clamped far outside the image: OpenCV clips what it draws, but not integer overflow.
    const auto clamp = [](double x) { return static_cast<int>(std::lround(std::clamp(x - 0.5, -1e6, 1e6))); };
    return cv::Point(clamp(p[0]), clamp(p[1]));
}

// The plot rectangle of an image: overlays drawn on it stay inside the frame (OpenCV clips to a
// sub-matrix), and point it to image pixels with `in_plot`.
cv::Mat plot_area(Image& img, const PlotFrame& f) { return as_mat(img)(cv::Rect(f.x0, f.y0, f.width, f.height)); }
cv::Point in_plot(const PlotFrame& f, cv::Point p) { return {p.x - f.x0, p.y - f.y0}; }

void draw_legend(Image& img, const PlotFrame& f, const std::vector<std::string>& lines)
{
    if (lines.empty()) return;
    const double fs = font_scale(img);
    int w = 0, h = 0, base = 0;
    for (const auto& s : lines) {
        const cv::Size ts = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, fs, thickness(img), &base);
        w = std::max(w, ts.width);
        h = std::max(h, ts.height + base);
    }
    const int pad = 6;
    const int x0 = f.x0 + pad, y0 = f.y0 + pad;
    // Inside the plot or not at all.
    if (w + 3 * pad > f.width || static_cast<int>(lines.size()) * (h + 4) + 3 * pad > f.height) return;
    cv::Mat m = as_mat(img);
    cv::rectangle(m, cv::Point(x0, y0),
                  cv::Point(x0 + w + 2 * pad, y0 + static_cast<int>(lines.size()) * (h + 4) + pad),
                  cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(m, cv::Point(x0, y0),
                  cv::Point(x0 + w + 2 * pad, y0 + static_cast<int>(lines.size()) * (h + 4) + pad), cv::Scalar(0, 0, 0),
                  1);
    for (std::size_t i = 0; i < lines.size(); ++i)
        text(img, lines[i], cv::Point(x0 + pad, y0 + pad + static_cast<int>(i + 1) * (h + 4) - base), fs);
}

std::array<double, 4> padded(std::array<double, 4> e, double pad)
{
    return {e[0] - pad, e[1] + pad, e[2] - pad, e[3] + pad};
}

// Draws the batch over `region` (top or side), colours it and annotates bars; the common part of
// the orthographic views.
Rendered ortho_view(const SphereBatch& batch, std::size_t total, const std::array<double, 4>& region, bool side,
                    const ViewOptions& o, double default_relief, double fade, const std::string& quantity)
{
    const Layout l = layout(o, region);
    Rendered r;
    r.image = Image(o.width, o.height);
    r.info.frame = l.frame;
    r.info.grains_total = total;
    r.info.grains_drawn = batch.size();
    const int ss = supersample_factor(o, l.frame);
    const SurfaceBuffer buf = ortho_pass(batch, l.frame, ss, side, r.info.render_s);
    // Top views: the band along the bed's drawn edge (the wall gap) leaves the colour range alone.
    const double px_m = (region[1] - region[0]) / (static_cast<double>(l.frame.width) * ss);
    colour_range(buf, o, largest_grain_radius(batch), r.info, side ? 0.0 : 4.0 * largest_grain_radius(batch) / px_m);
    compose(buf, ss, o.relief_shading.value_or(default_relief), fade, r.image, r.info);
    cv::Mat m = as_mat(r.image);
    cv::rectangle(m, cv::Point(l.frame.x0 - 1, l.frame.y0 - 1),
                  cv::Point(l.frame.x0 + l.frame.width, l.frame.y0 + l.frame.height), cv::Scalar(0, 0, 0), 1);
    if (l.bar_band > 0) draw_color_bar(r.image, l, r.info, quantity);
    if (o.scale_bar && l.frame.width >= 64 && l.frame.height >= 64) draw_scale_bar(r.image, l.frame, r.info);
    if (l.title_band > 0) draw_title(r.image, l, o.title);
    return r;
}

std::array<double, 4> checked_region(const std::optional<std::array<double, 4>>& given,
                                     const std::array<double, 4>& fallback)
{
    const std::array<double, 4> reg = given.value_or(fallback);
    if (!(reg[1] > reg[0]) || !(reg[3] > reg[2]) || !std::isfinite(reg[0] + reg[1] + reg[2] + reg[3]))
        throw InputError("view region is empty or not finite: give u_min < u_max and v_min < v_max (m)");
    return reg;
}

}  // namespace

Rendered render_top_view(const GrainField& grains, const ViewOptions& options)
{
    const SphereBatch batch = make_batch(grains, visible_grains(grains, options.cull_hidden, 0.0));
    std::array<double, 4> fallback =
        batch.size() ? padded(extent(batch, false), 0.0) : std::array<double, 4>{-0.05, 0.05, -0.05, 0.05};
    const double pad = 0.02 * std::max(fallback[1] - fallback[0], fallback[3] - fallback[2]);
    fallback = padded(fallback, pad);
    return ortho_view(batch, grains.size(), checked_region(options.region_m, fallback), false, options, 0.3, 0.0,
                      "elevation");
}

Rendered render_oblique_view(const GrainField& grains, const std::optional<SphereShape>& projectile,
                             const ObliqueOptions& options)
{
    const ViewOptions& o = options.view;
    SphereBatch batch = make_batch(grains, visible_grains(grains, o.cull_hidden, kObliqueSlackDiameters));
    if (projectile) add_sphere(batch, *projectile);
    std::array<double, 4> e = batch.size() ? extent(batch, false) : std::array<double, 4>{-0.05, 0.05, -0.05, 0.05};
    if (o.region_m) e = checked_region(o.region_m, e);
    // Look at the region's centre on the surface; fit a sphere around the region in the view.
    Eigen::Vector3d target(0.5 * (e[0] + e[1]), 0.0, 0.5 * (e[2] + e[3]));
    if (options.target_m)
        target = Eigen::Vector3d((*options.target_m)[0], (*options.target_m)[1], (*options.target_m)[2]);
    const double radius = 0.5 * std::hypot(e[1] - e[0], e[3] - e[2]);
    const double fov = options.fov_deg * std::numbers::pi / 180.0;
    if (!(fov > 0.05 && fov < 3.0)) throw InputError("fov_deg must lie in (3, 170) degrees");
    const double distance = 1.05 * radius / std::sin(fov / 2);
    const double az = options.azimuth_deg * std::numbers::pi / 180.0;
    const double el = options.elevation_deg * std::numbers::pi / 180.0;
    const Eigen::Vector3d dir(std::sin(az) * std::cos(el), -std::sin(el),
                              -std::cos(az) * std::cos(el));  // target -> eye
    const Eigen::Vector3d eye = target + distance * dir;

    Layout l = bands(o);
    l.frame.x0 = l.margin;
    l.frame.y0 = l.margin + l.title_band;
    l.frame.width = o.width - 2 * l.margin - l.bar_band;
    l.frame.height = o.height - 2 * l.margin - l.title_band;
    if (l.frame.width < 1 || l.frame.height < 1)
        throw InputError("image size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                         " leaves no room for the view");

    Rendered r;
    r.image = Image(o.width, o.height);
    r.info.frame = l.frame;  // pixel rectangle; the world extent of a perspective view is not planar
    r.info.grains_total = grains.size();
    r.info.grains_drawn = batch.size() - (projectile ? 1 : 0);
    const int ss = supersample_factor(o, l.frame);
    Camera cam;
    cam.orthographic = false;
    cam.view = look_at(eye, target - eye, {0, -1, 0});
    cam.proj = perspective(fov, double(l.frame.width) / l.frame.height, std::max(1e-4, distance - 2.5 * radius),
                           distance + 2.5 * radius);
    // Light from above, behind the camera's left shoulder, in view space.
    const Eigen::Vector3f light = (cam.view.block<3, 3>(0, 0) * Eigen::Vector3f(-0.4f, -1.0f, -0.3f)).normalized();
    const auto t0 = std::chrono::steady_clock::now();
    const SurfaceBuffer buf = detail::render_spheres(batch, cam, l.frame.width * ss, l.frame.height * ss, light);
    r.info.render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    colour_range(buf, o, largest_grain_radius(batch), r.info);
    compose(buf, ss, o.relief_shading.value_or(0.65), 0.0, r.image, r.info);
    if (l.bar_band > 0) draw_color_bar(r.image, l, r.info, "elevation");
    if (l.title_band > 0) draw_title(r.image, l, o.title);
    return r;
}

Rendered render_trajectory(const Trajectory& t, double projectile_radius_m, const GrainField* background,
                           TrajectoryPlane plane, const ViewOptions& options)
{
    if (t.size() == 0) throw InputError("the trajectory is empty: nothing to draw");
    if (!(projectile_radius_m > 0)) throw InputError("projectile radius must be positive (m)");
    const bool side = plane == TrajectoryPlane::Side;
    const auto uv = [&](Eigen::Index k) {
        return std::array<double, 2>{t.position_m(0, k), side ? -t.position_m(1, k) : t.position_m(2, k)};
    };
    SphereBatch batch;
    if (background) {
        std::vector<GrainIndex> which;
        if (side) {
            double zsum = 0;
            for (std::size_t k = 0; k < t.size(); ++k) zsum += t.position_m(2, static_cast<Eigen::Index>(k));
            const double zmid = zsum / double(t.size());
            for (std::size_t i = 0; i < background->size(); ++i)
                if (std::abs(background->position_m(2, static_cast<Eigen::Index>(i)) - zmid) <= projectile_radius_m)
                    which.push_back(static_cast<GrainIndex>(i));
        } else {
            which = visible_grains(*background, options.cull_hidden, 0.0);
        }
        batch = make_batch(*background, which);
    }
    std::array<double, 4> e{HUGE_VAL, -HUGE_VAL, HUGE_VAL, -HUGE_VAL};
    for (std::size_t k = 0; k < t.size(); ++k) {
        const auto p = uv(static_cast<Eigen::Index>(k));
        e = {std::min(e[0], p[0]), std::max(e[1], p[0]), std::min(e[2], p[1]), std::max(e[3], p[1])};
    }
    e = padded(e, 2.5 * projectile_radius_m);
    if (batch.size()) {
        const auto b = extent(batch, side);
        e = {std::min(e[0], b[0]), std::max(e[1], b[1]), std::min(e[2], b[2]), std::max(e[3], b[3])};
    }
    Rendered r = ortho_view(batch, background ? background->size() : 0, checked_region(options.region_m, e), side,
                            options, 0.3, 0.45, "elevation");
    const PlotFrame& f = r.info.frame;
    cv::Mat m = plot_area(r.image, f);
    const int rad = std::max(2, static_cast<int>(std::lround(projectile_radius_m * f.pixels_per_m())));
    const int lw = std::max(1, thickness(r.image) + 1);
    std::vector<cv::Point> path;
    for (std::size_t k = 0; k < t.size(); ++k) {
        const auto p = uv(static_cast<Eigen::Index>(k));
        path.push_back(in_plot(f, px(f, p[0], p[1])));
    }
    const cv::Scalar colour(kPathColor[0], kPathColor[1], kPathColor[2]);
    if (side) {
        // The undisturbed surface, for reference.
        const cv::Point a = in_plot(f, px(f, f.u_min_m, 0.0)), b = in_plot(f, px(f, f.u_max_m, 0.0));
        for (int x = a.x; x < b.x; x += 12)
            cv::line(m, cv::Point(x, a.y), cv::Point(std::min(x + 6, b.x), a.y), cv::Scalar(90, 90, 90), 1);
    }
    cv::polylines(m, path, false, colour, lw, cv::LINE_AA);
    // Impact point: the first contact with the undisturbed surface (else the first sample).
    std::size_t impact = t.first_contact(projectile_radius_m);
    if (impact == t.size()) impact = 0;
    cv::circle(m, path[impact], rad, cv::Scalar(0, 0, 0), lw, cv::LINE_AA);
    cv::circle(m, path.back(), rad, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
    draw_legend(r.image, f,
                {side ? "side view (x, elevation)" : "top view (x, z)", "o impact point", "* final position"});
    return r;
}

Rendered render_outline(const GrainField& grains, const CraterOverlay& ov, const ViewOptions& options)
{
    Rendered r = render_top_view(grains, options);
    const PlotFrame& f = r.info.frame;
    cv::Mat m = plot_area(r.image, f);
    const auto at = [&](double u, double v) { return in_plot(f, px(f, u, v)); };
    const int lw = std::max(2, thickness(r.image) + 1);
    if (ov.outline_m.size() >= 3) {
        std::vector<cv::Point> poly;
        for (const auto& p : ov.outline_m) poly.push_back(at(p[0], p[1]));
        cv::polylines(m, poly, true, cv::Scalar(255, 255, 255), lw + 2, cv::LINE_AA);
        cv::polylines(m, poly, true, cv::Scalar(220, 20, 60), lw, cv::LINE_AA);
    }
    if (ov.ellipse_center_m && ov.ellipse_semi_major_m > 0) {
        const cv::Point c = at((*ov.ellipse_center_m)[0], (*ov.ellipse_center_m)[1]);
        const auto axis = [&](double a) { return static_cast<int>(std::lround(std::min(a * f.pixels_per_m(), 1e6))); };
        const cv::Size axes(axis(ov.ellipse_semi_major_m), axis(ov.ellipse_semi_minor_m));
        // Image y points down, so an angle from +x towards +z (up) is clockwise negative in OpenCV.
        cv::ellipse(m, c, axes, -ov.ellipse_orientation_rad * 180.0 / std::numbers::pi, 0, 360,
                    cv::Scalar(255, 255, 255), lw, cv::LINE_AA);
    }
    const auto arrow = [&](const std::array<std::array<double, 2>, 2>& s, const char* label) {
        const cv::Point a = at(s[0][0], s[0][1]), b = at(s[1][0], s[1][1]);
        cv::arrowedLine(m, a, b, cv::Scalar(0, 0, 0), lw, cv::LINE_AA, 0, 0.04);
        cv::arrowedLine(m, b, a, cv::Scalar(0, 0, 0), lw, cv::LINE_AA, 0, 0.04);
        cv::putText(m, label, cv::Point((a.x + b.x) / 2 + 6, (a.y + b.y) / 2 - 6), cv::FONT_HERSHEY_SIMPLEX,
                    font_scale(r.image), cv::Scalar(0, 0, 0), thickness(r.image), cv::LINE_AA);
    };
    if (ov.l_x_m) arrow(*ov.l_x_m, "Lx");
    if (ov.l_z_m) arrow(*ov.l_z_m, "Lz");
    draw_legend(r.image, f, ov.legend);
    return r;
}

}  // namespace cratersim::render
