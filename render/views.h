// SPDX-License-Identifier: MIT
// Off-screen views of beds, craters and trajectories, as a researcher puts them in a paper:
// orthographic top view coloured by elevation (paper fig. 4), oblique perspective view with
// lighting, trajectory overlays (paper figs. 5 and 11) and crater-outline overlays. Colour maps
// are perceptually uniform (viridis), with a colour bar and a scale bar in mm.
// Frame (docs/frame.md, section 1 'Frame'): x along the impact, y down, z = x cross y; elevation = -y.
// In top views x points right and z up (the left of the motion is up); in side views x right,
// elevation up.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/fields.h"
#include "render/image.h"

namespace cratersim::render {

/// Mapping of an orthographic plot between world coordinates (u right, v up, in m) and pixels
/// of the image (x right, y down; pixel (i, j) covers [i, i+1) x [j, j+1)).
struct PlotFrame {
    double u_min_m = 0, u_max_m = 1, v_min_m = 0, v_max_m = 1;  ///< world extent shown
    int x0 = 0, y0 = 0, width = 1, height = 1;  ///< pixel rectangle in the image

    double pixels_per_m() const { return width / (u_max_m - u_min_m); }
    /// Continuous pixel coordinates of world point (u, v).
    std::array<double, 2> to_pixel(double u, double v) const;
};

/// Image sides accepted, pixels. The upper bound is what this machine's OSMesa (llvmpipe) renders
/// in one pass: its float framebuffer refuses ~14000 x 14000, and 8192 x 8192 takes ~30 s, 3 GB.
inline constexpr int kMinImageSide = 16;
inline constexpr int kMaxImageSide = 8192;

struct ViewOptions {
    int width = 1024;  ///< image size in pixels (kMinImageSide to kMaxImageSide a side)
    int height = 1024;
    /// Colour range. Default: the visible surface's 1st to 99th percentile, extended to its
    /// extremes through closely spaced values; surface beyond the range (a grain in flight) is
    /// drawn in a marker colour, magenta above, light blue below, with a triangle on the bar.
    std::optional<double> elevation_min_m;
    std::optional<double> elevation_max_m;
    /// World region shown, {u_min, u_max, v_min, v_max} in m: (x, z) in top views, (x, elevation)
    /// in side views. Default: everything drawn, with a margin.
    std::optional<std::array<double, 4>> region_m;
    bool color_bar = true;  ///< dropped on images too small to hold it beside the plot
    bool scale_bar = true;
    std::string title;  ///< dropped on images too small to hold it above the plot
    /// Supersampling factor per axis for anti-aliasing; 0 = automatic (2 up to 2048 px, else 1).
    int supersample = 0;
    /// Skip grains that cannot be seen from above (hidden under the grains over them).
    bool cull_hidden = true;
    /// Darkening of surfaces turned from the light, 0 (flat colours) to 1; default per view.
    std::optional<double> relief_shading;
};

/// What was drawn, for tests, overlays and reports.
struct RenderInfo {
    PlotFrame frame;
    double elevation_min_m = 0;  ///< colour-bar range
    double elevation_max_m = 0;
    std::size_t grains_total = 0;
    std::size_t grains_drawn = 0;
    std::array<int, 4> color_bar_px{0, 0, 0, 0};  ///< x0, y0 (top = max), x1, y1 (bottom = min); zeros if none
    /// Rendered (supersampled) pixels of the surface above / below the colour range, drawn marked.
    std::size_t pixels_above_range = 0;
    std::size_t pixels_below_range = 0;
    double scale_bar_m = 0;  ///< length the scale bar stands for (0 if none)
    int scale_bar_px = 0;
    /// Elevation of the visible surface at plot resolution (frame.width x frame.height, row 0 at
    /// the top), NaN where nothing was drawn.
    std::vector<float> elevation_m;
    double render_s = 0;  ///< wall time of the OpenGL pass
};

struct Rendered {
    Image image;
    RenderInfo info;
};

/// A sphere drawn in a solid steel colour (the projectile).
struct SphereShape {
    std::array<double, 3> center_m{0, 0, 0};
    double radius_m = 0;
};

/// Orthographic top view of the grains coloured by surface elevation.
/// \throws RenderError without an OpenGL 4.5 context; InputError for an unsupported size.
Rendered render_top_view(const GrainField& grains, const ViewOptions& options = {});

struct ObliqueOptions {
    ViewOptions view;
    double azimuth_deg = 20.0;  ///< camera around the vertical; 0 = on the -z side, looking towards +z
    double elevation_deg = 35.0;  ///< camera above the horizon
    double fov_deg = 30.0;  ///< vertical field of view
    std::optional<std::array<double, 3>> target_m;  ///< point looked at; default: the impact area
};

/// Perspective view with lighting; grains as shaded spheres coloured by elevation, the projectile
/// (if given) in steel grey at its place.
Rendered render_oblique_view(const GrainField& grains, const std::optional<SphereShape>& projectile,
                             const ObliqueOptions& options = {});

enum class TrajectoryPlane { Top, Side };

/// The projectile's path over the bed, seen from above (x, z) or from the side (x, elevation):
/// impact point as an empty circle, final position as a filled circle (true size), path as a line.
/// `background` (optional) is drawn faded under the path; in side views only grains within one
/// projectile radius of the path's mean z.
Rendered render_trajectory(const Trajectory& trajectory, double projectile_radius_m, const GrainField* background,
                           TrajectoryPlane plane, const ViewOptions& options = {});

/// Crater outline, equivalent ellipse and L_x / L_z arrows, with a legend, over a top view.
struct CraterOverlay {
    std::vector<std::array<double, 2>> outline_m;  ///< closed polygon, (x, z)
    std::optional<std::array<double, 2>> ellipse_center_m;
    double ellipse_semi_major_m = 0;
    double ellipse_semi_minor_m = 0;
    double ellipse_orientation_rad = 0;  ///< major axis angle from +x towards +z
    std::optional<std::array<std::array<double, 2>, 2>> l_x_m;  ///< end points (x, z) of the L_x arrow
    std::optional<std::array<std::array<double, 2>, 2>> l_z_m;
    std::vector<std::string> legend;  ///< lines, e.g. "class: ellipse", "L_x/L_z = 1.42"
};

Rendered render_outline(const GrainField& grains, const CraterOverlay& overlay, const ViewOptions& options = {});

}  // namespace cratersim::render
