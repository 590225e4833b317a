// SPDX-License-Identifier: MIT
// Stability of the shape classifier where classifiers fail: analytic craters of every class and on
// the class boundaries, rotated, resampled (0.5x-4x), roughened with grain-scale noise and shifted.
#pragma once

#include <string>
#include <vector>

#include "core/report.h"
#include "morphology/shape_class.h"
#include "morphology/synthetic.h"

namespace cratersim::morphology {

/// One analytic shape and the class it was designed to have.
struct StabilityCase {
    std::string name;
    SyntheticCrater crater;  ///< at the default resolution, unrotated, noise-free
    ShapeClass expected = ShapeClass::None;
    bool near_boundary = false;  ///< designed to sit on a class boundary (expected: the side it leans to)
};

/// The five class prototypes (circle, ellipse b/a = 0.6, goutte = teardrop q = 0.8 m = 1, tadpole
/// rho = 0.4 tau = 0.12, transitional = blend 0.55), the textbook drop (round head, straight tangent
/// sides meeting at a point) at half-angles 20 and 30 degrees (goutte), and four boundary shapes
/// (ellipse b/a = 0.87, teardrop m = 0.4, blends on the goutte|transitional and
/// transitional|tadpole boundaries).
std::vector<StabilityCase> stability_cases();

struct StabilityOptions {
    int variants = 24;  ///< perturbed variants per case
    unsigned seed = 12111;
    /// Resolutions relative to the default (cell d/4), cycled over the variants.
    std::vector<double> resolutions = {0.5, 1.0, 2.0, 4.0};
    double noise_fraction = 0.2;  ///< roughness amplitude / d, on 3 variants in 4
    double max_shift_grains = 3.0;  ///< uniform shift in x and z, up to this many d
};

struct StabilityRow {
    std::string name;
    ShapeClass expected = ShapeClass::None;
    bool near_boundary = false;
    ShapeClass reference = ShapeClass::None;  ///< class of the unperturbed shape
    double reference_margin = 0.0;
    int variants = 0;
    int unchanged = 0;  ///< variants classified as `reference`
    double fraction_unchanged = 0.0;
    double margin_min = 0.0, margin_median = 0.0;
    /// Largest relative error over the unperturbed shape and its rotations at default resolution.
    double area_error = 0, perimeter_error = 0, d_eq_error = 0, l_x_error = 0, l_z_error = 0, depth_error = 0,
           volume_error = 0;
};

/// Runs the sweep over `stability_cases()` (deterministic for a given seed).
std::vector<StabilityRow> run_stability(const StabilityOptions& options = {});
/// The same sweep over other cases.
std::vector<StabilityRow> run_stability(const StabilityOptions& options, const std::vector<StabilityCase>& cases);

Report stability_report(const std::vector<StabilityRow>& rows);
std::string stability_csv(const std::vector<StabilityRow>& rows);

}  // namespace cratersim::morphology
