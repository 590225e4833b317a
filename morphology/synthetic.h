// SPDX-License-Identifier: MIT
// Analytic crater shapes of every class, rendered as elevation maps, with their exact metrics:
// the test bed of the metrics and of the shape classifier (tests and `cratersim morphology-report`).
#pragma once

#include <string>

#include "core/fields.h"

namespace cratersim::morphology {

/// Outline families. Every outline is the region |v| <= h(u), -1 <= u <= 1, in units of half the
/// crater length L/2 (u along the long axis, head at u = -1), star-shaped about (star_u, 0).
enum class OutlineFamily {
    Ellipse,  ///< h = q sqrt(1 - u^2); q = 1 is a circle
    Drop,  ///< teardrop h = q sqrt(1 - u^2) ((1 - u) / 2)^(m/2): round head, tapering tail, m = 0 is an ellipse
    Tadpole,  ///< circle of radius rho at u = -1 + rho, union a thin ellipse of half-width tau to u = 1
    Blend,  ///< (1 - lambda) Drop(q, m) + lambda Tadpole(rho, tau): the goutte -> tadpole family
    /// The textbook drop: a round head whose straight sides, tangent to it, meet at a point (the
    /// tail's apex at u = 1) at the half-angle `half_angle_deg`; convex for every half-angle.
    PointedDrop,
};

struct OutlineShape {
    OutlineFamily family = OutlineFamily::Ellipse;
    double q = 1.0;  ///< Ellipse, Drop: half-width scale (b / a for the ellipse)
    double m = 1.0;  ///< Drop: taper exponent
    double rho = 0.4;  ///< Tadpole: head radius, half-lengths
    double tau = 0.12;  ///< Tadpole: tail half-width, half-lengths
    double lambda = 0.0;  ///< Blend: 0 drop, 1 tadpole
    double half_angle_deg = 20.0;  ///< PointedDrop: half-angle of the tail's tip, (0, 90) degrees

    /// Half-width at u, half-lengths (0 outside [-1, 1]).
    double half_width(double u) const;
    /// The point on the axis the outline is star-shaped about (the bowl's deepest point).
    double star_u() const;
};

/// A paraboloid bowl over a star-shaped outline: along the ray from the star centre at angle theta,
/// elevation = -H (1 - rho^2) with rho = r / R(theta) inside, and a raised rim
/// H_rim (s e^(1 - s))^2, s = (rho - 1) / w outside (crest H_rim at rho = 1 + w). Every contour of the
/// bowl is the outline scaled about the star centre, so the metrics of the crater at any depth
/// threshold are exact (see `analytic_metrics`). Optional grain-scale roughness: value noise on a
/// lattice of spacing d in the scene frame (independent of the cell size), amplitude `noise_m`.
struct SyntheticCrater {
    OutlineShape shape;
    double length_m = 0.06;  ///< outline length along the long axis, m
    double depth_m = 0.012;  ///< H, m
    double rim_height_m = 0.002;  ///< H_rim, m
    double rim_width = 0.12;  ///< w, fraction of R(theta)
    double rotation_rad = 0.0;  ///< long axis angle from +x towards +z, head towards -x at 0
    double centre_x_m = 0.0;  ///< centre of the outline's extent, m
    double centre_z_m = 0.0;
    double grain_diameter_m = 2.5e-3;
    double cell_size_m = 0.0;  ///< 0: d / 4
    double noise_m = 0.0;  ///< roughness amplitude (peak), m
    unsigned noise_seed = 1;
    double map_size_factor = 2.2;  ///< square map of side factor x length, centred on (0, 0)
    double base_level_m = 0.0;  ///< absolute elevation of the undisturbed surface, m
};

/// Renders the crater as an elevation map (absolute: the undisturbed surface at base_level_m,
/// reference_level_m left 0 so that the level has to be measured).
ElevationMap render_synthetic(const SyntheticCrater& crater);

/// Exact metrics of the crater cut at `threshold_m` below the undisturbed level (the outline
/// scaled by sqrt(1 - t/H) about the star centre), from the analytic curve sampled densely
/// (8192 rays; relative error below 1e-6).
struct AnalyticMetrics {
    double area_m2 = 0, perimeter_m = 0, d_eq_m = 0, l_x_m = 0, l_z_m = 0;
    double max_depth_m = 0, volume_m3 = 0, rim_height_m = 0;
    double centroid_x_m = 0, centroid_z_m = 0, semi_major_m = 0, semi_minor_m = 0;
};
AnalyticMetrics analytic_metrics(const SyntheticCrater& crater, double threshold_m);

/// A bed of spheres laid one by one, for grain-field maps whose grain size and surface are known
/// without a DEM run: each sphere is dropped at a random (x, z) of the square, tried at 8 places
/// within a diameter of it, and laid at the lowest of them where it first touches a sphere (or the
/// floor, elevation 0): a random surface of exposed caps about a grain rough, like a poured bed. Optionally a
/// spherical bowl is left empty (the spheres whose centres fall inside it are not laid). Scene
/// frame: y down, elevation -y; one material "sand". Deterministic for a seed.
struct DepositedBed {
    double half_width_m = 0.05;  ///< the square [-h, h]^2 in x and z, m
    double grain_diameter_m = 2.5e-3;  ///< mean diameter d, m
    double size_spread = 0.16;  ///< diameters uniform in d (1 +- spread)
    double layers = 5.0;  ///< grains laid: layers x (2 h / d)^2
    unsigned seed = 1;
    double bowl_diameter_m = 0.0;  ///< 0: no bowl; else its diameter at the bed's top, m
    double bowl_depth_m = 0.0;  ///< below the bed's top, m
};
GrainField deposit_grains(const DepositedBed& bed);

}  // namespace cratersim::morphology
