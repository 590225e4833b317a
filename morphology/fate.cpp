// SPDX-License-Identifier: MIT
// Fate features from the trajectory after first contact, the decision tree, and its margin.
#include "morphology/fate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "core/errors.h"

namespace cratersim::morphology {

std::string to_string(Fate f)
{
    switch (f) {
        case Fate::None: return "none";
        case Fate::PartialBurying: return "partial_burying";
        case Fate::Penetration: return "penetration";
        case Fate::SubsurfaceGlide: return "subsurface_glide";
        case Fate::SubsurfaceRise: return "subsurface_rise";
        case Fate::RetainedRicochet: return "retained_ricochet";
        case Fate::Ricochet: return "ricochet";
    }
    return "none";
}

namespace {

// The five threshold tests of the tree, in the order of FateThresholds.
enum Test { kLeaves, kMigrated, kBuriedAtEnd, kSubmergedAtDeepest, kRises, kTestCount };
using Outcomes = std::array<bool, kTestCount>;

Fate decide(const Outcomes& o, bool left_by_run)
{
    if (left_by_run || o[kLeaves]) return Fate::Ricochet;
    if (!o[kMigrated]) return o[kBuriedAtEnd] ? Fate::Penetration : Fate::PartialBurying;
    if (o[kSubmergedAtDeepest]) return o[kRises] ? Fate::SubsurfaceRise : Fate::SubsurfaceGlide;
    return Fate::RetainedRicochet;  // migrated along the surface, never wholly under
}

// Upward speed (-v_y) at sample k: the recorded velocity, else a backward difference.
double upward_speed(const Trajectory& t, std::size_t k)
{
    const auto c = static_cast<Eigen::Index>(k);
    if (static_cast<std::size_t>(t.velocity_m_s.cols()) == t.size()) return -t.velocity_m_s(1, c);
    if (k == 0) return 0.0;
    const double dt = t.time_s[k] - t.time_s[k - 1];
    return dt > 0 ? (t.position_m(1, c - 1) - t.position_m(1, c)) / dt : 0.0;
}

}  // namespace

bool is_fate_end(const std::string& e)
{
    return e.empty() || e == "rest" || e == "left_domain" || e == "rebounding" || e == "time_cap";
}

FateDecision classify_fate(const Trajectory& t, double projectile_radius_m, const std::string& ended_by,
                           const FateThresholds& th)
{
    if (!(projectile_radius_m > 0) || !std::isfinite(projectile_radius_m))
        throw InputError("classify_fate: projectile radius must be > 0 m, got " + std::to_string(projectile_radius_m));
    if (!is_fate_end(ended_by))
        throw InputError("classify_fate: ended_by '" + ended_by +
                         "' is not one of rest, left_domain, rebounding, time_cap");
    if (static_cast<std::size_t>(t.position_m.cols()) != t.size())
        throw InputError("classify_fate: the trajectory has " + std::to_string(t.size()) + " times but " +
                         std::to_string(t.position_m.cols()) + " positions");

    const double R = projectile_radius_m;
    const double dp = 2 * R;
    FateDecision d;
    d.projectile_diameter_m = dp;
    d.ended_by = ended_by;
    const std::size_t n = t.size();
    const std::size_t k0 = t.first_contact(R);
    if (k0 >= n) return d;  // never touched: Fate::None, margin 0

    FateFeatures& f = d.features;
    f.contact_index = k0;
    f.contact_time_s = t.time_s[k0];
    const auto last = static_cast<Eigen::Index>(n - 1);
    const Eigen::Vector3d p0 = t.position_m.col(static_cast<Eigen::Index>(k0));
    const Eigen::Vector3d delta = t.position_m.col(last) - p0;
    f.delta_x_m = delta.x();
    f.delta_y_m = delta.y();
    f.delta_z_m = delta.z();
    f.horizontal_travel_m = std::hypot(delta.x(), delta.z());
    f.final_depth_center_m = t.position_m(1, last);
    f.final_depth_top_m = f.final_depth_center_m - R;
    f.max_depth_center_m = -std::numeric_limits<double>::infinity();
    f.max_bottom_elevation_m = -std::numeric_limits<double>::infinity();
    const double clearance = th.leave_clearance_dp * dp;
    std::size_t k_exit = n;  // first sample whose bottom is above the clearance
    for (std::size_t k = k0; k < n; ++k) {
        const double y = t.position_m(1, static_cast<Eigen::Index>(k));
        f.max_depth_center_m = std::max(f.max_depth_center_m, y);
        const double bottom_elevation = -(y + R);
        f.max_bottom_elevation_m = std::max(f.max_bottom_elevation_m, bottom_elevation);
        if (k_exit == n && bottom_elevation > clearance) k_exit = k;
    }
    f.max_depth_top_m = f.max_depth_center_m - R;
    f.rise_after_deepest_m = f.max_depth_center_m - f.final_depth_center_m;

    const bool left_by_run = ended_by == "left_domain" || ended_by == "rebounding";
    f.left_surface = left_by_run || k_exit < n;
    f.exit_upward_speed_m_s = k_exit < n ? upward_speed(t, k_exit) : left_by_run ? upward_speed(t, n - 1) : 0.0;

    // Each test as (feature - threshold) / scale: > 0 passes, |.| is the distance to its boundary.
    // Ties go to the lower side except for the travel (>=), as documented.
    std::array<double, kTestCount> s{};
    s[kLeaves] = (f.max_bottom_elevation_m - clearance) / (th.clearance_scale_dp * dp);
    s[kMigrated] = (f.horizontal_travel_m - th.travel_dp * dp) / (th.travel_scale_dp * dp);
    s[kBuriedAtEnd] = (f.final_depth_top_m - th.submerged_top_dp * dp) / (th.depth_scale_dp * dp);
    s[kSubmergedAtDeepest] = (f.max_depth_top_m - th.submerged_top_dp * dp) / (th.depth_scale_dp * dp);
    s[kRises] = (f.rise_after_deepest_m - th.rise_dp * dp) / (th.rise_scale_dp * dp);
    Outcomes o{};
    for (int i = 0; i < kTestCount; ++i) o[i] = i == kMigrated ? s[i] >= 0 : s[i] > 0;
    d.fate = decide(o, left_by_run);

    // Margin: the nearest single-test crossing that changes the fate (a crossing the tree does not
    // look at on this path, or that leads to the same fate, is no boundary).
    double best = std::numeric_limits<double>::infinity();
    Fate other = d.fate;
    for (int i = 0; i < kTestCount; ++i) {
        Outcomes flipped = o;
        flipped[i] = !flipped[i];
        const Fate g = decide(flipped, left_by_run);
        if (g != d.fate && std::abs(s[i]) < best) best = std::abs(s[i]), other = g;
    }
    if (left_by_run) {
        // No feature bounds a ricochet the run loop saw leave; the height test, if it also passed,
        // may say it is clearer still.
        d.margin = std::max(th.ended_by_margin, o[kLeaves] ? s[kLeaves] : 0.0);
    } else {
        d.margin = best;
        d.nearest_boundary = to_string(d.fate) + "|" + to_string(other);
    }
    return d;
}

Classification FateDecision::classification() const
{
    Classification c;
    c.label = to_string(fate);
    c.margin = margin;
    const double dp = projectile_diameter_m > 0 ? projectile_diameter_m : 1.0;
    const FateFeatures& f = features;
    c.features = {{"final_depth_center_over_dp", f.final_depth_center_m / dp},
                  {"final_depth_top_over_dp", f.final_depth_top_m / dp},
                  {"max_depth_center_over_dp", f.max_depth_center_m / dp},
                  {"max_depth_top_over_dp", f.max_depth_top_m / dp},
                  {"horizontal_travel_over_dp", f.horizontal_travel_m / dp},
                  {"rise_after_deepest_over_dp", f.rise_after_deepest_m / dp},
                  {"max_bottom_elevation_over_dp", f.max_bottom_elevation_m / dp},
                  {"left_surface", f.left_surface ? 1.0 : 0.0},
                  {"exit_upward_speed_m_s", f.exit_upward_speed_m_s},
                  {"delta_x_over_dp", f.delta_x_m / dp},
                  {"delta_y_over_dp", f.delta_y_m / dp},
                  {"delta_z_over_dp", f.delta_z_m / dp}};
    return c;
}

Report fate_report(const FateDecision& d)
{
    Report r;
    r.add("fate", to_string(d.fate));
    r.add("fate_margin", d.margin);
    r.add("nearest_boundary", d.nearest_boundary);
    r.add("ended_by", d.ended_by);
    r.add("projectile_diameter_m", d.projectile_diameter_m);
    if (d.fate == Fate::None) return r;
    const FateFeatures& f = d.features;
    r.add("contact_index", static_cast<std::int64_t>(f.contact_index));
    r.add("contact_time_s", f.contact_time_s);
    const double dp = d.projectile_diameter_m;
    const std::pair<const char*, double> lengths[] = {{"final_depth_center", f.final_depth_center_m},
                                                      {"final_depth_top", f.final_depth_top_m},
                                                      {"max_depth_center", f.max_depth_center_m},
                                                      {"max_depth_top", f.max_depth_top_m},
                                                      {"horizontal_travel", f.horizontal_travel_m},
                                                      {"rise_after_deepest", f.rise_after_deepest_m},
                                                      {"max_bottom_elevation", f.max_bottom_elevation_m},
                                                      {"delta_x", f.delta_x_m},
                                                      {"delta_y", f.delta_y_m},
                                                      {"delta_z", f.delta_z_m}};
    for (const auto& [name, v] : lengths) {
        r.add(std::string(name) + "_m", v);
        r.add(std::string(name) + "_over_dp", v / dp);
    }
    r.add("left_surface", f.left_surface);
    r.add("exit_upward_speed_m_s", f.exit_upward_speed_m_s);
    return r;
}

}  // namespace cratersim::morphology
