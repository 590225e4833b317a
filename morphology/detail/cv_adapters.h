// SPDX-License-Identifier: MIT
// Conversions between our ElevationMap and OpenCV matrices. Included only by morphology/*.cpp.
#pragma once

#include <opencv2/core.hpp>

#include "core/fields.h"

namespace cratersim::morphology::detail {

/// The map as a CV_32F matrix (rows along z, cols along x) sharing no memory with it; NaN kept.
cv::Mat to_mat(const ElevationMap& map);

/// 255 where the cell holds data, 0 where it is NaN (CV_8U).
cv::Mat valid_mask(const ElevationMap& map);

/// For each cell, the distance in cells to the nearest no-data cell or to the outside of the map
/// (CV_32F, Euclidean). A map with no no-data cell gives the distance to the map edge.
cv::Mat distance_to_invalid(const ElevationMap& map);

/// Widest no-data gap, in cells, that fill_small_gaps fills.
inline constexpr int kMaxFilledGapCells = 4;

/// The map with its narrow no-data gaps filled (stripes, isolated dropouts: cells that a closing
/// of the data mask with a (kMaxFilledGapCells + 1)-cell square brings in), each with the mean of
/// its filled or valid neighbours, growing inwards from the gap's edge. Wide no-data regions
/// (outside the container, beyond a wall) are left as they are. Returns the map unchanged when
/// it has no such gap.
ElevationMap fill_small_gaps(const ElevationMap& map);

}  // namespace cratersim::morphology::detail
