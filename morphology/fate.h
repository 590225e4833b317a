// SPDX-License-Identifier: MIT
// Projectile fates of the paper (section III A): partial burying, penetration, subsurface glide,
// subsurface rise, retained ricochet, ricochet, decided from the trajectory's outcome by a small
// decision tree, with a margin that says how far the run is from the nearest fate boundary.
#pragma once

#include <cstddef>
#include <string>

#include "core/fields.h"
#include "core/report.h"

namespace cratersim::morphology {

enum class Fate { None, PartialBurying, Penetration, SubsurfaceGlide, SubsurfaceRise, RetainedRicochet, Ricochet };
/// "none", "partial_burying", "penetration", "subsurface_glide", "subsurface_rise",
/// "retained_ricochet", "ricochet".
std::string to_string(Fate f);

/// The rules (ours; the paper names the fates but publishes no thresholds). Every length is in
/// units of the projectile diameter D_p; the grains of the paper are d ~ 0.1 D_p (2.5 mm against
/// 25 mm). Depth = +y (down), elevation = -y, both relative to the undisturbed surface y = 0.
/// Features (after the first contact, the first sample whose lowest point reaches y >= 0):
/// - bottom clearance h: highest elevation of the projectile's lowest point after contact;
/// - travel s: horizontal distance |(delta_x, delta_z)| from the contact position to the end;
/// - final top depth b: final centre depth - R (> 0: wholly below the undisturbed surface);
/// - deepest top depth m: largest centre depth - R;
/// - rise r: largest centre depth - final centre depth.
/// Decision:
/// 1. `ended_by` is "left_domain" or "rebounding", or h > leave_clearance: **ricochet**;
/// 2. else s < travel: b > submerged_top: **penetration**, else **partial burying**;
/// 3. else (migrated) m > submerged_top: r > rise: **subsurface rise**, else **subsurface glide**;
///    m <= submerged_top (never wholly under: it ran along the surface and stopped there, held by
///    the grains it bulldozed): **retained ricochet**.
/// Margin: the smallest change of one feature, in units of its scale, that crosses a threshold and
/// changes the fate (1 = one transition width away; below about 0.25 the fate is unsure).
struct FateThresholds {
    /// h above which the projectile has left the bed: half a diameter (five grains) clears the
    /// heap it bulldozes, which a retained projectile may ride on by a grain or two.
    double leave_clearance_dp = 0.5;
    /// s from which the projectile has migrated: two diameters beyond the contact point. A steep
    /// penetration moves about cot(alpha) times its depth while entering (0.6-1.5 D_p at 60 deg).
    double travel_dp = 2.0;
    /// b or m above which the projectile is wholly below the surface: its top one grain (0.1 D_p)
    /// under the undisturbed level, clear of the surface grains' scatter.
    double submerged_top_dp = 0.1;
    /// r above which a submerged, migrating projectile rises: its centre climbs a radius.
    double rise_dp = 0.5;
    double clearance_scale_dp = 0.25;  ///< scale of the margin for h
    double travel_scale_dp = 0.5;  ///< for s
    double depth_scale_dp = 0.2;  ///< for b and m (two grains)
    double rise_scale_dp = 0.2;  ///< for r
    /// Margin of a ricochet decided by `ended_by` alone (no feature bounds it): a clear member.
    double ended_by_margin = 1.0;
};

struct FateFeatures {
    std::size_t contact_index = 0;  ///< first sample touching the undisturbed surface
    double contact_time_s = 0.0;
    double final_depth_center_m = 0.0;
    double final_depth_top_m = 0.0;  ///< final centre depth - R: > 0 means wholly below the surface
    double max_depth_center_m = 0.0;
    double max_depth_top_m = 0.0;  ///< max centre depth - R
    double horizontal_travel_m = 0.0;  ///< |(delta_x, delta_z)|: from first contact to the end
    double rise_after_deepest_m = 0.0;  ///< max centre depth - final centre depth (>= 0)
    double max_bottom_elevation_m = 0.0;  ///< highest elevation of the lowest point after contact
    bool left_surface = false;  ///< bottom rose above the clearance, or `ended_by` says it left
    double exit_upward_speed_m_s =
        0.0;  ///< -v_y when it left (first sample above the clearance, else the last), 0 if it never did
    double delta_x_m = 0.0, delta_y_m = 0.0, delta_z_m = 0.0;  ///< final position minus position at first contact
};

struct FateDecision {
    Fate fate = Fate::None;
    double margin = 0.0;
    std::string nearest_boundary;  ///< e.g. "penetration|subsurface_glide"; empty when none bounds it
    double projectile_diameter_m = 0.0;
    std::string ended_by;
    FateFeatures features;
    /// As the core value type: label, margin, and the features with lengths over D_p
    /// (`final_depth_center_over_dp`, ..., `delta_x_over_dp`), `left_surface` 0/1 and
    /// `exit_upward_speed_m_s`.
    Classification classification() const;
};

/// Whether classify_fate reads `ended_by`: "rest", "left_domain", "rebounding", "time_cap", or ""
/// (not recorded).
bool is_fate_end(const std::string& ended_by);

/// Classifies the projectile's fate from its sampled path.
/// \param t the trajectory (scene frame, y down); velocities are used for the exit speed when
///        present (else finite differences of the positions).
/// \param projectile_radius_m R, > 0.
/// \param ended_by why the run ended, one of "rest", "left_domain", "rebounding", "time_cap" (the
///        run loop records it), or "" when not recorded; a run that ended because the projectile
///        left the domain or was clearly rebounding away counts as having left.
/// A trajectory that never touches the surface is `Fate::None` with margin 0.
/// \throws InputError for R <= 0, an unknown `ended_by`, or position columns that do not match
///         the samples.
FateDecision classify_fate(const Trajectory& t, double projectile_radius_m, const std::string& ended_by,
                           const FateThresholds& thresholds = {});

/// The decision as a report: `fate`, `fate_margin`, `nearest_boundary`, `ended_by`,
/// `projectile_diameter_m`, each length in metres (`final_depth_center_m`, ..., `delta_x_m`) and
/// over D_p (`final_depth_center_over_dp`, ..., `delta_x_over_dp`), `left_surface`,
/// `exit_upward_speed_m_s`, `contact_index`, `contact_time_s`.
Report fate_report(const FateDecision& d);

}  // namespace cratersim::morphology
