// SPDX-License-Identifier: MIT
// Whether a scene's bed can be held in this machine's memory: the expected grain count times the
// solver's measured footprint per grain, against the physical memory (and the grain index type).
#pragma once

#include <cstdint>
#include <string>

#include "core/scene.h"

namespace cratersim {

/// Memory a run takes per grain of its bed, bytes. The bed preparation: 1083 bytes of solver state
/// per inserted grain plus ~0.2 kB of stage copies (sim/README.md, "Cost"), and about 1.5 grains
/// inserted per grain kept (23 139 for 15 078 on the calibration bed): ~2000. The impact run with
/// the bed's contacts (sim/README.md, "The bed's contacts": about three a grain, in the bed file's
/// copy and, asleep, in the solver's frozen table): fig4b on the paper's 400 mm bed peaked at
/// 3.0 GB resident for 992 799 grains, 3030 a grain; rounded up.
inline constexpr double kBedBytesPerGrain = 3200.0;

/// Memory of this machine, bytes: the physical memory, or the control group's limit if smaller.
std::uint64_t available_memory_bytes();

struct MemoryNeed {
    double grains = 0.0;  ///< expected grain count (phi V_bed / <V_grain>)
    double bytes = 0.0;  ///< grains x kBedBytesPerGrain
};

/// What preparing the scene's bed would take.
MemoryNeed bed_memory_need(const Scene& scene);

/// Refuses a scene whose bed cannot be prepared here: more grains than a grain index can count
/// (2^32 - 1), or more memory than `memory_bytes` (default: available_memory_bytes()).
/// \throws InputError naming `scene_name`, bed.diameter_m and bed.height_m, the grain count, the
///         memory it would need and what there is.
void check_bed_fits(const Scene& scene, const std::string& scene_name, std::uint64_t memory_bytes = 0);

}  // namespace cratersim
