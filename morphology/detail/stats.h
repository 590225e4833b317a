// SPDX-License-Identifier: MIT
// Small statistics shared by the morphology sources: medians and the finite range of a map.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "core/fields.h"

namespace cratersim::morphology::detail {

/// Median (mean of the two middle values for an even count); 0 for an empty vector.
inline double median(std::vector<double> v)
{
    if (v.empty()) return 0.0;
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    double m = *mid;
    if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), mid));
    return m;
}

/// {min, max} of the map's data cells; {+inf, -inf} when every cell is no-data.
inline std::pair<float, float> finite_range(const ElevationMap& map)
{
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (float v : map.elevation_m)
        if (!std::isnan(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    return {lo, hi};
}

}  // namespace cratersim::morphology::detail
