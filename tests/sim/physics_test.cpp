// SPDX-License-Identifier: MIT
// Long physics checks (ctest label `physics`): dt stability sweep on a packed bed, energy drift of
// an elastic frictionless box, angle of repose of a poured heap. Each states its tolerance first.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/errors.h"
#include "core/scene.h"
#include "sim/bed.h"
#include "sim/solver.h"
#include "sim_test_util.h"

namespace cratersim::sim {
namespace {

using Eigen::Vector3d;

constexpr double kEnergyDriftTol = 1e-3;  // relative, over 1e5 steps
constexpr double kRepose[2] = {25.0, 40.0};  // degrees
constexpr double kStableUpTo = 0.2;  // dt / T_R that must run clean

double seconds_since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The paper's materials and coefficients (default scene), container of `radius` and floor at y = 0.
SolverConfig paper_config(double dt, double radius_m, int threads)
{
    Scene scene = load_default_scene();
    scene.bed.height_m = 0.0;
    scene.bed.diameter_m = radius_m > 0.0 ? 2.0 * radius_m : 1.0;
    scene.run.dt_s = dt;
    scene.run.threads = threads;
    SolverConfig c = scene_solver_config(scene);
    if (!(radius_m > 0.0)) c.walls.pop_back();  // no side wall
    return c;
}

PackingSpec paper_packing(double radius_m, std::size_t n, std::uint64_t seed)
{
    const Scene scene = load_default_scene();
    PackingSpec ps;
    ps.container_radius_m = radius_m;
    ps.floor_y_m = 0.0;
    ps.grain_count = n;
    ps.diameters_m = scene.grains.diameters_m;
    ps.number_weights = scene.grains.number_weights;
    ps.density_kg_m3 = scene.grain_material().density_kg_m3;
    ps.type = kGrainType;
    ps.seed = seed;
    return ps;
}

TEST(Stability, DtSweepIsStableUpToPointTwoRayleighAndEveryFailureIsReported)
{
    const auto t0 = std::chrono::steady_clock::now();
    const double radius = 0.012;
    const double tr = rayleigh_time(load_default_scene().grain_material(), 1.05e-3);
    // Packed bed: settle a lattice at 0.1 T_R.
    Particles packed;
    packed.append(lattice_packing(paper_packing(radius, 400, 11)));
    {
        Solver s(paper_config(0.1 * tr, radius, 2), packed);
        const SettleResult r = settle(s, 1e-9, 0.3);
        std::printf("dt sweep: bed of %zu grains settled in %.3f s (KE/grain %.2e J)\n", packed.size(), r.time_s,
                    r.kinetic_energy_per_particle_j);
        packed = s.particles();
    }
    double first_unstable = 0.0;
    int detected = 0;
    for (double f : {0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0}) {
        Solver s(paper_config(f * tr, radius, 2), packed);
        // Disturb the bed: every grain gets a small random kick (about 0.05 m/s).
        Particles& p = s.modify_particles();
        SplitMix64 rng(5);
        for (Eigen::Index i = 0; i < p.velocity_m_s.cols(); ++i)
            p.velocity_m_s.col(i) += 0.1 * Vector3d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
        const auto steps = static_cast<std::uint64_t>(std::ceil(0.02 / (f * tr)));
        bool failed = false;
        std::string message;
        try {
            s.step(steps);
        } catch (const NumericalError& e) {
            failed = true;
            message = e.what();
        }
        if (failed) {
            ++detected;
            if (first_unstable == 0.0) first_unstable = f;
            std::printf("dt = %.2f T_R: detected: %s\n", f, message.c_str());
            EXPECT_GT(f, kStableUpTo) << message;
            EXPECT_NE(message.find("a stable dt would be <="), std::string::npos);
            continue;
        }
        // Not reported: then the result must be physical (no silent garbage).
        const Particles& q = s.particles();
        double ke = q.kinetic_energy_j() / static_cast<double>(q.size());
        bool inside = true;
        for (Eigen::Index i = 0; i < q.position_m.cols(); ++i) {
            const double rho = std::hypot(q.position_m(0, i), q.position_m(2, i));
            if (!q.position_m.col(i).allFinite() || rho > radius || q.position_m(1, i) > 0.0) inside = false;
        }
        std::printf("dt = %.2f T_R: stable, KE/grain %.2e J, max overlap %.4f R\n", f, ke,
                    s.stats().max_overlap_fraction);
        EXPECT_TRUE(inside) << "dt = " << f << " T_R: grains left the container without a report";
        EXPECT_LT(ke, 1e-6) << "dt = " << f << " T_R: bed still agitated without a report";
        EXPECT_LT(s.stats().max_overlap_fraction, 0.05) << "dt = " << f << " T_R";
    }
    std::printf("dt sweep: first unstable dt = %.2f T_R (T_R = %.3e s); %d unstable runs, all reported; %.1f s\n",
                first_unstable, tr, detected, seconds_since(t0));
    EXPECT_GT(detected, 0) << "the sweep never reached an unstable dt: extend it";
}

TEST(Energy, ElasticFrictionlessBoxDriftsLessThanPointOnePercent)
{
    const auto t0 = std::chrono::steady_clock::now();
    SolverConfig c = test::basic_config(1.0, 0.0, 0.0, RollingModel::None, 2e-6);
    c.threads = 2;
    const double half = 0.017;
    for (int d = 0; d < 3; ++d)
        for (double sgn : {-1.0, 1.0}) {
            Vector3d n = Vector3d::Zero();
            n[d] = -sgn;
            c.walls.push_back(Wall::plane(sgn * half * Vector3d::Unit(d), n, 1));
        }
    Particles p;
    std::vector<Sphere> g;
    SplitMix64 rng(3);
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j)
            for (int k = 0; k < 10; ++k) {
                const Vector3d x = -half * Vector3d::Ones() + 3.4e-3 * Vector3d(i + 0.5, j + 0.5, k + 0.5);
                const Vector3d v(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
                g.push_back(test::grain(x, v, 1.05e-3 + 0.4e-3 * rng.uniform()));
            }
    p.append(g);
    Solver s(c, p);
    const double e0 = s.energy().total_j();
    double worst = 0.0;
    for (int k = 0; k < 100; ++k) {
        s.step(1000);
        worst = std::max(worst, std::fabs(s.energy().total_j() / e0 - 1.0));
    }
    const double drift = s.energy().total_j() / e0 - 1.0;
    std::printf("energy box: 1000 grains, 1e5 steps: drift %.3e, worst %.3e (%llu rebuilds), %.1f s\n", drift, worst,
                static_cast<unsigned long long>(s.stats().full_rebuilds), seconds_since(t0));
    EXPECT_LT(std::fabs(drift), kEnergyDriftTol);
    EXPECT_LT(worst, kEnergyDriftTol);
}

/// A diameter drawn from the scene's number-weighted distribution.
double draw_diameter(const GrainSpec& g, SplitMix64& rng)
{
    const double total = std::accumulate(g.number_weights.begin(), g.number_weights.end(), 0.0);
    return g.diameters_m[draw_weighted(g.number_weights, total, rng)];
}

/// Least-squares slope of y(x).
double fitted_slope(const std::vector<std::pair<double, double>>& xy)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const auto m = static_cast<double>(xy.size());
    for (const auto& [x, y] : xy) {
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

/// Surface profile of a heap around the y axis: the top-surface height (elevation of the highest
/// grain top) in each radial bin and azimuthal sector.
struct HeapProfile {
    static constexpr int kSectors = 8;
    double bin_m = 0.0;
    std::vector<std::array<double, kSectors>> top;  ///< [bin][sector]; NaN where empty

    HeapProfile(const Particles& p, double bin, double r_max_m) : bin_m(bin)
    {
        top.assign(static_cast<std::size_t>(r_max_m / bin_m) + 1, {});
        for (auto& b : top) b.fill(std::nan(""));
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (p.fixed(i)) continue;
            const auto c = static_cast<Eigen::Index>(i);
            const double x = p.position_m(0, c), z = p.position_m(2, c);
            const auto k = static_cast<std::size_t>(std::hypot(x, z) / bin_m);
            if (k >= top.size()) continue;
            const int s = std::min(kSectors - 1, static_cast<int>((std::atan2(z, x) + M_PI) / (2 * M_PI) * kSectors));
            double& t = top[k][static_cast<std::size_t>(s)];
            const double h = -p.position_m(1, c) + p.radius_m[i];
            if (!(t >= h)) t = h;
        }
    }
    /// Median over the sectors of bin k (NaN if fewer than half the sectors hold a grain).
    double median(std::size_t k) const
    {
        std::vector<double> v;
        for (double t : top[k])
            if (!std::isnan(t)) v.push_back(t);
        if (2 * v.size() < kSectors) return std::nan("");
        std::sort(v.begin(), v.end());
        return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
    }
    /// Angle of the flank, in degrees: fit of h(r) over the bins outside the apex (beyond the bin of
    /// the highest point) whose height lies between `lo` and `hi` (fractions of the way from
    /// `base_m` to the apex), which leaves out the rounded apex and the toe. `sector` < 0: the
    /// median profile; else that sector's own profile.
    double flank_angle_deg(double base_m, double lo, double hi, int sector, int* bins_used = nullptr) const
    {
        auto h_of = [&](std::size_t k) { return sector < 0 ? median(k) : top[k][static_cast<std::size_t>(sector)]; };
        double apex = base_m;
        std::size_t k_apex = 0;
        for (std::size_t k = 0; k < top.size(); ++k)
            if (h_of(k) > apex) {
                apex = h_of(k);
                k_apex = k;
            }
        std::vector<std::pair<double, double>> xy;
        for (std::size_t k = k_apex + 1; k < top.size(); ++k) {
            const double h = h_of(k);
            if (std::isnan(h) || h < base_m + lo * (apex - base_m) || h > base_m + hi * (apex - base_m)) continue;
            xy.emplace_back((static_cast<double>(k) + 0.5) * bin_m, h);
        }
        if (bins_used) *bins_used = static_cast<int>(xy.size());
        if (xy.size() < 3) return std::nan("");
        return std::atan(-fitted_slope(xy)) * 180.0 / M_PI;
    }
};

// Angle of repose of a poured heap with the paper's materials, size distribution and grain-grain
// coefficients (mu = 0.52, EPSD2 with mu_r = 0.3). Protocol:
// - Base: one layer of grains of the paper's sizes on a hexagonal lattice, fixed (glued) on the
//   floor: the standard rough base. The paper's grain-wall coefficients (mu_r = 0.05) on a flat
//   floor let the bottom layer roll away and spread the heap (the flat floor measures the floor,
//   not the grains); a rough base holds the bottom layer by interlocking, as sand glued to a plate.
// - Pouring: grains inserted a few at a time, in a narrow orifice (2 grain diameters wide) a few
//   diameters above the current heap top on the axis, falling onto the apex at under 1 m/s, until
//   `kPoured` grains; then the heap is left to come to rest.
// - Measurement: top-surface height of the grains in 1.5 mm radial bins and 8 azimuthal sectors,
//   the median over sectors per bin, and a straight-line fit of h(r) over the flank: outside the
//   apex, between 20 % and 80 % of the height above the base (apex and toe left out). Bins inside
//   the apex radius must stay out of the fit: a low median there (few grains at the very top)
//   flattened it to 19-20 degrees in 2 of 3 runs; beyond the apex the fit gives 35-36 degrees in
//   all three (and a Theil-Sen fit agrees within 0.5 degree).
TEST(Heap, PouredHeapAngleOfReposeWithPaperCoefficients)
{
    const auto t0 = std::chrono::steady_clock::now();
    constexpr std::size_t kPoured = 1500;
    constexpr double kDt = 5e-6;  // 0.17 T_R of the smallest grain
    constexpr double kBaseRadius = 0.045;  // rough base; the heap's toe stays inside it
    constexpr double kInsertEvery_s = 2e-3;  // an insertion event every 2 ms...
    constexpr int kPerEvent = 6;  // ...of up to 6 grains...
    constexpr double kOrifice = 2.5e-3;  // ...within this radius of the axis...
    constexpr double kFallSpeed = 0.5;  // ...moving down at this speed
    const Scene scene = load_default_scene();
    const GrainSpec& sizes = scene.grains;
    const double d_max = *std::max_element(sizes.diameters_m.begin(), sizes.diameters_m.end());
    const double rho = scene.grain_material().density_kg_m3;

    SolverConfig c = paper_config(kDt, kBaseRadius + 0.015, 1);  // floor at y = 0, a fence beyond the base
    std::vector<Sphere> base;
    SplitMix64 rng(7);
    const double pitch = 1.03 * d_max;  // base grains do not touch each other
    for (int row = -40; row <= 40; ++row)
        for (int col = -40; col <= 40; ++col) {
            const double x = (col + 0.5 * (row & 1)) * pitch, z = row * pitch * std::sqrt(3.0) / 2.0;
            if (std::hypot(x, z) > kBaseRadius) continue;
            const double r = 0.5 * draw_diameter(sizes, rng);
            Sphere g{{x, -r, z}, Vector3d::Zero(), Vector3d::Zero(), r, rho, kGrainType};
            g.fixed = true;
            base.push_back(g);
        }
    const double base_top = d_max;  // elevation of the base's highest grain tops, at most
    Particles p;
    p.append(base);
    Solver s(c, p);
    const std::size_t n_base = base.size();

    // Elevation of the heap top near the axis (the base before any grain lands).
    auto heap_top = [&](const Particles& q) {
        double top = base_top;
        for (std::size_t i = 0; i < q.size(); ++i) {
            const auto k = static_cast<Eigen::Index>(i);
            if (q.fixed(i) || std::hypot(q.position_m(0, k), q.position_m(2, k)) > 2.0 * d_max) continue;
            if (q.velocity_m_s.col(k).norm() > 0.2) continue;  // still falling: not the heap
            top = std::max(top, -q.position_m(1, k) + q.radius_m[i]);
        }
        return top;
    };
    std::size_t poured = 0;
    const auto every = static_cast<std::uint64_t>(std::lround(kInsertEvery_s / kDt));
    s.on_step(
        [&](Solver& solver) {
            if (poured >= kPoured) return;
            const Particles& q = solver.particles();
            const double y_in = -(heap_top(q) + 2.0 * d_max);  // bottom of the insertion layer (y down)
            std::vector<Sphere> batch;
            for (int tries = 0;
                 tries < 40 && static_cast<int>(batch.size()) < kPerEvent && poured + batch.size() < kPoured; ++tries) {
                const double r = 0.5 * draw_diameter(sizes, rng);
                const double a = 2.0 * M_PI * rng.uniform(),
                             b = (kOrifice - r > 0 ? kOrifice : r) * std::sqrt(rng.uniform());
                const Vector3d x(b * std::cos(a), y_in - d_max * rng.uniform(), b * std::sin(a));
                bool free = true;
                for (std::size_t i = 0; i < q.size() && free; ++i)
                    free = (q.position_m.col(static_cast<Eigen::Index>(i)) - x).norm() > q.radius_m[i] + r;
                for (const Sphere& o : batch) free = free && (o.position_m - x).norm() > o.radius_m + r;
                if (free) batch.push_back(Sphere{x, Vector3d(0, kFallSpeed, 0), Vector3d::Zero(), r, rho, kGrainType});
            }
            if (batch.empty()) return;
            solver.modify_particles().append(batch);
            poured += batch.size();
        },
        every);
    while (poured < kPoured && s.time_s() < 5.0) s.step(every);
    const double pour_s = s.time_s();
    // Rest: mean kinetic energy of the poured grains below the scene's settling threshold.
    s.on_step(nullptr);
    double ke = 0.0;
    do {
        s.step(2000);
        ke = s.particles().kinetic_energy_j() / static_cast<double>(s.particles().size() - n_base);
    } while (ke > scene.bed.settle_kinetic_energy_j && s.time_s() < pour_s + 1.0);
    const Particles& q = s.particles();
    const HeapProfile profile(q, 1.5e-3, kBaseRadius);
    int bins = 0;
    const double angle = profile.flank_angle_deg(base_top, 0.2, 0.8, -1, &bins);
    double lo = 90.0, hi = 0.0;
    for (int k = 0; k < HeapProfile::kSectors; ++k) {
        const double a = profile.flank_angle_deg(base_top, 0.2, 0.8, k);
        if (std::isnan(a)) continue;
        lo = std::min(lo, a);
        hi = std::max(hi, a);
    }
    std::printf(
        "heap: %zu grains poured in %.3f s on a rough base of %zu fixed grains, at rest after %.3f s "
        "(KE/grain %.2e J), apex %.1f mm above the base; angle of repose %.1f deg (fit over %d bins; "
        "sectors %.1f-%.1f deg); %.1f s wall\n",
        poured, pour_s, n_base, s.time_s() - pour_s, ke, 1e3 * (heap_top(q) - base_top), angle, bins, lo, hi,
        seconds_since(t0));
    EXPECT_LE(ke, scene.bed.settle_kinetic_energy_j) << "the heap did not come to rest";
    EXPECT_GE(angle, kRepose[0]);
    EXPECT_LE(angle, kRepose[1]);
}

}  // namespace
}  // namespace cratersim::sim
