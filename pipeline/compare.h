// SPDX-License-Identifier: MIT
// The inverse match (`cratersim compare`): which simulated impacts of a sweep made a crater most
// like a given one, by the scale-free, orientation-free descriptors of both.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "morphology/analyze.h"
#include "pipeline/sweep_charts.h"

namespace cratersim::pipeline {

/// The descriptors compared: free of the crater's size (ratios to D_area) and of its orientation
/// (a real crater's impact direction is unknown), each from a summary column or a measured crater:
/// log(ellipticity a/b), log(Feret diameter / D_area), depth / D_area, rim height / D_area,
/// log(volume / D_area^3), log(Hu's first invariant).
inline constexpr int kCompareDescriptors = 6;
const std::array<const char*, kCompareDescriptors>& compare_descriptor_names();

/// The descriptors of a measured crater (NaN where a metric is missing or not positive; the three
/// of relief for an outline without a map, max_depth_m = 0): NaN descriptors of the query are left
/// out of the distance.
std::array<double, kCompareDescriptors> crater_descriptors(const morphology::CraterMetrics& m);

/// One simulated crater of the summary, ranked.
struct CompareMatch {
    std::string case_name;
    int line = 0;  ///< its row's line in the summary
    double distance = 0.0;
    std::string crater_class, fate;
    /// The impact conditions: alpha_deg, froude, packing_fraction, spin_nu (NaN when absent).
    std::array<double, 4> conditions{};
    std::string run_path;  ///< summary folder / runs / case.h5 (may not exist)
};

inline constexpr std::array<const char*, 4> kCompareConditions = {"alpha_deg", "froude", "packing_fraction", "spin_nu"};

struct CompareResult {
    std::array<double, kCompareDescriptors> query{};
    std::array<double, kCompareDescriptors> scale{};  ///< each descriptor's spread over the summary
    std::vector<CompareMatch> matches;  ///< best first, the top K
    std::size_t candidates = 0;  ///< done cases with a crater and every descriptor
    /// Over the top K: {min, max} of each condition (the rough interval of the impact).
    std::array<std::pair<double, double>, 4> interval{};
};

/// Ranks the summary's done cases with a crater by the distance to `query`: the root mean square,
/// over the descriptors, of the difference divided by the descriptor's spread among the
/// candidates (its standard deviation, at least 5 % of its median's magnitude and 1e-6: a
/// descriptor every case shares does not weigh a thousandfold).
/// \throws InputError naming the summary when it has no such column or no candidate.
CompareResult compare_with_summary(const std::array<double, kCompareDescriptors>& query, const SummaryTable& summary,
                                   int top);

/// The query crater's outline and the best matches' outlines (from their run files, re-analysed),
/// side by side, each centred on its centroid and scaled by its D_area/2, with its case, distance,
/// class and conditions: `path` (PNG or SVG). Matches whose run file cannot be read are drawn as a
/// note. \throws IoError when the figure cannot be written.
void write_compare_figure(const morphology::CraterMeasurement& query, const std::string& query_name,
                          const CompareResult& result, const std::string& path);

}  // namespace cratersim::pipeline
