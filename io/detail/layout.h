// SPDX-License-Identifier: MIT
// Private to io/: names in the run file layout shared by the HDF5 writer, its reader and the
// XDMF sidecar (the schema itself is documented in io/run_file.h).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace cratersim::io::detail {

/// Datasets of a grain-field group (a trajectory names its vectors the same way).
inline constexpr const char* kPositionDataset = "position_m";
inline constexpr const char* kVelocityDataset = "velocity_m_s";
inline constexpr const char* kAngularVelocityDataset = "angular_velocity_rad_s";
inline constexpr const char* kRadiusDataset = "radius_m";
inline constexpr const char* kMaterialIdDataset = "material_id";

/// Name of snapshot `index` under /snapshots: six digits, zero-padded (000000, 000001, ...), so
/// that name order is time order.
inline std::string snapshot_name(std::size_t index)
{
    char name[24];
    std::snprintf(name, sizeof name, "%06zu", index);
    return name;
}

}  // namespace cratersim::io::detail
