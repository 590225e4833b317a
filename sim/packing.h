// SPDX-License-Identifier: MIT
// Measuring a granular bed: packing fraction in a probe region from the exact sphere-region
// volumes of intersection, its vertical profile, the top surface, overlaps, the size histogram.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace cratersim::sim {

/// A vertical cylinder around the y axis cut by two horizontal planes: rho < radius_m,
/// y_min_m < y < y_max_m (scene frame, y down).
struct ProbeRegion {
    double radius_m = 0.0;
    double y_min_m = 0.0;
    double y_max_m = 0.0;
    /// Volume of the region, in m^3 (0 when empty: radius <= 0 or y_max <= y_min).
    double volume_m3() const;
};

/// Volume of the intersection of the sphere (centre, radius) with the region, in m^3. Exact for
/// the planes (spherical caps); the cylinder's curved boundary is integrated slice by slice (the
/// disc-disc lens area, closed form) by adaptive Simpson quadrature to a relative error below
/// 1e-10 of the sphere's volume.
double sphere_region_volume(const Eigen::Vector3d& centre_m, double radius_m, const ProbeRegion& region);

/// Solid volume of the spheres inside the region divided by its volume.
double packing_fraction(const Eigen::Matrix3Xd& centres_m, const std::vector<double>& radii_m,
                        const ProbeRegion& region);

/// Packing fraction in horizontal slabs of the cylinder rho < radius_m, from y_top_m downwards.
struct PhiSlab {
    double y_min_m = 0.0;  ///< slab top (depth)
    double y_max_m = 0.0;  ///< slab bottom (depth)
    double phi = 0.0;
};
std::vector<PhiSlab> packing_profile(const Eigen::Matrix3Xd& centres_m, const std::vector<double>& radii_m,
                                     double radius_m, double y_top_m, double y_bottom_m, double slab_m);

/// The top surface of a bed: in the square cells of side cell_m (a grid with a node on the axis)
/// lying wholly inside the disc rho < radius_m, the highest grain top (smallest y - r) of each
/// cell that holds a grain centre. cell_m is reduced to radius_m / sqrt(2) where larger, so that
/// the four cells around the axis always count.
struct SurfaceStats {
    double mean_y_m = 0.0;  ///< mean depth of the cells' tops
    double std_m = 0.0;  ///< standard deviation of the cells' tops
    std::size_t cells = 0;
};
SurfaceStats top_surface(const Eigen::Matrix3Xd& centres_m, const std::vector<double>& radii_m, double radius_m,
                         double cell_m);

/// Largest overlap (r_i + r_j - |x_i - x_j|, 0 when none) over all pairs, divided by the smaller
/// diameter of the pair. Cell grid, O(N).
double max_overlap_over_diameter(const Eigen::Matrix3Xd& centres_m, const std::vector<double>& radii_m);

/// Number of spheres of each diameter: sphere i counts in bin k when |2 r_i - diameters_m[k]| is
/// the smallest; the result has diameters_m.size() entries.
std::vector<std::size_t> size_histogram(const std::vector<double>& radii_m, const std::vector<double>& diameters_m);

}  // namespace cratersim::sim
