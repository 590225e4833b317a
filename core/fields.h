// SPDX-License-Identifier: MIT
// Plain value types that pass between modules and into the run file: grain fields, projectile
// trajectories, elevation maps, classifications. Frame and units: docs/frame.md, sections 1-2.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace cratersim {

/// Index of a grain. 32 bits: up to 4e9 grains, far above the paper's 1e6.
using GrainIndex = std::uint32_t;

/// State of N spheres at one instant, one column per grain (structure of arrays).
struct GrainField {
    double time_s = 0.0;
    Eigen::Matrix3Xd position_m;  ///< centres, scene frame (y down)
    Eigen::Matrix3Xd velocity_m_s;
    Eigen::Matrix3Xd angular_velocity_rad_s;
    Eigen::VectorXd radius_m;
    std::vector<std::uint8_t> material_id;  ///< index into `material_names`
    std::vector<std::string> material_names;  ///< e.g. {"sand"}

    std::size_t size() const { return static_cast<std::size_t>(radius_m.size()); }
    /// Allocates n grains, zero-filled.
    void resize(std::size_t n);
    bool operator==(const GrainField& o) const;
};

/// The contacts of a grain field with their history (the tangential spring, and the rolling
/// spring of EPSD2), so that a settled bed handed to a new solver keeps the frictional forces that
/// hold it up: without them a loose bed slips and compacts as soon as it moves (sim/README.md,
/// "The bed's contacts"). Grains by their index in the field; each contact's `width` values are
/// those of the first grain with the second, in the solver's frame (world axes).
struct ContactField {
    int width = 0;  ///< history values per contact (3: tangential; 6: with the EPSD2 rolling spring)
    std::vector<GrainIndex> pair_grains;  ///< 2 per grain-grain contact: first, second
    std::vector<float> pair_history;  ///< width per grain-grain contact (the solver keeps these in floats)
    std::vector<GrainIndex> wall_grains;  ///< 1 per grain-wall contact
    std::vector<std::uint8_t> wall_index;  ///< the wall, in the container's order (floor, cylinder)
    std::vector<double> wall_history;  ///< width per grain-wall contact

    std::size_t pair_count() const { return pair_grains.size() / 2; }
    std::size_t wall_count() const { return wall_grains.size(); }
    bool empty() const { return pair_grains.empty() && wall_grains.empty(); }
    bool operator==(const ContactField& o) const = default;
};

/// The projectile's path, sampled every few steps.
struct Trajectory {
    std::vector<double> time_s;
    Eigen::Matrix3Xd position_m;
    Eigen::Matrix3Xd velocity_m_s;
    Eigen::Matrix3Xd angular_velocity_rad_s;

    std::size_t size() const { return time_s.size(); }
    /// Index of the first sample where a sphere of `radius_m` reaches the undisturbed surface
    /// (its lowest point at y >= 0, y down); size() if it never does.
    std::size_t first_contact(double radius_m) const;
    bool operator==(const Trajectory& o) const;
};

/// Elevation (up positive, -y) on a regular grid in the horizontal (x, z) plane. Cell (i, j) is
/// row i (z index), column j (x index); its centre is at x = origin_x_m + (j + 0.5) cell_size_m,
/// z = origin_z_m + (i + 0.5) cell_size_m. No-data cells hold NaN.
struct ElevationMap {
    int rows = 0;  ///< along z
    int cols = 0;  ///< along x
    double cell_size_m = 0.0;
    double origin_x_m = 0.0;
    double origin_z_m = 0.0;
    double reference_level_m = 0.0;  ///< undisturbed surface, as elevation in the scene frame
    std::vector<float> elevation_m;  ///< rows * cols, row-major

    float at(int row, int col) const { return elevation_m[static_cast<std::size_t>(row) * cols + col]; }
    bool operator==(const ElevationMap& o) const;
};

/// A class decision with the features it rests on and its distance to the nearest boundary.
struct Classification {
    std::string label;
    double margin = 0.0;  ///< >= 0; small means near a class boundary
    std::vector<std::pair<std::string, double>> features;
    bool operator==(const Classification&) const = default;
};

/// Named scalar results (snake_case keys with SI unit suffixes, e.g. `area_m2`).
using Metrics = std::vector<std::pair<std::string, double>>;

/// The value named `key` in `m`, `otherwise` (by default NaN: missing) when it has none.
double metric(const Metrics& m, const std::string& key, double otherwise = std::numeric_limits<double>::quiet_NaN());

}  // namespace cratersim
