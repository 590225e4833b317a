// SPDX-License-Identifier: MIT
// Bed preparation: exact probe volumes, overlap-free insertion, calibration table, and a tiny bed
// through the whole protocol (size distribution, overlaps, rest, flat surface, containment,
// determinism across thread counts).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/errors.h"
#include "core/scene.h"
#include "sim/bed.h"
#include "sim/bed_prep.h"
#include "sim/packing.h"

namespace cratersim::sim {
namespace {

constexpr double kPi = std::numbers::pi;

double ball(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

TEST(SphereRegionVolume, WholeSphereInsideAndOutside)
{
    const ProbeRegion g{0.01, -0.01, 0.01};
    EXPECT_NEAR(sphere_region_volume({0.002, 0.0, 0.003}, 1e-3, g), ball(1e-3), 1e-15 * ball(1e-3));
    EXPECT_EQ(sphere_region_volume({0.02, 0.0, 0.0}, 1e-3, g), 0.0);
    EXPECT_EQ(sphere_region_volume({0.0, 0.02, 0.0}, 1e-3, g), 0.0);
}

TEST(SphereRegionVolume, PlaneThroughCentreHalvesAndCapsAreExact)
{
    const double r = 1e-3;
    EXPECT_NEAR(sphere_region_volume({0, 0, 0}, r, {0.01, 0.0, 0.01}), 0.5 * ball(r), 1e-14 * ball(r));
    // Cap of height h = r/2: pi h^2 (3r - h) / 3.
    const double h = 0.5 * r;
    EXPECT_NEAR(sphere_region_volume({0, 0, 0}, r, {0.01, 0.5 * r, 0.01}), kPi * h * h * (3 * r - h) / 3.0,
                1e-14 * ball(r));
}

TEST(SphereRegionVolume, CylinderBoundaryAgreesWithPiecesAndLimits)
{
    const double r = 1e-3;
    // Centre on the cylinder's surface of a huge radius: half the ball, to O(r/R).
    EXPECT_NEAR(sphere_region_volume({1.0, 0, 0}, r, {1.0, -1.0, 1.0}) / ball(r), 0.5, 1e-3);
    // Inside + outside parts of a straddling sphere, split by slabs: additive to round-off.
    const Eigen::Vector3d x(0.0095, 0.0003, 0.0012);
    const ProbeRegion whole{0.01, -0.01, 0.01}, top{0.01, -0.01, 0.0001}, bottom{0.01, 0.0001, 0.01};
    const double v = sphere_region_volume(x, r, whole);
    EXPECT_GT(v, 0.0);
    EXPECT_LT(v, ball(r));
    EXPECT_NEAR(sphere_region_volume(x, r, top) + sphere_region_volume(x, r, bottom), v, 1e-9 * ball(r));
    // Against a fine midpoint integration over the sphere's bounding box (independent method).
    const int n = 100;
    const double step = 2.0 * r / n;
    double mc = 0.0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) {
                const Eigen::Vector3d p =
                    x + Eigen::Vector3d(-r + (i + 0.5) * step, -r + (j + 0.5) * step, -r + (k + 0.5) * step);
                if ((p - x).norm() < r && std::hypot(p.x(), p.z()) < whole.radius_m) mc += step * step * step;
            }
    EXPECT_NEAR(v / ball(r), mc / ball(r), 3e-3);
}

/// The part of a ball (centre `c` from the cylinder's axis, radius r) inside a cylinder of radius
/// R, by another route: the textbook lens formula (acos) in long double, on a fixed composite
/// Simpson rule of many panels over the slices' angle, split where the slices change regime.
long double reference_cylinder_part(long double c, long double r, long double R)
{
    const auto lens = [&](long double a) -> long double {
        if (a <= 0) return 0;
        if (c + a <= R) return std::numbers::pi_v<long double> * a * a;
        if (c >= a + R) return 0;
        const long double ca = std::clamp((c * c + a * a - R * R) / (2 * c * a), -1.0L, 1.0L);
        const long double cr = std::clamp((c * c + R * R - a * a) / (2 * c * R), -1.0L, 1.0L);
        const long double k = (-c + a + R) * (c + a - R) * (c - a + R) * (c + a + R);
        return a * a * std::acos(ca) + R * R * std::acos(cr) - 0.5L * std::sqrt(std::max(k, 0.0L));
    };
    const auto f = [&](long double q) { return lens(r * std::cos(q)) * r * std::cos(q); };
    const long double half = std::numbers::pi_v<long double> / 2, t = std::abs(R - c);
    const long double tb = t < r ? std::acos(t / r) : half;
    const std::array<long double, 4> cuts{-half, -tb, tb, half};
    long double v = 0;
    const int n = 20000;
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
        const long double a = cuts[k], b = cuts[k + 1], hq = (b - a) / n;
        if (!(b > a)) continue;
        long double sum = f(a) + f(b);
        for (int i = 1; i < n; ++i) sum += f(a + i * hq) * (i % 2 ? 4 : 2);
        v += sum * hq / 3;
    }
    return v;
}

TEST(SphereRegionVolume, StraddlingAWideCylinderIsExactToRoundOff)
{
    // A paper-bed probe (R = 0.19 m) against grains of 2.5 mm crossing its wall at several depths
    // of the crossing: the lens of a slice with R^2 / a^2 ~ 2e4 used to lose 11 digits to
    // cancellation, and the integration to chase that noise (minutes for a 10^6-grain bed).
    const double R = 0.19, r = 1.25e-3;
    const ProbeRegion g{R, -1.0, 1.0};
    for (const double off : {-0.99, -0.6, -0.2, 0.0, 0.3, 0.7, 0.999}) {
        const double c = R + off * r;
        const double v = sphere_region_volume({c, 0.0, 0.0}, r, g);
        const long double ref = reference_cylinder_part(c, r, R);
        EXPECT_NEAR(v / ball(r), static_cast<double>(ref) / ball(r), 1e-10) << "offset " << off << " r";
    }
    // The same ball placed off the x axis (same distance): the same volume to round-off.
    const double c = R + 0.3 * r;
    EXPECT_NEAR(sphere_region_volume({c * std::cos(0.7), 0.0, c * std::sin(0.7)}, r, g),
                sphere_region_volume({c, 0.0, 0.0}, r, g), 1e-14 * ball(r));
}

TEST(PackingFraction, SimpleCubicLatticeIsPiOverSixTimesFillingNotACentreCount)
{
    const double r = 1e-3, s = 2.5e-3;
    std::vector<Eigen::Vector3d> c;
    for (int i = -12; i <= 12; ++i)
        for (int j = -12; j <= 12; ++j)
            for (int k = -12; k <= 12; ++k) c.push_back(Eigen::Vector3d(i * s, j * s, k * s));
    Eigen::Matrix3Xd x(3, static_cast<Eigen::Index>(c.size()));
    for (std::size_t i = 0; i < c.size(); ++i) x.col(static_cast<Eigen::Index>(i)) = c[i];
    const std::vector<double> radii(c.size(), r);
    // A region cutting through spheres (its planes at a quarter lattice step).
    const ProbeRegion g{0.02, -0.0101, 0.0099};
    EXPECT_NEAR(packing_fraction(x, radii, g), ball(r) / (s * s * s), 2e-3);
    // The profile's slabs tile the same column.
    const auto prof = packing_profile(x, radii, 0.02, -0.0101, 0.0099, s);
    ASSERT_EQ(prof.size(), 8u);
    double mean = 0.0;
    for (const auto& p : prof) mean += p.phi * (p.y_max_m - p.y_min_m);
    EXPECT_NEAR(mean / 0.02, packing_fraction(x, radii, g), 1e-9);
    EXPECT_EQ(packing_fraction(x, radii, {-1.0, 0.0, 1.0}), 0.0);  // empty region
}

InsertionSpec paper_insertion(std::size_t n)
{
    const Scene s = load_default_scene();
    InsertionSpec spec;
    spec.container_radius_m = 0.02;
    spec.floor_y_m = 0.03;
    spec.grain_count = n;
    spec.diameters_m = s.grains.diameters_m;
    spec.number_weights = s.grains.number_weights;
    spec.density_kg_m3 = 2600.0;
    spec.seed = 7;
    return spec;
}

TEST(GridInsertion, NoOverlapInsideTheContainerExactProportions)
{
    const InsertionSpec spec = paper_insertion(20000);
    const std::vector<Sphere> g = grid_insertion(spec);
    ASSERT_EQ(g.size(), spec.grain_count);
    Eigen::Matrix3Xd x(3, static_cast<Eigen::Index>(g.size()));
    std::vector<double> r(g.size());
    for (std::size_t i = 0; i < g.size(); ++i) {
        x.col(static_cast<Eigen::Index>(i)) = g[i].position_m;
        r[i] = g[i].radius_m;
        EXPECT_LE(std::hypot(g[i].position_m.x(), g[i].position_m.z()) + r[i], spec.container_radius_m);
        EXPECT_LE(g[i].position_m.y() + r[i], spec.floor_y_m);
    }
    EXPECT_EQ(max_overlap_over_diameter(x, r), 0.0);
    EXPECT_EQ(size_histogram(r, spec.diameters_m), exact_counts(spec.number_weights, spec.grain_count));
    const auto again = grid_insertion(spec);
    for (std::size_t i = 0; i < g.size(); ++i) ASSERT_EQ(again[i].position_m, g[i].position_m);
}

TEST(GridInsertion, ExactCountsSumAndFollowWeights)
{
    const auto c = exact_counts({1.0, 2.0, 1.0}, 10);
    EXPECT_EQ(c, (std::vector<std::size_t>{3, 5, 2}));  // 2.5, 5, 2.5: the first remainder wins
}

TEST(Calibration, ParsesInterpolatesAndRefusesOutOfRange)
{
    const auto t =
        parse_packing_calibration("# c\nsettling_friction,phi,extra\n0.0,0.64,1\n0.5,0.58,1\n1.0,0.56,1\n", "t.csv");
    EXPECT_NEAR(settling_friction_for(t, 0.61), 0.25, 1e-12);
    EXPECT_NEAR(settling_friction_for(t, 0.57), 0.75, 1e-12);
    EXPECT_EQ(settling_friction_for(t, 0.644), 0.0);  // within the slack: the end row
    EXPECT_EQ(settling_friction_for(t, 0.556), 1.0);
    EXPECT_THROW(settling_friction_for(t, 0.65), InputError);
    EXPECT_THROW(parse_packing_calibration("phi\n0.6\n", "bad.csv"), InputError);
    EXPECT_THROW(parse_packing_calibration("settling_friction,phi\n0,x\n1,0.5\n", "bad.csv"), InputError);
    // The shipped table loads and is monotone.
    const auto shipped = load_packing_calibration();
    EXPECT_NO_THROW(settling_friction_for(shipped, 0.5 * (shipped.phi.front() + shipped.phi.back())));
}

Scene tiny_scene()
{
    return load_scene_text(
        "[bed]\ndiameter_m = 0.016\nheight_m = 0.01\nsettling_friction = 0.5\n[projectile]\ndiameter_m = 0.009\n"
        "[output]\npath = \"x.h5\"\n",
        "tiny.toml");
}

TEST(BedKey, ChangesWithEveryBedParameterNotWithThreads)
{
    const Scene s = tiny_scene();
    const BedProtocol p = resolve_bed_protocol(s, {});
    const std::string k = bed_key_text(s, p);
    Scene t = s;
    t.run.threads = 7;
    EXPECT_EQ(bed_key_text(t, resolve_bed_protocol(t, {})), k);
    const auto differs = [&](auto change) {
        Scene u = s;
        change(u);
        return bed_key_hash(bed_key_text(u, resolve_bed_protocol(u, {}))) != bed_key_hash(k);
    };
    EXPECT_TRUE(differs([](Scene& u) { u.run.seed = 2; }));
    EXPECT_TRUE(differs([](Scene& u) { u.bed.diameter_m = 0.017; }));
    EXPECT_TRUE(differs([](Scene& u) { u.bed.height_m = 0.011; }));
    EXPECT_TRUE(differs([](Scene& u) { u.bed.settling_friction = 0.4; }));
    EXPECT_TRUE(differs([](Scene& u) { u.bed.settle_kinetic_energy_j = 2e-10; }));
    EXPECT_TRUE(differs([](Scene& u) { u.bed.relax_time_s = 0.02; }));
    EXPECT_TRUE(differs([](Scene& u) { u.grains.number_weights[0] += 1.0; }));
    EXPECT_TRUE(differs([](Scene& u) { u.grain_grain.rolling_friction = 0.2; }));
    EXPECT_TRUE(differs([](Scene& u) { u.grain_wall.friction = 0.3; }));
    EXPECT_TRUE(differs([](Scene& u) { u.materials.at(u.grains.material).youngs_modulus_pa = 2e8; }));
    EXPECT_TRUE(differs([](Scene& u) { u.rolling_model = RollingModel::Cdt; }));
}

TEST(BedProtocol, ATiledBedRelaxesWholeUpToItsGrainLimitAndEachChoiceHasItsOwnKey)
{
    // A 200 mm x 60 mm bed (about 120 000 grains) relaxes whole under "auto", the paper's 400 mm x
    // 120 mm one (about 10^6) its band only; "whole" and "band" choose either, each with its key.
    const auto scene = [](double diameter, double height, const char* relax) {
        return load_scene_text("[bed]\ndiameter_m = " + std::to_string(diameter) + "\nheight_m = " +
                                   std::to_string(height) + "\nsettling_friction = 0.5\nmethod = \"tiled\"\n" +
                                   "tiled_relax = \"" + relax + "\"\n[output]\npath = \"x.h5\"\n",
                               "tiled.toml");
    };
    const BedProtocol mid = resolve_bed_protocol(scene(0.2, 0.06, "auto"), {});
    const BedProtocol paper = resolve_bed_protocol(scene(0.4, 0.12, "auto"), {});
    EXPECT_TRUE(mid.relax_interior_wakes);
    EXPECT_EQ(mid.relax_sleep_speed_factor, kWholeSleepSpeedFactor);
    EXPECT_EQ(mid.block_rest_time_s, kWholeBlockRestS);
    EXPECT_FALSE(paper.relax_interior_wakes);
    EXPECT_EQ(paper.block_rest_time_s, 0.0);
    EXPECT_TRUE(resolve_bed_protocol(scene(0.4, 0.12, "whole"), {}).relax_interior_wakes);
    EXPECT_FALSE(resolve_bed_protocol(scene(0.2, 0.06, "band"), {}).relax_interior_wakes);
    const Scene a = scene(0.2, 0.06, "auto"), b = scene(0.2, 0.06, "band"), w = scene(0.2, 0.06, "whole");
    EXPECT_EQ(bed_key_text(a, resolve_bed_protocol(a, {})), bed_key_text(w, resolve_bed_protocol(w, {})));
    EXPECT_NE(bed_key_text(a, resolve_bed_protocol(a, {})), bed_key_text(b, resolve_bed_protocol(b, {})));
    EXPECT_THROW(scene(0.2, 0.06, "all"), InputError);
}

}  // namespace
}  // namespace cratersim::sim
