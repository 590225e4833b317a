// SPDX-License-Identifier: MIT
// Scene files: TOML parsing (toml++), include resolution, validation with file:line messages,
// and the inverse (resolved scene back to TOML). read_scene() and to_toml() list the same keys;
// the round-trip tests (tests/core/scene_test.cpp) keep the two in step.
#include "core/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "core/embedded.h"
#include "core/errors.h"
#include "core/format.h"
#include "core/input_file.h"

namespace cratersim {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Small value helpers

std::vector<double> GrainSpec::number_fractions() const
{
    double sum = 0.0;
    for (double w : number_weights) sum += w;
    std::vector<double> f(number_weights.size());
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = number_weights[i] / sum;
    return f;
}

double GrainSpec::mean_diameter_m() const
{
    const auto f = number_fractions();
    double d = 0.0;
    for (std::size_t i = 0; i < f.size(); ++i) d += f[i] * diameters_m[i];
    return d;
}

double GrainSpec::mean_volume_m3() const
{
    const auto f = number_fractions();
    double v = 0.0;
    for (std::size_t i = 0; i < f.size(); ++i) v += f[i] * std::numbers::pi / 6.0 * std::pow(diameters_m[i], 3);
    return v;
}

double GrainSpec::min_diameter_m() const { return *std::min_element(diameters_m.begin(), diameters_m.end()); }

double GrainSpec::max_diameter_m() const { return *std::max_element(diameters_m.begin(), diameters_m.end()); }

double Scene::impact_speed_m_s() const
{
    if (impact.speed_m_s) return *impact.speed_m_s;
    return std::sqrt(2.0 * gravity_m_s2 * impact.fall_height_m.value_or(0.0));
}

Vec3 Scene::impact_velocity_m_s() const
{
    const double a = impact.alpha_deg * std::numbers::pi / 180.0;
    const double v = impact_speed_m_s();
    return {v * std::cos(a), v * std::sin(a), 0.0};
}

Vec3 Scene::spin_rad_s() const
{
    const SpinSpec& s = impact.spin;
    if (s.axis == SpinAxis::Vector) return s.vector_rad_s;
    double rate = 0.0;
    if (s.rate_rad_s) rate = *s.rate_rad_s;
    else if (s.nu) rate = *s.nu * impact_speed_m_s() / grains.mean_diameter_m();
    const double a = impact.alpha_deg * std::numbers::pi / 180.0;
    switch (s.axis) {
        case SpinAxis::Transverse: return {0.0, 0.0, rate};
        case SpinAxis::Vertical: return {0.0, rate, 0.0};
        case SpinAxis::ImpactDirection: return {rate * std::cos(a), rate * std::sin(a), 0.0};
        case SpinAxis::Vector: break;
    }
    return s.vector_rad_s;
}

bool Scene::operator==(const Scene& o) const
{
    return materials == o.materials && bed == o.bed && grains == o.grains && projectile == o.projectile &&
           impact == o.impact && normal_model == o.normal_model && rolling_model == o.rolling_model &&
           characteristic_velocity_m_s == o.characteristic_velocity_m_s && grain_grain == o.grain_grain &&
           grain_projectile == o.grain_projectile && grain_wall == o.grain_wall &&
           projectile_wall == o.projectile_wall && run == o.run && output == o.output && gravity_m_s2 == o.gravity_m_s2;
}

ContactModel Scene::contact_model() const
{
    ContactModel m;
    m.normal = normal_model;
    m.rolling = rolling_model;
    return m;
}

namespace {

// The scene files' names of each enumeration: read by the scene reader, written by to_string.
const std::vector<std::pair<std::string, BedMethod>> kBedMethodNames = {
    {"auto", BedMethod::Auto}, {"poured", BedMethod::Poured}, {"tiled", BedMethod::Tiled}};
const std::vector<std::pair<std::string, TiledRelax>> kTiledRelaxNames = {
    {"auto", TiledRelax::Auto}, {"band", TiledRelax::Band}, {"whole", TiledRelax::Whole}};
const std::vector<std::pair<std::string, SpinAxis>> kSpinNames = {{"vector", SpinAxis::Vector},
                                                                  {"transverse", SpinAxis::Transverse},
                                                                  {"vertical", SpinAxis::Vertical},
                                                                  {"impact_direction", SpinAxis::ImpactDirection}};

/// `v`'s name in `names` ("?" for a value it lacks).
template <class E>
const char* name_in(const std::vector<std::pair<std::string, E>>& names, E v)
{
    for (const auto& [name, value] : names)
        if (value == v) return name.c_str();
    return "?";
}

}  // namespace

const char* to_string(TiledRelax m) { return name_in(kTiledRelaxNames, m); }

const char* to_string(BedMethod m) { return name_in(kBedMethodNames, m); }

const char* to_string(SpinAxis a) { return name_in(kSpinNames, a); }

// ---------------------------------------------------------------------------------------------
// Derived numbers

namespace {

std::string spin_sense(const Scene& s, const Vec3& w)
{
    // Frame: x along the motion, y down, z to the left. Transverse omega_z > 0 moves the bottom of
    // the sphere rearwards (omega_z z x R y = -omega_z R x): the sense of forward rolling, topspin.
    // Vertical omega_y > 0 points down: clockwise seen from above, front surface moving right.
    const double a = s.impact.alpha_deg * std::numbers::pi / 180.0;
    const double along = w[0] * std::cos(a) + w[1] * std::sin(a);
    const double tol = 1e-12 * (std::abs(w[0]) + std::abs(w[1]) + std::abs(w[2]) + 1e-300);
    std::vector<std::string> parts;
    if (std::abs(w[2]) > tol)
        parts.push_back(w[2] > 0 ? "topspin (omega_z > 0: bottom surface moves rearwards, as in forward rolling)"
                                 : "backspin (omega_z < 0: bottom surface moves forwards)");
    if (std::abs(w[1]) > tol && s.impact.spin.axis != SpinAxis::ImpactDirection)
        parts.push_back(w[1] > 0 ? "clockwise seen from above (omega_y > 0: front surface moves right)"
                                 : "counter-clockwise seen from above (omega_y < 0: front surface moves left)");
    if (s.impact.spin.axis == SpinAxis::ImpactDirection && std::abs(along) > tol)
        parts.push_back(along > 0 ? "spiral, clockwise seen from behind (omega along the impact direction)"
                                  : "spiral, counter-clockwise seen from behind (omega against the impact direction)");
    if (parts.empty()) return "none";
    std::string out = parts[0];
    for (std::size_t i = 1; i < parts.size(); ++i) out += "; " + parts[i];
    return out;
}

double sign_of_spin(const Scene& s, const Vec3& w)
{
    switch (s.impact.spin.axis) {
        case SpinAxis::Transverse: return w[2] < 0 ? -1.0 : 1.0;
        case SpinAxis::Vertical: return w[1] < 0 ? -1.0 : 1.0;
        case SpinAxis::ImpactDirection: return w[1] < 0 ? -1.0 : 1.0;  // sign of the j component (paper)
        case SpinAxis::Vector: break;
    }
    return 1.0;  // a general vector has no named component: nu is reported unsigned
}

}  // namespace

SceneDerived derive(const Scene& s)
{
    SceneDerived d;
    const Material& grain = s.grain_material();
    const Material& proj = s.projectile_material();
    d.impact_speed_m_s = s.impact_speed_m_s();
    d.fall_height_m = d.impact_speed_m_s * d.impact_speed_m_s / (2.0 * s.gravity_m_s2);
    d.froude = d.impact_speed_m_s * d.impact_speed_m_s / (s.gravity_m_s2 * s.projectile.diameter_m);
    d.spin_rad_s = s.spin_rad_s();
    const double wmag = std::hypot(d.spin_rad_s[0], d.spin_rad_s[1], d.spin_rad_s[2]);
    const double dmean = s.grains.mean_diameter_m();
    d.spin_nu = d.impact_speed_m_s > 0 ? sign_of_spin(s, d.spin_rad_s) * wmag * dmean / d.impact_speed_m_s : 0.0;
    d.spin_sense = spin_sense(s, d.spin_rad_s);

    d.rayleigh_time_grain_s = rayleigh_time(grain, 0.5 * s.grains.min_diameter_m());
    d.rayleigh_time_projectile_s = rayleigh_time(proj, 0.5 * s.projectile.diameter_m);
    d.rayleigh_time_critical_s = std::min(d.rayleigh_time_grain_s, d.rayleigh_time_projectile_s);
    d.dt_over_rayleigh = s.run.dt_s / d.rayleigh_time_critical_s;

    const double rg = 0.5 * dmean;
    const double mg = grain.density_kg_m3 * std::numbers::pi / 6.0 * dmean * dmean * dmean;
    const double rp = 0.5 * s.projectile.diameter_m;
    const double mp = proj.density_kg_m3 * std::numbers::pi / 6.0 * std::pow(s.projectile.diameter_m, 3);
    if (d.impact_speed_m_s > 0) {
        d.hertz_time_grain_grain_s =
            hertz_contact_time(0.5 * mg, 0.5 * rg, effective_youngs_modulus(grain, grain), d.impact_speed_m_s);
        d.hertz_time_grain_projectile_s = hertz_contact_time(mg * mp / (mg + mp), rg * rp / (rg + rp),
                                                             effective_youngs_modulus(grain, proj), d.impact_speed_m_s);
    }
    const double bed_volume = std::numbers::pi / 4.0 * s.bed.diameter_m * s.bed.diameter_m * s.bed.height_m;
    d.expected_grain_count = s.bed.packing_fraction * bed_volume / s.grains.mean_volume_m3();

    // Uehara et al. (paper eq. 4): D_c = 0.90 (rho_p / (rho mu_rep^2))^(1/4) D_p^(3/4) H^(1/4).
    const double mu_rep = std::tan(s.bed.repose_angle_deg * std::numbers::pi / 180.0);
    d.uehara_crater_diameter_m = 0.90 * std::pow(proj.density_kg_m3 / (grain.density_kg_m3 * mu_rep * mu_rep), 0.25) *
                                 std::pow(s.projectile.diameter_m, 0.75) * std::pow(d.fall_height_m, 0.25);
    return d;
}

BedSizing estimate_bed_size(const Scene& s)
{
    BedSizing z;
    const SceneDerived d = derive(s);
    const double dp = s.projectile.diameter_m, dmean = s.grains.mean_diameter_m();
    const double mu_rep = std::tan(s.bed.repose_angle_deg * std::numbers::pi / 180.0);
    const double rho_bulk = s.bed.packing_fraction * s.grain_material().density_kg_m3;
    const double k =
        0.14 / mu_rep * std::sqrt(s.projectile_material().density_kg_m3 / rho_bulk) * std::pow(dp, 2.0 / 3.0);
    double depth = k * std::cbrt(d.fall_height_m);
    for (int it = 0; it < 50; ++it) depth = k * std::cbrt(d.fall_height_m + depth);  // H = h + d (contracts fast)
    const double alpha = s.impact.alpha_deg * std::numbers::pi / 180.0;
    z.crater_diameter_m = d.uehara_crater_diameter_m;
    z.penetration_m = depth;
    z.travel_m = s.impact.alpha_deg >= 90.0 ? 0.0 : depth / std::tan(alpha);
    z.wall_margin_m = s.bed.wall_margin_diameters * dmean;
    z.floor_margin_m = s.bed.floor_margin_diameters * dmean;
    z.crater_capsule_radius_m = 0.5 * std::max(z.crater_diameter_m, dp) + z.wall_margin_m;
    z.capsule_radius_m = std::max(z.crater_capsule_radius_m, s.bed.wall_distance_projectile_diameters * dp);
    z.point_m = s.impact.point_m;
    if (z.point_m[0] == 0.0 && z.point_m[1] == 0.0 && z.travel_m > 0.0) z.point_m[0] = -0.5 * z.travel_m;
    const double r0 = std::hypot(z.point_m[0], z.point_m[1]), r1 = std::hypot(z.point_m[0] + z.travel_m, z.point_m[1]);
    z.diameter_m = step_up_bed_size(2.0 * (std::max(r0, r1) + z.capsule_radius_m));
    const double dmax = s.grains.diameters_m.empty() ? dmean : s.grains.max_diameter_m();
    z.height_m = step_up_bed_size(std::max(depth + z.floor_margin_m, dp + 2.0 * dmax));
    return z;
}

ContainerFit container_fit(const Scene& s)
{
    ContainerFit f;
    const BedSizing b = estimate_bed_size(s);
    const auto reach_from = [&](std::array<double, 2> p) {
        return std::max(std::hypot(p[0], p[1]), std::hypot(p[0] + b.travel_m, p[1])) + b.crater_capsule_radius_m;
    };
    f.wall_radius_m = 0.5 * s.bed.diameter_m;
    f.reach_m = reach_from(s.impact.point_m);
    f.centred_point_m = {-0.5 * b.travel_m, 0.0};
    f.centred_reach_m = reach_from(f.centred_point_m);
    f.diameter_m = step_up_bed_size(2.0 * f.reach_m);
    // An auto container is this size (rounded up); a fixed one may be short of it.
    f.fits = f.reach_m <= f.wall_radius_m + 1e-9;
    return f;
}

std::string container_fit_warning(const Scene& s, const std::string& scene_name)
{
    const ContainerFit f = container_fit(s);
    if (f.fits) return {};
    std::string w = scene_name + ": bed.diameter_m = " + format_number(s.bed.diameter_m) +
                    ": the impact's estimated crater (with bed.wall_margin_diameters) reaches " +
                    format_sig(f.reach_m, 3) + " m from the bed's axis, past its wall at " +
                    format_sig(f.wall_radius_m, 3) + " m, so the wall would shape the crater: ";
    if (f.centred_reach_m <= f.wall_radius_m + 1e-9)
        w += "set impact.point_m = [" + format_sig(f.centred_point_m[0], 3) +
             ", 0.0] (the estimate centred; low-angle impacts often run further still) or bed.diameter_m >= " +
             format_number(f.diameter_m);
    else
        w += "use bed.diameter_m >= " + format_number(f.diameter_m) + " (or " +
             format_number(step_up_bed_size(2.0 * f.centred_reach_m)) + " with impact.point_m = [" +
             format_sig(f.centred_point_m[0], 3) + ", 0.0], the estimate centred)";
    return w;
}

namespace {

/// Whether the bed reaches beyond `z` by more than the wall band, sideways and downwards.
void set_hold_flags(const Scene& s, LiveRegion& z)
{
    const double band = kWallBandDiameters * s.grains.mean_diameter_m();
    const double reach = std::hypot(z.center_m[0], z.center_m[1]) + 0.5 * s.bed.diameter_m;
    z.radial = reach > 0.5 * z.diameter_m + band;
    z.floor = s.bed.height_m > z.height_m + band;
}

}  // namespace

LiveRegion live_region(const Scene& s)
{
    LiveRegion z;
    // Sized as for an impact at the origin (the capsule centred): a scene's own point off centre
    // moves the region, it does not widen it (the auto container there would reach the origin).
    Scene centred = s;
    centred.impact.point_m = {0.0, 0.0};
    const BedSizing b = estimate_bed_size(centred);
    // The capsule from the scene's impact point to the end of the travel, as the auto container
    // holds it around the centred point: the same circle and depth, moved to where the impact is.
    z.center_m = {s.impact.point_m[0] + 0.5 * b.travel_m, s.impact.point_m[1]};
    z.diameter_m = b.diameter_m;
    z.height_m = b.height_m;
    set_hold_flags(s, z);
    return z;
}

LiveRegion grown_live_region(const Scene& s, const LiveRegion& region, std::array<double, 2> point_m, double radius_m,
                             double depth_m)
{
    LiveRegion z = region;
    const double cx = region.center_m[0], cz = region.center_m[1], big_r = 0.5 * region.diameter_m;
    const double dx = point_m[0] - cx, dz = point_m[1] - cz, dist = std::hypot(dx, dz);
    if (dist + radius_m > big_r) {
        if (dist + big_r <= radius_m) {  // the disk holds the old circle
            z.center_m = point_m;
            z.diameter_m = 2.0 * radius_m;
        } else {  // the circle tangent to both from outside, its centre on the line between them
            const double r_new = 0.5 * (dist + big_r + radius_m);
            z.center_m = {cx + (r_new - big_r) * dx / dist, cz + (r_new - big_r) * dz / dist};
            z.diameter_m = 2.0 * r_new;
        }
    }
    z.height_m = std::max(region.height_m, depth_m);
    set_hold_flags(s, z);
    return z;
}

bool holds_far_bed(const Scene& s, const LiveRegion& z) { return s.run.hold_far_bed && s.run.sleeping && z.holds(); }

bool holds_far_bed(const Scene& s) { return holds_far_bed(s, live_region(s)); }

bool far_bed_hold_needs_sleeping(const Scene& s)
{
    return s.run.hold_far_bed && !s.run.sleeping && live_region(s).holds();
}

double live_grain_estimate(const Scene& s)
{
    const double all = derive(s).expected_grain_count;
    const LiveRegion z = live_region(s);
    if (!holds_far_bed(s, z)) return all;
    // The live share of the bed's volume: the part of the live circle inside the container (a
    // lens where it reaches past the wall), times the live share of the depth.
    double a = 1.0;
    if (z.radial) {
        const double r1 = 0.5 * z.diameter_m, r2 = 0.5 * s.bed.diameter_m;
        const double d = std::hypot(z.center_m[0], z.center_m[1]);
        double lens = 0.0;
        if (d <= std::abs(r1 - r2)) lens = std::numbers::pi * std::min(r1, r2) * std::min(r1, r2);
        else if (d < r1 + r2)
            lens = r1 * r1 * std::acos(std::clamp((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1), -1.0, 1.0)) +
                   r2 * r2 * std::acos(std::clamp((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2), -1.0, 1.0)) -
                   0.5 * std::sqrt(std::max(0.0, (r1 + r2 - d) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)));
        a = std::min(1.0, lens / (std::numbers::pi * r2 * r2));
    }
    const double h = std::min(1.0, z.floor ? z.height_m / s.bed.height_m : 1.0);
    return all * a * h;
}

// ---------------------------------------------------------------------------------------------
// Ranges

namespace {

struct Range {
    double lo = -HUGE_VAL, hi = HUGE_VAL;
    bool lo_open = true, hi_open = true;
    const char* unit = "";

    bool contains(double v) const
    {
        if (!std::isfinite(v)) return false;
        if (lo_open ? !(v > lo) : !(v >= lo)) return false;
        if (hi_open ? !(v < hi) : !(v <= hi)) return false;
        return true;
    }
    std::string describe() const
    {
        std::string s;
        s += lo_open ? "(" : "[";
        s += std::isinf(lo) ? "-inf" : format_number(lo);
        s += ", ";
        s += std::isinf(hi) ? "inf" : format_number(hi);
        s += hi_open ? ")" : "]";
        if (*unit) s += std::string(" ") + unit;
        return s;
    }
};

Range positive(const char* unit) { return Range{0.0, HUGE_VAL, true, true, unit}; }
Range non_negative(const char* unit) { return Range{0.0, HUGE_VAL, false, true, unit}; }
Range any_finite(const char* unit) { return Range{-HUGE_VAL, HUGE_VAL, true, true, unit}; }

// Plausible ranges of physical keys: generous bounds past which a value is a typo or a unit
// slip, not an experiment (README, "Scene files"). A speed of 1e308 m/s or a rolling friction of
// 1e308 is refused here, with its line, instead of running to a meaningless or unstable result.
Range up_to(double hi, const char* unit) { return Range{0.0, hi, true, false, unit}; }
Range zero_to(double hi, const char* unit) { return Range{0.0, hi, false, false, unit}; }
const Range kFriction = zero_to(10.0, "");  // Coulomb coefficients are O(0.1-1)
const Range kRollingFriction = zero_to(1.0, "");  // O(0.01-0.5)
const Range kGravity = up_to(1000.0, "m/s^2");  // up to ~100 g (centrifuges)
const Range kDensity = up_to(30000.0, "kg/m^3");  // osmium: 22 590
const Range kGrainDiameter = up_to(0.1, "m");
const Range kProjectileDiameter = up_to(10.0, "m");
const Range kImpactSpeed = up_to(1000.0, "m/s");
const Range kFallHeight = up_to(50000.0, "m");  // sqrt(2 g h) <= 1000 m/s
const Range kSpinRate{-1e5, 1e5, false, false, "rad/s"};
const Range kSpinNu{-100.0, 100.0, false, false, ""};
const Range kRestitution{kMinRestitution, 1.0, true, false, ""};
const Range kPoisson{0.0, kMaxPoissonRatio, false, true, ""};
const Range kYoungs{kMinYoungsModulusPa, HUGE_VAL, false, true, "Pa"};
const Range kPacking{0.50, 0.66, true, true, ""};
const Range kAlpha{0.0, 90.0, true, false, "degrees"};
const Range kRepose{0.0, 90.0, true, true, "degrees"};

std::size_t edit_distance(std::string_view a, std::string_view b)
{
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j)
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

std::string closest(std::string_view word, const std::set<std::string>& candidates)
{
    // A key missing its unit suffix ("density" for "density_kg_m3") is the commonest slip.
    for (const auto& c : candidates)
        if (c.size() > word.size() && c.compare(0, word.size(), word) == 0 && c[word.size()] == '_') return c;
    std::string best;
    std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
    for (const auto& c : candidates) {
        const std::size_t d = edit_distance(word, c);
        if (d < best_d) best_d = d, best = c;
    }
    return best;
}

std::string node_text(const toml::node& n)
{
    if (auto s = n.value<std::string>()) return "\"" + *s + "\"";
    if (n.is_integer()) return std::to_string(*n.value<std::int64_t>());
    if (n.is_floating_point()) {
        std::string t = format_number(*n.value<double>());
        if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // as TOML writes a float
        return t;
    }
    if (n.is_boolean()) return *n.value<bool>() ? "true" : "false";
    if (n.is_array()) return "[...]";
    if (n.is_table()) return "{...}";
    return "(a date or time)";
}

// ---------------------------------------------------------------------------------------------
// Reading: loads the merged table into a Scene, collecting every diagnostic.

class Reader {
public:
    /// `texts`: each file's text by name, so that values are quoted in messages as written.
    Reader(const toml::table& root, std::vector<Diagnostic>& errors, std::vector<std::string> files,
           const std::map<std::string, std::string>& texts)
        : root_(root), errors_(errors), files_(std::move(files)), texts_(texts)
    {
    }

    /// A value as its file spells it (`2.6e6`, `0.551`), else as node_text() prints it.
    std::string written(const toml::node& n) const
    {
        const toml::source_region& src = n.source();
        if ((n.is_floating_point() || n.is_integer()) && src.path && src.begin.line == src.end.line &&
            src.end.column > src.begin.column) {
            const auto it = texts_.find(*src.path);
            if (it != texts_.end()) {
                const std::string& text = it->second;
                std::size_t pos = 0;  // the start of line src.begin.line (1-based)
                for (toml::source_index l = 1; l < src.begin.line && pos != std::string::npos; ++l) {
                    pos = text.find('\n', pos);
                    if (pos != std::string::npos) ++pos;
                }
                if (pos != std::string::npos) {
                    const std::size_t end = text.find('\n', pos);
                    const std::string line = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
                    const std::size_t b = src.begin.column - 1, e = src.end.column - 1;
                    if (e <= line.size()) {
                        std::string t = line.substr(b, e - b);
                        while (!t.empty() && (t.back() == ' ' || t.back() == '\t' || t.back() == '\r')) t.pop_back();
                        if (!t.empty() && t.find_first_of("#=\"") == std::string::npos) return t;
                    }
                }
            }
        }
        return node_text(n);
    }
    /// The value `v` of node `n` for a message: as written when `n` is a number in a file, else
    /// printed (a value resolved from "auto", or given by no file).
    std::string value_text(const toml::node* n, double v) const
    {
        return n && (n->is_floating_point() || n->is_integer()) ? written(*n) : format_number(v);
    }

    // Location and resolution level (index in the include chain) of a node.
    Diagnostic at(const toml::node* n, const std::string& key, const std::string& message) const
    {
        Diagnostic d;
        d.key = key;
        d.message = message;
        if (n && n->source().path) {
            d.file = *n->source().path;
            d.line = static_cast<int>(n->source().begin.line);
        }
        return d;
    }
    int level(const toml::node* n) const
    {
        if (!n || !n->source().path) return -1;
        const auto it = std::find(files_.begin(), files_.end(), *n->source().path);
        return static_cast<int>(it - files_.begin());
    }
    void error(const toml::node* n, const std::string& key, const std::string& message)
    {
        errors_.push_back(at(n, key, message));
    }

    const toml::node* find(const std::string& section, const std::string& key)
    {
        known_[section].insert(key);
        const toml::node* t = section.empty() ? &root_ : root_.at_path(section).node();
        if (!t || !t->is_table()) return nullptr;
        return t->as_table()->get(key);
    }
    static std::string path(const std::string& section, const std::string& key)
    {
        return section.empty() ? key : section + "." + key;
    }

    const toml::node* require(const std::string& section, const std::string& key)
    {
        const toml::node* n = find(section, key);
        if (!n) {
            Diagnostic d;
            d.file = files_.empty() ? "" : files_.back();
            d.key = path(section, key);
            d.message = "missing (no default either)";
            errors_.push_back(d);
        }
        return n;
    }

    bool number_from(const toml::node* n, const std::string& key, double& out, const Range& r)
    {
        if (!(n->is_floating_point() || n->is_integer())) {
            error(n, key + " = " + written(*n),
                  std::string("wrong type: expected a number") + (*r.unit ? std::string(" in ") + r.unit : ""));
            return false;
        }
        const double v = *n->value<double>();
        if (!r.contains(v)) {
            error(n, key + " = " + written(*n), "out of range: allowed " + r.describe());
            return false;
        }
        out = v;
        return true;
    }

    void number(const std::string& section, const std::string& key, double& out, const Range& r)
    {
        if (const toml::node* n = require(section, key)) number_from(n, path(section, key), out, r);
    }

    /// A number, or the string "auto" (sets `is_auto`; `out` is left for the caller to fill).
    void number_or_auto(const std::string& section, const std::string& key, double& out, bool& is_auto, const Range& r)
    {
        is_auto = false;
        const toml::node* n = require(section, key);
        if (!n) return;
        if (n->is_string()) {
            if (*n->value<std::string>() == "auto") is_auto = true;
            else
                error(n, path(section, key) + " = " + written(*n),
                      std::string("expected a number in ") + r.unit + " or \"auto\"");
            return;
        }
        number_from(n, path(section, key), out, r);
    }

    void optional_number(const std::string& section, const std::string& key, std::optional<double>& out, const Range& r)
    {
        out.reset();
        if (const toml::node* n = find(section, key)) {
            double v = 0.0;
            if (number_from(n, path(section, key), v, r)) out = v;
        }
    }

    template <class Int>
    void integer(const std::string& section, const std::string& key, Int& out, std::int64_t lo, std::int64_t hi)
    {
        const toml::node* n = require(section, key);
        if (!n) return;
        const std::string k = path(section, key);
        if (!n->is_integer()) {
            error(n, k + " = " + written(*n), "wrong type: expected an integer");
            return;
        }
        const std::int64_t v = *n->value<std::int64_t>();
        if (v < lo || v > hi) {
            error(n, k + " = " + written(*n),
                  "out of range: allowed [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
            return;
        }
        out = static_cast<Int>(v);
    }

    void string(const std::string& section, const std::string& key, std::string& out)
    {
        const toml::node* n = require(section, key);
        if (!n) return;
        if (!n->is_string()) {
            error(n, path(section, key) + " = " + written(*n), "wrong type: expected a string");
            return;
        }
        out = *n->value<std::string>();
    }

    template <class E>
    void enumeration(const std::string& section, const std::string& key, E& out,
                     const std::vector<std::pair<std::string, E>>& names)
    {
        std::string s;
        const toml::node* n = find(section, key);
        string(section, key, s);
        if (!n || !n->is_string()) return;
        std::string allowed;
        for (const auto& [name, value] : names) {
            if (name == s) {
                out = value;
                return;
            }
            allowed += (allowed.empty() ? "\"" : ", \"") + name + "\"";
        }
        error(n, path(section, key) + " = \"" + s + "\"", "unknown value: allowed " + allowed);
    }

    void number_array(const std::string& section, const std::string& key, std::vector<double>& out, const Range& r,
                      std::size_t fixed_size = 0)
    {
        const toml::node* n = require(section, key);
        if (!n) return;
        const std::string k = path(section, key);
        const toml::array* a = n->as_array();
        if (!a) {
            error(n, k + " = " + written(*n), "wrong type: expected an array of numbers");
            return;
        }
        if (fixed_size && a->size() != fixed_size) {
            error(n, k, "expected " + std::to_string(fixed_size) + " numbers, got " + std::to_string(a->size()));
            return;
        }
        if (a->empty()) {
            error(n, k, "expected at least one number");
            return;
        }
        std::vector<double> values;
        bool ok = true;
        for (std::size_t i = 0; i < a->size(); ++i) {
            double v = 0.0;
            ok = number_from(a->get(i), k + "[" + std::to_string(i) + "]", v, r) && ok;
            values.push_back(v);
        }
        if (ok) out = std::move(values);
    }

    void boolean_flag(const std::string& section, const std::string& key, bool& out)
    {
        const toml::node* n = require(section, key);
        if (!n) return;
        if (!n->is_boolean()) {
            error(n, path(section, key) + " = " + written(*n), "wrong type: expected true or false");
            return;
        }
        out = *n->value<bool>();
    }

    void mark_known(const std::string& section, const std::string& key) { known_[section].insert(key); }
    void mark_open(const std::string& section) { open_.insert(section); }

    // Every key present in the merged table that no field asked for.
    void report_unknown() { walk_unknown(root_, ""); }

private:
    void walk_unknown(const toml::table& t, const std::string& section)
    {
        for (const auto& [k, node] : t) {
            const std::string key(k.str());
            const std::string full = path(section, key);
            const bool is_known = known_[section].count(key) > 0 || open_.count(section) > 0;
            if (!is_known) {
                std::string msg = "unknown key";
                const std::string guess = closest(key, known_[section]);
                if (!guess.empty()) msg += " (did you mean '" + guess + "'?)";
                else if (!known_[section].empty()) {
                    msg += "; known here:";
                    for (const auto& c : known_[section]) msg += " " + c;
                }
                error(&node, full, msg);
                continue;
            }
            if (const toml::table* sub = node.as_table()) walk_unknown(*sub, full);
        }
    }

    const toml::table& root_;
    std::vector<Diagnostic>& errors_;
    std::vector<std::string> files_;
    const std::map<std::string, std::string>& texts_;
    std::map<std::string, std::set<std::string>> known_;
    std::set<std::string> open_;  // sections whose keys are names (materials)
};

void read_contact(Reader& r, const std::string& role, ContactCoefficients& c)
{
    const std::string sec = "contact." + role;
    r.mark_known("contact", role);
    r.number(sec, "restitution", c.restitution, kRestitution);
    r.number(sec, "friction", c.friction, kFriction);
    r.number(sec, "rolling_friction", c.rolling_friction, kRollingFriction);
}

// Cross-field checks; only run on fields that read cleanly.
void check_scene(Reader& r, const toml::table& root, Scene& s, std::vector<Diagnostic>& errors)
{
    const auto node = [&](const std::string& p) { return root.at_path(p).node(); };
    const std::size_t before = errors.size();

    for (const auto& [role, name] : {std::pair<std::string, std::string>{"grains.material", s.grains.material},
                                     {"projectile.material", s.projectile.material},
                                     {"bed.wall_material", s.bed.wall_material}}) {
        if (name.empty() || s.materials.count(name)) continue;
        std::set<std::string> names;
        for (const auto& [n, m] : s.materials) names.insert(n);
        std::string msg = "no material named \"" + name + "\" in [materials]";
        const std::string guess = closest(name, names);
        if (!guess.empty()) msg += " (did you mean '" + guess + "'?)";
        r.error(node(role), role + " = \"" + name + "\"", msg);
    }

    if (s.grains.diameters_m.size() != s.grains.number_weights.size() && !s.grains.number_weights.empty())
        r.error(node("grains.number_weights"), "grains.number_weights",
                "has " + std::to_string(s.grains.number_weights.size()) + " entries for " +
                    std::to_string(s.grains.diameters_m.size()) + " diameters: give one weight per diameter");
    else if (!s.grains.number_weights.empty()) {
        double sum = 0.0;
        for (double w : s.grains.number_weights) sum += w;
        if (!(sum > 0.0))
            r.error(node("grains.number_weights"), "grains.number_weights",
                    "weights sum to 0: at least one must be positive");
    }

    // The sub-models' own coefficients: given exactly when the chosen entry reads them.
    const toml::node* vchar = node("contact.characteristic_velocity_m_s");
    if (s.normal_model == NormalModel::Hooke && !vchar)
        r.error(node("contact.normal_model"), "contact.characteristic_velocity_m_s",
                "missing: normal_model = \"hooke\" needs it (the speed its stiffness is set for, in (0, 1000] m/s; "
                "usually the impact speed)");
    else if (s.normal_model != NormalModel::Hooke && vchar)
        r.error(vchar, "contact.characteristic_velocity_m_s",
                "only read by normal_model = \"hooke\": remove it, or set contact.normal_model = \"hooke\"");

    // Speed or fall height: exactly one, the most specific file winning when they come from two files.
    const toml::node* sp = node("impact.speed_m_s");
    const toml::node* fh = node("impact.fall_height_m");
    if (sp && fh) {
        if (r.level(sp) == r.level(fh))
            r.error(fh, "impact.fall_height_m", "given together with impact.speed_m_s: give one of the two");
        else if (r.level(fh) > r.level(sp)) s.impact.speed_m_s.reset();
        else s.impact.fall_height_m.reset();
    } else if (!sp && !fh) {
        r.error(nullptr, "impact.speed_m_s", "missing: give impact.speed_m_s or impact.fall_height_m");
    }

    const SpinSpec& spin = s.impact.spin;
    const toml::node* rate = node("impact.spin.rate_rad_s");
    const toml::node* nu = node("impact.spin.nu");
    if (spin.axis == SpinAxis::Vector) {
        if (rate)
            r.error(rate, "impact.spin.rate_rad_s",
                    "needs a named axis: set impact.spin.axis to \"transverse\", \"vertical\" or \"impact_direction\"");
        if (nu)
            r.error(nu, "impact.spin.nu",
                    "needs a named axis: set impact.spin.axis to \"transverse\", \"vertical\" or \"impact_direction\"");
    } else {
        if (rate && nu) {
            if (r.level(rate) == r.level(nu))
                r.error(nu, "impact.spin.nu", "given together with impact.spin.rate_rad_s: give one of the two");
            else if (r.level(nu) > r.level(rate)) s.impact.spin.rate_rad_s.reset();
            else s.impact.spin.nu.reset();
        } else if (!rate && !nu) {
            r.error(node("impact.spin.axis"), "impact.spin.axis = \"" + std::string(to_string(spin.axis)) + "\"",
                    "needs impact.spin.rate_rad_s or impact.spin.nu");
        }
        const Vec3& v = spin.vector_rad_s;
        if (v[0] != 0.0 || v[1] != 0.0 || v[2] != 0.0)
            r.error(node("impact.spin.vector_rad_s"), "impact.spin.vector_rad_s",
                    "non-zero together with a named axis: set one or the other");
    }

    // "auto" sizes (needs valid materials, grains and speed: sized only when all of those are).
    if ((s.bed.diameter_auto || s.bed.height_auto) && errors.size() == before && s.projectile.diameter_m > 0 &&
        !s.grains.diameters_m.empty() && s.bed.repose_angle_deg > 0) {
        const BedSizing z = estimate_bed_size(s);
        if (s.bed.diameter_auto) {
            s.bed.diameter_m = z.diameter_m;
            s.impact.point_m = z.point_m;
        }
        if (s.bed.height_auto) s.bed.height_m = z.height_m;
    }

    const double dp = s.projectile.diameter_m;
    if (dp > 0) {
        if (s.bed.diameter_m > 0 && s.bed.diameter_m <= dp)
            r.error(
                node("bed.diameter_m"), "bed.diameter_m = " + r.value_text(node("bed.diameter_m"), s.bed.diameter_m),
                "bed smaller than the projectile: allowed (" + format_number(dp) + ", inf) m (projectile.diameter_m)");
        if (s.bed.height_m > 0 && s.bed.height_m <= dp)
            r.error(node("bed.height_m"), "bed.height_m = " + r.value_text(node("bed.height_m"), s.bed.height_m),
                    "bed shallower than the projectile: allowed (" + format_number(dp) +
                        ", inf) m (projectile.diameter_m)");
    }
    if (!s.grains.diameters_m.empty() && s.bed.diameter_m > 0 && s.bed.diameter_m <= 4.0 * s.grains.max_diameter_m())
        r.error(node("bed.diameter_m"), "bed.diameter_m = " + r.value_text(node("bed.diameter_m"), s.bed.diameter_m),
                "bed narrower than 4 grains: allowed (" + format_number(4.0 * s.grains.max_diameter_m()) + ", inf) m");

    if (errors.size() != before) return;

    // The time step against the Rayleigh time (needs valid materials and sizes).
    const double tr = std::min(rayleigh_time(s.grain_material(), 0.5 * s.grains.min_diameter_m()),
                               rayleigh_time(s.projectile_material(), 0.5 * dp));
    if (s.run.dt_s > kMaxDtOverRayleigh * tr) {
        r.error(node("run.dt_s"), "run.dt_s = " + r.value_text(node("run.dt_s"), s.run.dt_s),
                "above " + format_number(100 * kMaxDtOverRayleigh) + " % of the Rayleigh time " + format_number(tr) +
                    " s of the softest contact: allowed (0, " + format_number(kMaxDtOverRayleigh * tr) + "] s");
    }
}

Scene read_scene(const toml::table& root, const std::vector<std::string>& files,
                 const std::map<std::string, std::string>& texts)
{
    std::vector<Diagnostic> errors;
    Reader r(root, errors, files, texts);
    Scene s;
    s.sources = files;

    r.mark_known("", "include");
    r.number("", "gravity_m_s2", s.gravity_m_s2, kGravity);

    // Materials: any names, three properties each.
    r.mark_known("", "materials");
    r.mark_open("materials");
    if (const toml::node* mats = root.get("materials")) {
        if (const toml::table* t = mats->as_table()) {
            for (const auto& [k, node] : *t) {
                const std::string name(k.str());
                const std::string sec = "materials." + name;
                if (!node.is_table()) {
                    r.error(&node, sec, "wrong type: expected a table [materials." + name + "]");
                    continue;
                }
                Material m;
                m.name = name;
                r.number(sec, "youngs_modulus_pa", m.youngs_modulus_pa, kYoungs);
                r.number(sec, "poisson_ratio", m.poisson_ratio, kPoisson);
                r.number(sec, "density_kg_m3", m.density_kg_m3, kDensity);
                s.materials[name] = m;
            }
        } else {
            r.error(mats, "materials", "wrong type: expected tables [materials.NAME]");
        }
    }

    r.mark_known("", "contact");
    r.enumeration("contact", "normal_model", s.normal_model, sub_model_names<NormalModel>());
    r.enumeration("contact", "rolling_model", s.rolling_model, sub_model_names<RollingModel>());
    r.optional_number("contact", "characteristic_velocity_m_s", s.characteristic_velocity_m_s, kImpactSpeed);
    read_contact(r, "grain_grain", s.grain_grain);
    read_contact(r, "grain_projectile", s.grain_projectile);
    read_contact(r, "grain_wall", s.grain_wall);
    read_contact(r, "projectile_wall", s.projectile_wall);

    r.mark_known("", "grains");
    r.string("grains", "material", s.grains.material);
    r.number_array("grains", "diameters_m", s.grains.diameters_m, kGrainDiameter);
    r.number_array("grains", "number_weights", s.grains.number_weights, non_negative(""));

    r.mark_known("", "projectile");
    r.string("projectile", "material", s.projectile.material);
    r.number("projectile", "diameter_m", s.projectile.diameter_m, kProjectileDiameter);

    r.mark_known("", "bed");
    r.number_or_auto("bed", "diameter_m", s.bed.diameter_m, s.bed.diameter_auto, positive("m"));
    r.number_or_auto("bed", "height_m", s.bed.height_m, s.bed.height_auto, positive("m"));
    r.number("bed", "packing_fraction", s.bed.packing_fraction, kPacking);
    r.string("bed", "wall_material", s.bed.wall_material);
    r.optional_number("bed", "settling_friction", s.bed.settling_friction, non_negative(""));
    r.number("bed", "settle_kinetic_energy_j", s.bed.settle_kinetic_energy_j, positive("J"));
    r.number("bed", "relax_time_s", s.bed.relax_time_s, non_negative("s"));
    r.number("bed", "repose_angle_deg", s.bed.repose_angle_deg, kRepose);
    r.enumeration("bed", "method", s.bed.method, kBedMethodNames);
    r.number("bed", "tile_width_m", s.bed.tile_width_m, positive("m"));
    r.enumeration("bed", "tiled_relax", s.bed.tiled_relax, kTiledRelaxNames);
    r.number("bed", "wall_margin_diameters", s.bed.wall_margin_diameters,
             Range{0.0, 1000.0, false, false, "grain diameters"});
    r.number("bed", "floor_margin_diameters", s.bed.floor_margin_diameters,
             Range{0.0, 1000.0, false, false, "grain diameters"});
    r.number("bed", "wall_distance_projectile_diameters", s.bed.wall_distance_projectile_diameters,
             Range{0.0, 100.0, false, false, "projectile diameters"});

    r.mark_known("", "impact");
    r.number("impact", "alpha_deg", s.impact.alpha_deg, kAlpha);
    r.optional_number("impact", "speed_m_s", s.impact.speed_m_s, kImpactSpeed);
    r.optional_number("impact", "fall_height_m", s.impact.fall_height_m, kFallHeight);
    {
        std::vector<double> p;
        r.number_array("impact", "point_m", p, any_finite("m"), 2);
        if (p.size() == 2) s.impact.point_m = {p[0], p[1]};
    }
    r.mark_known("impact", "spin");
    r.enumeration("impact.spin", "axis", s.impact.spin.axis, kSpinNames);
    {
        std::vector<double> w;
        r.number_array("impact.spin", "vector_rad_s", w, kSpinRate, 3);
        if (w.size() == 3) s.impact.spin.vector_rad_s = {w[0], w[1], w[2]};
    }
    r.optional_number("impact.spin", "rate_rad_s", s.impact.spin.rate_rad_s, kSpinRate);
    r.optional_number("impact.spin", "nu", s.impact.spin.nu, kSpinNu);

    r.mark_known("", "run");
    r.number("run", "dt_s", s.run.dt_s, positive("s"));
    r.number("run", "end_time_s", s.run.end_time_s, positive("s"));
    r.number("run", "rest_speed_m_s", s.run.rest_speed_m_s, positive("m/s"));
    r.number("run", "rest_grain_speed_m_s", s.run.rest_grain_speed_m_s, positive("m/s"));
    r.number("run", "rest_hold_s", s.run.rest_hold_s, non_negative("s"));
    r.number("run", "rest_region_factor", s.run.rest_region_factor, Range{0.0, 100.0, true, false, ""});
    r.integer("run", "threads", s.run.threads, 0, 1024);
    r.integer("run", "seed", s.run.seed, 0, std::numeric_limits<std::int64_t>::max());
    r.integer("run", "trajectory_every_steps", s.run.trajectory_every_steps, 1, 1000000000);
    r.number("run", "checkpoint_interval_s", s.run.checkpoint_interval_s, non_negative("s"));
    r.boolean_flag("run", "sleeping", s.run.sleeping);
    r.number("run", "sleep_speed_factor", s.run.sleep_speed_factor, Range{0.0, 1.0, true, false, ""});
    r.number("run", "sleep_hold_s", s.run.sleep_hold_s, Range{0.0, 1.0, false, false, "s"});
    r.number("run", "sleep_drift_diameters", s.run.sleep_drift_diameters, Range{0.0, 1.0, false, false, ""});
    r.number("run", "wake_speed_factor", s.run.wake_speed_factor, Range{1.0, 100.0, false, false, ""});
    r.number("run", "wake_force_factor", s.run.wake_force_factor, Range{0.0, 1000.0, true, false, ""});
    r.number("run", "wake_shell_diameters", s.run.wake_shell_diameters, Range{0.0, 2.0, false, false, ""});
    r.boolean_flag("run", "hold_far_bed", s.run.hold_far_bed);
    r.boolean_flag("run", "grow_live_region", s.run.grow_live_region);
    r.number("run", "max_overlap_fraction", s.run.max_overlap_fraction, Range{0.0, 1.0, false, false, ""});

    r.mark_known("", "output");
    r.string("output", "path", s.output.path);
    if (s.output.path.empty())
        r.error(root.at_path("output.path").node(), "output.path = \"\"", "empty: give a file name");
    r.number("output", "snapshot_interval_s", s.output.snapshot_interval_s, non_negative("s"));
    r.number("output", "map_cell_diameters", s.output.map_cell_diameters,
             Range{kMinMapCellDiameters, kMaxMapCellDiameters, false, false, "grain diameters"});

    r.report_unknown();
    if (errors.empty()) check_scene(r, root, s, errors);
    if (!errors.empty()) {
        // In file order (defaults first, the scene last), then by line.
        const auto rank = [&](const Diagnostic& d) {
            const auto it = std::find(files.begin(), files.end(), d.file);
            return std::pair<long, int>(it - files.begin(), d.line);
        };
        std::stable_sort(errors.begin(), errors.end(),
                         [&](const Diagnostic& a, const Diagnostic& b) { return rank(a) < rank(b); });
        throw InputError(std::move(errors));
    }
    return s;
}

// ---------------------------------------------------------------------------------------------
// Loading and include resolution

constexpr const char* kDefaultsPath = "defaults/paper.toml";
constexpr const char* kDefaultScenePath = "scenes/default.toml";

void merge_into(toml::table& dst, toml::table&& src)
{
    for (auto&& [k, node] : src) {
        toml::node* existing = dst.get(k);
        if (existing && existing->is_table() && node.is_table()) {
            merge_into(*existing->as_table(), std::move(*node.as_table()));
        } else {
            dst.insert_or_assign(k, std::move(node));
        }
    }
}

toml::table parse_text(const std::string& text, const std::string& name)
{
    try {
        return toml::parse(text, std::string_view(name));
    } catch (const toml::parse_error& e) {
        Diagnostic d;
        d.file = name;
        d.line = static_cast<int>(e.source().begin.line);
        d.message = "TOML syntax error: " + std::string(e.description());
        throw InputError(std::vector<Diagnostic>{d});
    }
}

// Regular files only, of bounded size (not a folder, /dev/zero or a FIFO). \throws InputError.
std::string read_file(const std::string& path) { return read_input_file(path, kMaxSceneFileBytes, "scene file"); }

// One source in the resolution chain: its name (for messages) and its text.
struct Source {
    std::string name;
    std::string text;
};

// Finds an included file: relative to the including file's folder, else in the embedded datasets.
Source resolve_include(const std::string& include, const std::string& from, const toml::node* where)
{
    Diagnostic d;
    if (where && where->source().path) {
        d.file = *where->source().path;
        d.line = static_cast<int>(where->source().begin.line);
    }
    d.key = "include = \"" + include + "\"";
    const fs::path candidate =
        !from.empty() && from.front() != '<' ? fs::path(from).parent_path() / include : fs::path(include);
    std::error_code ec;
    if (!include.empty() && fs::symlink_status(candidate, ec).type() != fs::file_type::not_found) {
        // Something is there: it must be a readable scene file (not a folder, a device, a loop).
        try {
            return {candidate.string(), read_file(candidate.string())};
        } catch (const InputError& e) {
            d.message = e.diagnostics().front().message;
            throw InputError(std::vector<Diagnostic>{d});
        }
    }
    if (const EmbeddedFile* e = find_embedded(include))
        return {"<datasets>/" + std::string(e->path), std::string(e->text)};
    d.message = "no such file next to the scene, nor in the embedded datasets (e.g. \"defaults/paper.toml\")";
    throw InputError(std::vector<Diagnostic>{d});
}

// What makes two spellings of one file the same include (`a.toml`, `./a.toml`, a link to it).
std::string include_identity(const std::string& name)
{
    if (name.empty() || name.front() == '<') return name;
    std::error_code ec;
    const fs::path p = fs::weakly_canonical(name, ec);
    return ec ? name : p.string();
}

// Appends `src` and, before it, everything it includes (depth first), to the chain.
void collect(Source src, std::vector<Source>& chain, std::vector<std::string>& stack)
{
    const std::string id = include_identity(src.name);
    if (std::find(stack.begin(), stack.end(), id) != stack.end())
        throw InputError(std::vector<Diagnostic>{Diagnostic{src.name, 0, "include", "includes itself (cycle)"}});
    if (stack.size() >= 64)
        throw InputError(
            std::vector<Diagnostic>{Diagnostic{src.name, 0, "include", "includes nested deeper than 64 files"}});
    stack.push_back(id);
    toml::table t = parse_text(src.text, src.name);
    if (const toml::node* inc = t.get("include")) {
        std::vector<const toml::node*> items;
        if (const toml::array* a = inc->as_array())
            for (const auto& item : *a) items.push_back(&item);
        else items.push_back(inc);
        for (const toml::node* item : items) {
            auto s = item->value<std::string>();
            if (!s) {
                throw InputError(
                    std::vector<Diagnostic>{Diagnostic{src.name, static_cast<int>(item->source().begin.line), "include",
                                                       "wrong type: expected a file name or an array of file names"}});
            }
            collect(resolve_include(*s, src.name, item), chain, stack);
        }
    }
    stack.pop_back();
    chain.push_back(std::move(src));
}

Scene load_chain(Source top)
{
    std::vector<Source> chain;
    std::vector<std::string> stack;
    const EmbeddedFile* defaults = find_embedded(kDefaultsPath);
    if (!defaults) throw IoError("the embedded defaults (datasets/defaults/paper.toml) are missing from this build");
    collect({"<datasets>/" + std::string(kDefaultsPath), std::string(defaults->text)}, chain, stack);
    collect(std::move(top), chain, stack);

    toml::table merged;
    std::vector<std::string> files;
    std::map<std::string, std::string> texts;
    for (auto& src : chain) {
        if (std::find(files.begin(), files.end(), src.name) != files.end()) continue;  // included twice
        toml::table t = parse_text(src.text, src.name);
        t.erase("include");
        merge_into(merged, std::move(t));
        files.push_back(src.name);
        texts[src.name] = src.text;
    }
    return read_scene(merged, files, texts);
}

// ---------------------------------------------------------------------------------------------
// Writing

class Writer {
public:
    void section(const std::string& name)
    {
        if (!out_.empty()) out_ += "\n";
        out_ += "[" + name + "]\n";
    }
    void number(const std::string& key, double v) { out_ += key + " = " + toml_float(v) + "\n"; }
    void integer(const std::string& key, std::int64_t v) { out_ += key + " = " + std::to_string(v) + "\n"; }
    void string(const std::string& key, const std::string& v) { out_ += key + " = " + quote(v) + "\n"; }
    template <class Seq>
    void array(const std::string& key, const Seq& values)
    {
        out_ += key + " = [";
        bool first = true;
        for (double v : values) {
            out_ += (first ? "" : ", ") + toml_float(v);
            first = false;
        }
        out_ += "]\n";
    }
    void raw(const std::string& line) { out_ += line + "\n"; }
    std::string str() const { return out_; }

    static std::string toml_float(double v)
    {
        std::string s = format_number(v);
        if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
        return s;
    }
    static std::string quote(const std::string& v)
    {
        std::string q = "\"";
        for (char c : v) {
            if (c == '"' || c == '\\') q += '\\';
            q += c;
        }
        return q + "\"";
    }

private:
    std::string out_;
};

void write_contact(Writer& w, const std::string& role, const ContactCoefficients& c)
{
    w.section("contact." + role);
    w.number("restitution", c.restitution);
    w.number("friction", c.friction);
    w.number("rolling_friction", c.rolling_friction);
}

void table_to_report(const toml::table& t, Report& r)
{
    for (const auto& [k, node] : t) {
        const std::string key(k.str());
        if (const toml::table* sub = node.as_table()) {
            table_to_report(*sub, r.child(key));
        } else if (const toml::array* a = node.as_array()) {
            std::vector<double> v;
            for (const auto& item : *a) v.push_back(item.value<double>().value_or(0.0));
            r.add(key, v);
        } else if (node.is_integer()) {
            r.add(key, *node.value<std::int64_t>());
        } else if (node.is_floating_point()) {
            r.add(key, *node.value<double>());
        } else if (node.is_boolean()) {
            r.add(key, *node.value<bool>());
        } else if (auto s = node.value<std::string>()) {
            r.add(key, *s);
        }
    }
}

}  // namespace

Report scene_report(const Scene& scene)
{
    Report r;
    table_to_report(toml::parse(to_toml(scene), std::string_view("<resolved>")), r);
    return r;
}

double RunSpec::sleep_speed_m_s(double gravity_m_s2, double mean_diameter_m) const
{
    return sleep_speed_factor * std::sqrt(gravity_m_s2 * mean_diameter_m);
}

Report derived_report(const SceneDerived& d)
{
    Report r;
    r.add("impact_speed_m_s", d.impact_speed_m_s);
    r.add("fall_height_m", d.fall_height_m);
    r.add("froude", d.froude);
    r.add("spin_rad_s", std::vector<double>(d.spin_rad_s.begin(), d.spin_rad_s.end()));
    r.add("spin_nu", d.spin_nu);
    r.add("spin_sense", d.spin_sense);
    r.add("rayleigh_time_grain_s", d.rayleigh_time_grain_s);
    r.add("rayleigh_time_projectile_s", d.rayleigh_time_projectile_s);
    r.add("rayleigh_time_critical_s", d.rayleigh_time_critical_s);
    r.add("dt_over_rayleigh", d.dt_over_rayleigh);
    r.add("hertz_time_grain_grain_s", d.hertz_time_grain_grain_s);
    r.add("hertz_time_grain_projectile_s", d.hertz_time_grain_projectile_s);
    r.add("expected_grain_count", d.expected_grain_count);
    r.add("uehara_crater_diameter_m", d.uehara_crater_diameter_m);
    return r;
}

Scene load_scene(const std::string& path) { return load_chain({path, read_file(path)}); }

Scene load_scene_text(const std::string& text, const std::string& name) { return load_chain({name, text}); }

Scene load_default_scene()
{
    const EmbeddedFile* e = find_embedded(kDefaultScenePath);
    if (!e) throw IoError("the embedded default scene (datasets/scenes/default.toml) is missing from this build");
    return load_chain({"<datasets>/" + std::string(kDefaultScenePath), std::string(e->text)});
}

std::string to_toml(const Scene& s)
{
    Writer w;
    w.raw("# Resolved cratersim scene: every default filled in.");
    w.number("gravity_m_s2", s.gravity_m_s2);
    for (const auto& [name, m] : s.materials) {
        w.section("materials." + name);
        w.number("youngs_modulus_pa", m.youngs_modulus_pa);
        w.number("poisson_ratio", m.poisson_ratio);
        w.number("density_kg_m3", m.density_kg_m3);
    }
    w.section("contact");
    w.string("normal_model", to_string(s.normal_model));
    w.string("rolling_model", to_string(s.rolling_model));
    if (s.characteristic_velocity_m_s) w.number("characteristic_velocity_m_s", *s.characteristic_velocity_m_s);
    write_contact(w, "grain_grain", s.grain_grain);
    write_contact(w, "grain_projectile", s.grain_projectile);
    write_contact(w, "grain_wall", s.grain_wall);
    write_contact(w, "projectile_wall", s.projectile_wall);

    w.section("grains");
    w.string("material", s.grains.material);
    w.array("diameters_m", s.grains.diameters_m);
    w.array("number_weights", s.grains.number_weights);

    w.section("projectile");
    w.string("material", s.projectile.material);
    w.number("diameter_m", s.projectile.diameter_m);

    w.section("bed");
    if (s.bed.diameter_auto) w.string("diameter_m", "auto");
    else w.number("diameter_m", s.bed.diameter_m);
    if (s.bed.height_auto) w.string("height_m", "auto");
    else w.number("height_m", s.bed.height_m);
    w.number("packing_fraction", s.bed.packing_fraction);
    w.string("wall_material", s.bed.wall_material);
    if (s.bed.settling_friction) w.number("settling_friction", *s.bed.settling_friction);
    w.number("settle_kinetic_energy_j", s.bed.settle_kinetic_energy_j);
    w.number("relax_time_s", s.bed.relax_time_s);
    w.number("repose_angle_deg", s.bed.repose_angle_deg);
    w.string("method", to_string(s.bed.method));
    w.number("tile_width_m", s.bed.tile_width_m);
    w.string("tiled_relax", to_string(s.bed.tiled_relax));
    w.number("wall_margin_diameters", s.bed.wall_margin_diameters);
    w.number("floor_margin_diameters", s.bed.floor_margin_diameters);
    w.number("wall_distance_projectile_diameters", s.bed.wall_distance_projectile_diameters);

    w.section("impact");
    w.number("alpha_deg", s.impact.alpha_deg);
    if (s.impact.speed_m_s) w.number("speed_m_s", *s.impact.speed_m_s);
    if (s.impact.fall_height_m) w.number("fall_height_m", *s.impact.fall_height_m);
    w.array("point_m", s.impact.point_m);
    w.section("impact.spin");
    w.string("axis", to_string(s.impact.spin.axis));
    w.array("vector_rad_s", s.impact.spin.vector_rad_s);
    if (s.impact.spin.rate_rad_s) w.number("rate_rad_s", *s.impact.spin.rate_rad_s);
    if (s.impact.spin.nu) w.number("nu", *s.impact.spin.nu);

    w.section("run");
    w.number("dt_s", s.run.dt_s);
    w.number("end_time_s", s.run.end_time_s);
    w.number("rest_speed_m_s", s.run.rest_speed_m_s);
    w.number("rest_grain_speed_m_s", s.run.rest_grain_speed_m_s);
    w.number("rest_hold_s", s.run.rest_hold_s);
    w.number("rest_region_factor", s.run.rest_region_factor);
    w.integer("threads", s.run.threads);
    w.integer("seed", static_cast<std::int64_t>(s.run.seed));
    w.integer("trajectory_every_steps", s.run.trajectory_every_steps);
    w.number("checkpoint_interval_s", s.run.checkpoint_interval_s);
    w.raw(std::string("sleeping = ") + (s.run.sleeping ? "true" : "false"));
    w.number("sleep_speed_factor", s.run.sleep_speed_factor);
    w.number("sleep_hold_s", s.run.sleep_hold_s);
    w.number("sleep_drift_diameters", s.run.sleep_drift_diameters);
    w.number("wake_speed_factor", s.run.wake_speed_factor);
    w.number("wake_force_factor", s.run.wake_force_factor);
    w.number("wake_shell_diameters", s.run.wake_shell_diameters);
    w.raw(std::string("hold_far_bed = ") + (s.run.hold_far_bed ? "true" : "false"));
    w.raw(std::string("grow_live_region = ") + (s.run.grow_live_region ? "true" : "false"));
    w.number("max_overlap_fraction", s.run.max_overlap_fraction);

    w.section("output");
    w.string("path", s.output.path);
    w.number("snapshot_interval_s", s.output.snapshot_interval_s);
    w.number("map_cell_diameters", s.output.map_cell_diameters);
    return w.str();
}

}  // namespace cratersim
