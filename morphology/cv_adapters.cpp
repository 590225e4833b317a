// SPDX-License-Identifier: MIT
// ElevationMap <-> cv::Mat conversions (see detail/cv_adapters.h).
#include "morphology/detail/cv_adapters.h"

#include <cmath>
#include <utility>
#include <vector>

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

ElevationMap fill_small_gaps(const ElevationMap& map)
{
    if (map.rows <= 0 || map.cols <= 0 || map.elevation_m.size() != static_cast<std::size_t>(map.rows) * map.cols)
        return map;
    const cv::Mat valid = valid_mask(map);
    if (cv::countNonZero(valid) == 0) return map;
    // Closing inside a border of data, so that the map edge does not pull no-data inwards.
    const int k = kMaxFilledGapCells + 1, pad = k;
    cv::Mat padded;
    cv::copyMakeBorder(valid, padded, pad, pad, pad, pad, cv::BORDER_REPLICATE);
    cv::Mat closed;
    cv::morphologyEx(padded, closed, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {k, k}));
    cv::Mat todo = closed(cv::Rect(pad, pad, map.cols, map.rows)) & ~valid;
    if (cv::countNonZero(todo) == 0) return map;
    ElevationMap out = map;
    for (int pass = 0; pass < 2 * k && cv::countNonZero(todo) > 0; ++pass) {
        std::vector<std::pair<std::size_t, float>> fills;
        for (int r = 0; r < map.rows; ++r) {
            for (int c = 0; c < map.cols; ++c) {
                if (!todo.at<std::uint8_t>(r, c)) continue;
                double sum = 0.0;
                int n = 0;
                for (int dr = -1; dr <= 1; ++dr)
                    for (int dc = -1; dc <= 1; ++dc) {
                        const int rr = r + dr, cc = c + dc;
                        if (rr < 0 || cc < 0 || rr >= map.rows || cc >= map.cols || todo.at<std::uint8_t>(rr, cc))
                            continue;
                        const float v = out.at(rr, cc);
                        if (!std::isnan(v)) sum += v, ++n;
                    }
                if (n > 0) fills.emplace_back(static_cast<std::size_t>(r) * map.cols + c, static_cast<float>(sum / n));
            }
        }
        if (fills.empty()) break;
        for (const auto& [i, v] : fills) {
            out.elevation_m[i] = v;
            todo.at<std::uint8_t>(static_cast<int>(i / map.cols), static_cast<int>(i % map.cols)) = 0;
        }
    }
    return out;
}

}  // namespace cratersim::morphology::detail
