// SPDX-License-Identifier: MIT
// ElevationMap <-> cv::Mat conversions (see detail/cv_adapters.h).
#include "morphology/detail/cv_adapters.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace cratersim::morphology::detail {

cv::Mat to_mat(const ElevationMap& map)
{
    cv::Mat m(map.rows, map.cols, CV_32F);
    for (int r = 0; r < map.rows; ++r)
        for (int c = 0; c < map.cols; ++c) m.at<float>(r, c) = map.at(r, c);
    return m;
}

cv::Mat valid_mask(const ElevationMap& map)
{
    cv::Mat m(map.rows, map.cols, CV_8U);
    for (int r = 0; r < map.rows; ++r)
        for (int c = 0; c < map.cols; ++c) m.at<std::uint8_t>(r, c) = std::isnan(map.at(r, c)) ? 0 : 255;
    return m;
}

cv::Mat distance_to_invalid(const ElevationMap& map)
{
    // Pad by one invalid cell so that the map edge counts as a wall.
    cv::Mat padded = cv::Mat::zeros(map.rows + 2, map.cols + 2, CV_8U);
    valid_mask(map).copyTo(padded(cv::Rect(1, 1, map.cols, map.rows)));
    cv::Mat dist;
    cv::distanceTransform(padded, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    return dist(cv::Rect(1, 1, map.cols, map.rows)).clone();
}

}  // namespace cratersim::morphology::detail
