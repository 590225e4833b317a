// SPDX-License-Identifier: MIT
// Memory needs of beds (see capacity.h).
#include "core/capacity.h"

#include <cmath>
#include <fstream>
#include <limits>

#include <unistd.h>

#include "core/errors.h"
#include "core/fields.h"
#include "core/format.h"

namespace cratersim {

namespace {

std::string bytes_text(double b)
{
    const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    int u = 0;
    while (b >= 1024.0 && u < 6) b /= 1024.0, ++u;
    return format_sig(b, 3) + " " + units[u];
}

}  // namespace

std::uint64_t available_memory_bytes()
{
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    std::uint64_t bytes = pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page)
                                                : std::numeric_limits<std::uint64_t>::max();
    std::ifstream cgroup("/sys/fs/cgroup/memory.max");  // "max" or a number (cgroup v2)
    std::uint64_t limit = 0;
    if (cgroup >> limit && limit > 0 && limit < bytes) bytes = limit;
    return bytes;
}

MemoryNeed bed_memory_need(const Scene& scene)
{
    MemoryNeed need;
    need.grains = derive(scene).expected_grain_count;
    need.bytes = need.grains * kBedBytesPerGrain;
    return need;
}

void check_bed_fits(const Scene& scene, const std::string& scene_name, std::uint64_t memory_bytes)
{
    if (memory_bytes == 0) memory_bytes = available_memory_bytes();
    const MemoryNeed need = bed_memory_need(scene);
    const std::string what = "bed.diameter_m = " + format_number(scene.bed.diameter_m) +
                             ", bed.height_m = " + format_number(scene.bed.height_m) + ": the bed would hold " +
                             format_sig(need.grains, 3) + " grains";
    constexpr double kMaxGrains = static_cast<double>(std::numeric_limits<GrainIndex>::max()) - 1.0;
    if (!(need.grains <= kMaxGrains))
        throw InputError({Diagnostic{scene_name, 0, "",
                                     what + ": more than the " + format_sig(kMaxGrains, 3) +
                                         " a grain index can count (make the bed smaller or the grains larger)"}});
    if (!(need.bytes <= static_cast<double>(memory_bytes)))
        throw InputError({Diagnostic{scene_name, 0, "",
                                     what + ", needing about " + bytes_text(need.bytes) + " of memory (" +
                                         format_number(kBedBytesPerGrain) + " bytes per grain); this machine has " +
                                         bytes_text(static_cast<double>(memory_bytes)) +
                                         " (make the bed smaller or the grains larger)"}});
}

}  // namespace cratersim
