// SPDX-License-Identifier: MIT
// Shape features from the width profile and the decision tree with its margins.
#include "morphology/shape_class.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace cratersim::morphology {

std::string to_string(ShapeClass c)
{
    switch (c) {
        case ShapeClass::None: return "none";
        case ShapeClass::Circle: return "circle";
        case ShapeClass::Ellipse: return "ellipse";
        case ShapeClass::Tadpole: return "tadpole";
        case ShapeClass::Goutte: return "goutte";
        case ShapeClass::Transitional: return "transitional";
    }
    return "none";
}

double neck_depth(const std::vector<double>& w, double tolerance)
{
    // Upper hull of the points (k, w_k) (monotone chain), then the area between it and w.
    const std::size_t n = w.size();
    if (n < 3) return 0.0;
    std::vector<std::size_t> hull;
    for (std::size_t k = 0; k < n; ++k) {
        while (hull.size() >= 2) {
            const std::size_t a = hull[hull.size() - 2], b = hull.back();
            const double cross =
                static_cast<double>(b - a) * (w[k] - w[a]) - (w[b] - w[a]) * static_cast<double>(k - a);
            if (cross < 0) break;  // b stays above the chord from a to k
            hull.pop_back();
        }
        hull.push_back(k);
    }
    const double wmax = *std::max_element(w.begin(), w.end());
    double gap = 0, over = 0;
    for (std::size_t h = 0; h + 1 < hull.size(); ++h) {
        const std::size_t a = hull[h], b = hull[h + 1];
        for (std::size_t k = a; k < b; ++k) {
            const double t = static_cast<double>(k - a) / static_cast<double>(b - a);
            const double top = w[a] + t * (w[b] - w[a]);
            over += top;
            gap += std::max(0.0, top - w[k] - tolerance * wmax);
        }
    }
    over += w.back();
    return over > 0 ? gap / over : 0.0;
}

ShapeFeatures shape_features(const CraterMetrics& m)
{
    ShapeFeatures f;
    f.elongation = m.semi_minor_m > 0 ? m.semi_major_m / m.semi_minor_m : 0.0;
    const std::vector<double>& raw = m.profile.width_m;
    const std::size_t n = raw.size();
    if (n < 4) return f;
    // Light smoothing (3 stations) so that one noisy chord cannot move max w.
    std::vector<double> w(n);
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t a = i == 0 ? 0 : i - 1, b = std::min(n - 1, i + 1);
        double sum = 0;
        for (std::size_t j = a; j <= b; ++j) sum += raw[j];
        w[i] = sum / static_cast<double>(b - a + 1);
    }
    double first = 0, second = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double t = (static_cast<double>(i) + 0.5) / static_cast<double>(n);
        (t < 0.5 ? first : second) += w[i];
    }
    if (first + second <= 0) return f;
    const bool head_at_start = first >= second;
    if (!head_at_start) std::reverse(w.begin(), w.end());
    f.asymmetry = std::abs(first - second) / (first + second);
    const double wmax = *std::max_element(w.begin(), w.end());
    double tail = 0;
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double t = (static_cast<double>(i) + 0.5) / static_cast<double>(n);
        if (t >= 0.5 && t <= 0.85) tail += w[i], ++count;
    }
    f.tail_width = wmax > 0 && count > 0 ? tail / count / wmax : 0.0;
    f.neck = neck_depth(raw, kNeckTolerance);
    // The head is at s = 0 when head_at_start; s grows along the profile axis.
    const double head_dir_x = head_at_start ? -m.profile.axis_x : m.profile.axis_x;
    f.head_x_sign = std::abs(head_dir_x) < 1e-9 ? 0 : head_dir_x > 0 ? 1 : -1;
    return f;
}

ShapeDecision classify_shape(const CraterMetrics& m, const ShapeThresholds& t)
{
    ShapeDecision d;
    if (m.profile.width_m.size() < 4 || !(m.semi_minor_m > 0)) return d;
    d.features = shape_features(m);
    const ShapeFeatures& f = d.features;
    // Each decision's distance from its threshold, in units of the threshold's scale.
    struct Bound {
        double distance;
        const char* name;
    };
    std::vector<Bound> bounds;
    const double de = (f.elongation - t.round_elongation) / t.elongation_scale;
    if (de < 0) {
        d.shape = ShapeClass::Circle;
        bounds.push_back({-de, "circle|ellipse"});
    } else {
        bounds.push_back({de, "circle|ellipse"});
        const double ds = (f.asymmetry - t.asymmetry) / t.asymmetry_scale;
        if (ds < 0) {
            d.shape = ShapeClass::Ellipse;
            bounds.push_back({-ds, "ellipse|asymmetric"});
        } else {
            bounds.push_back({ds, "ellipse|asymmetric"});
            const double dg = (f.tail_width - t.goutte_tail) / t.tail_scale;
            const double dn = (t.convex_neck - f.neck) / t.neck_scale;
            const double dt = (t.tadpole_tail - f.tail_width) / t.tail_scale;
            if (dg >= 0 || dn >= 0) {
                d.shape = ShapeClass::Goutte;
                bounds.push_back(dg >= dn ? Bound{dg, "goutte|transitional"}
                                          : Bound{dn, dt >= 0 ? "goutte|tadpole" : "goutte|transitional"});
            } else if (dt >= 0) {
                d.shape = ShapeClass::Tadpole;
                bounds.push_back({dt, "transitional|tadpole"});
                bounds.push_back({-dn, "goutte|tadpole"});
            } else {
                d.shape = ShapeClass::Transitional;
                bounds.push_back({std::min(-dg, -dn), "goutte|transitional"});
                bounds.push_back({-dt, "transitional|tadpole"});
            }
        }
    }
    const auto nearest = std::min_element(bounds.begin(), bounds.end(),
                                          [](const Bound& a, const Bound& b) { return a.distance < b.distance; });
    d.margin = nearest->distance;
    d.nearest_boundary = nearest->name;
    return d;
}

Classification ShapeDecision::to_classification() const
{
    Classification c;
    c.label = to_string(shape);
    c.margin = margin;
    c.features = {{"elongation", features.elongation},
                  {"asymmetry", features.asymmetry},
                  {"tail_width", features.tail_width},
                  {"neck", features.neck},
                  {"head_x_sign", static_cast<double>(features.head_x_sign)}};
    return c;
}

}  // namespace cratersim::morphology
