// SPDX-License-Identifier: MIT
// Area, perimeter and second moments of simple polygons (Green's theorem), shared by the metrics and
// the analytic shapes so that both sides of a test use the same definitions.
#pragma once

#include <vector>

#include "morphology/elevation.h"

namespace cratersim::morphology::detail {

using Polygon = std::vector<PlanePoint>;

/// Moments of the region a closed polygon bounds (either orientation; the area is returned positive).
struct PolygonMoments {
    double area_m2 = 0.0;
    double centroid_x_m = 0.0, centroid_z_m = 0.0;
    double cxx_m2 = 0.0, czz_m2 = 0.0, cxz_m2 = 0.0;  ///< central second moments divided by the area
};
PolygonMoments polygon_moments(const Polygon& p);

/// Length of the closed polygon, m.
double polygon_perimeter(const Polygon& p);

/// Length of the closed polygon smoothed along its arc over `window_m`: resampled at equal arc
/// steps, then a moving average over an arc of `window_m` applied twice (a triangle of half-width
/// `window_m`), m. Wiggles of wavelength `window_m` or shorter are removed (the moving average's
/// zeros lie at its window and its fractions), shapes larger than it are kept: a circle of radius R
/// shrinks by a factor sinc^2(window / 2R) (0.4 % at R = 5 windows). The window is at most an eighth
/// of the perimeter (a tiny outline is not smoothed into a point); 0 or less: the raw perimeter.
double smoothed_perimeter(const Polygon& p, double window_m);

/// Second-moment equivalent ellipse: the uniform ellipse with the same area-normalised second
/// moments (semi-axes 2 sqrt(eigenvalue)); orientation of the major axis from +x towards +z in
/// (-pi/2, pi/2].
struct EquivalentEllipse {
    double semi_major_m = 0.0, semi_minor_m = 0.0, orientation_rad = 0.0;
};
EquivalentEllipse equivalent_ellipse(const PolygonMoments& m);

/// Extent of the polygon along the unit direction (ux, uz): {min, max} of the projections, m.
std::pair<double, double> projection_range(const Polygon& p, double ux, double uz);

/// Total length inside the polygon of the line {q : (q - c) . u = s}, i.e. the crater's thickness
/// across the axis u at abscissa s (even-odd rule; sums every chord), m.
double chord_length(const Polygon& p, PlanePoint c, double ux, double uz, double s);

}  // namespace cratersim::morphology::detail
