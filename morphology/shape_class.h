// SPDX-License-Identifier: MIT
// Crater shape classes of the paper (section III A/B): circle, ellipse, tadpole-like, goutte-like
// (drop) and transitional, decided from the second-moment ellipse and the width profile, with a
// margin that says how far the crater is from the nearest class boundary.
#pragma once

#include <string>
#include <vector>

#include "core/fields.h"
#include "morphology/crater.h"

namespace cratersim::morphology {

enum class ShapeClass { None, Circle, Ellipse, Tadpole, Goutte, Transitional };
/// "none", "circle", "ellipse", "tadpole", "goutte", "transitional".
std::string to_string(ShapeClass c);

/// The rules (ours; the paper does not publish thresholds). Features, all scale-free:
/// - elongation E = a / b of the second-moment ellipse;
/// - asymmetry S = (A_head - A_tail) / (A_head + A_tail) of the width profile w(s) along the long
///   axis, A_head and A_tail its integrals over the two halves of the length (the thicker half is
///   the head, so S >= 0);
/// - tail width T = mean of w over 50-85 % of the length from the head end, divided by max w;
/// - neck N = the area by which w dips below its concave hull, counted where the dip is deeper than
///   kNeckTolerance x max w (chord noise of a pixel outline stays below that), over the hull's area.
///   The chords of a convex outline are concave in s, so N = 0 for every convex crater; a tadpole's
///   narrow tail leaves its head through a neck (N ~ 0.2), the goutte -> tadpole blends in between.
/// Decision: E < round_elongation: circle. Else S < asymmetry: ellipse. Else T >= goutte_tail or
/// N <= convex_neck: goutte (a round end tapering to the other; the second condition takes in the
/// textbook drop, a round head whose straight tangent sides meet at a point, at every half-angle:
/// T = 0.39 at 10 deg, 0.56 at 30 deg, N = 0). Else T <= tadpole_tail: tadpole (round head, narrow
/// tail past a neck); in between: transitional. Margin: the smallest distance from a bounding
/// threshold, each in units of its scale (1 = one transition width away; below about 0.25 the class
/// is unsure); a goutte's margin is the larger of its two distances, either condition being enough.
/// Reference values of the analytic shapes: ellipse b/a = 0.87 has E = 1.15 (boundary); teardrop
/// q = 0.8, m = 0.4 has S = 0.10 (boundary); teardrop m = 1: S = 0.24, T = 0.68; tadpole
/// (rho = 0.4, tau = 0.12): S = 0.48, T = 0.28, N = 0.19; blend 0.55: T = 0.52, N = 0.020.
inline constexpr double kNeckTolerance = 0.03;

struct ShapeThresholds {
    double round_elongation = 1.15;
    double elongation_scale = 0.15;
    double asymmetry = 0.10;
    double asymmetry_scale = 0.10;
    double goutte_tail = 0.58;
    double tadpole_tail = 0.44;
    double tail_scale = 0.07;
    double convex_neck = 0.006;
    double neck_scale = 0.004;
};

struct ShapeFeatures {
    double elongation = 0.0;
    double asymmetry = 0.0;
    double tail_width = 0.0;
    double neck = 0.0;  ///< 1 - (area under w) / (area under w's concave hull): 0 for a convex outline
    int head_x_sign = 0;  ///< +1: the head (thicker end) lies downrange (+x), -1 uprange, 0 undecided
};

struct ShapeDecision {
    ShapeClass shape = ShapeClass::None;
    double margin = 0.0;
    std::string nearest_boundary;  ///< e.g. "circle|ellipse", "goutte|transitional"
    ShapeFeatures features;
    /// As the core value type (label, margin, features by name).
    Classification to_classification() const;
};

/// Features of a measured crater (its ellipse and width profile).
ShapeFeatures shape_features(const CraterMetrics& m);

/// The neck N of a width profile (stations w_k at k): sum(max(0, hull_k - w_k - tolerance max w)) /
/// sum(hull_k), with hull the least concave function above the stations. 0 when w is concave, as
/// the chords of every convex outline are.
double neck_depth(const std::vector<double>& w, double tolerance);

/// Classifies a measured crater; a crater without a profile (status not Found) is `None`.
ShapeDecision classify_shape(const CraterMetrics& m, const ShapeThresholds& t = {});

}  // namespace cratersim::morphology
