// SPDX-License-Identifier: MIT
// A tiny bed (a couple of hundred grains) through the whole protocol: size distribution, overlaps,
// rest, flat surface, containment, determinism. Seconds in release, minutes under sanitizers:
// labelled physics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/scene.h"
#include "sim/bed.h"
#include "sim/bed_prep.h"
#include "sim/packing.h"
#include "sim/solver.h"

namespace cratersim::sim {
namespace {

// ---------------------------------------------------------------------------------------------
// A tiny bed through the whole protocol (a couple of hundred grains, seconds in release).

Scene tiny_scene()
{
    return load_scene_text(
        "[bed]\ndiameter_m = 0.016\nheight_m = 0.01\nsettling_friction = 0.5\n[projectile]\ndiameter_m = 0.009\n"
        "[output]\npath = \"x.h5\"\n",
        "tiny.toml");
}

struct TinyBed {
    Scene scene = tiny_scene();
    BedProtocol protocol = resolve_bed_protocol(scene, {});
    PreparedBed bed = prepare_bed(scene, protocol);
};

const TinyBed& tiny_bed()
{
    static const TinyBed b;
    return b;
}

TEST(PrepareBed, TinyBedAtRestFlatContainedWithoutOverlaps)
{
    const TinyBed& t = tiny_bed();
    const BedMeasurement& m = t.bed.measurement;
    ASSERT_GT(t.bed.grains.size(), 50u);
    EXPECT_LT(t.bed.grains.size(), t.protocol.inserted_grains);  // the cut removed the excess
    EXPECT_TRUE(t.bed.settled);
    EXPECT_LT(m.kinetic_energy_per_grain_j, t.scene.bed.settle_kinetic_energy_j);
    EXPECT_LT(m.max_overlap_over_diameter, 0.005);
    EXPECT_EQ(m.outside_container, 0u);
    // Flat: highest grain top per cell of two mean diameters, over the disc 1 d from the wall.
    const double d = t.scene.grains.mean_diameter_m();
    const SurfaceStats s =
        top_surface(t.bed.grains.position_m, t.bed.grains.radius_m, 0.5 * t.scene.bed.diameter_m - d, 2.0 * d);
    EXPECT_GT(s.cells, 3u);
    EXPECT_LT(s.std_m, 0.3 * d);
    for (std::size_t i = 0; i < t.bed.grains.size(); ++i)
        EXPECT_GE(t.bed.grains.position_m(1, static_cast<Eigen::Index>(i)) - t.bed.grains.radius_m[i], -0.5 * d);
}

TEST(PrepareBed, SizeDistributionMatchesRequestedProportions)
{
    const TinyBed& t = tiny_bed();
    const std::vector<double> f = t.scene.grains.number_fractions();
    const auto h = size_histogram(t.bed.grains.radius_m, t.scene.grains.diameters_m);
    const double n = static_cast<double>(t.bed.grains.size());
    double chi2 = 0.0;
    for (std::size_t k = 0; k < f.size(); ++k) {
        const double e = n * f[k];
        chi2 += (static_cast<double>(h[k]) - e) * (static_cast<double>(h[k]) - e) / e;
        EXPECT_LE(std::abs(static_cast<double>(h[k]) - e), 4.0 * std::sqrt(e * (1.0 - f[k])) + 1.0) << "bin " << k;
    }
    EXPECT_LT(chi2, 18.47);  // chi-square, 4 degrees of freedom, p = 0.001
}

TEST(PrepareBed, SameSeedSameBedBitForBitAnyThreadCount)
{
    const TinyBed& t = tiny_bed();
    Scene s = t.scene;
    s.run.threads = t.scene.run.threads == 1 ? 2 : 1;
    const PreparedBed again = prepare_bed(s, t.protocol);
    ASSERT_EQ(again.grains.size(), t.bed.grains.size());
    const auto bytes = static_cast<std::size_t>(again.grains.position_m.size()) * sizeof(double);
    EXPECT_EQ(std::memcmp(again.grains.position_m.data(), t.bed.grains.position_m.data(), bytes), 0);
    EXPECT_EQ(std::memcmp(again.grains.velocity_m_s.data(), t.bed.grains.velocity_m_s.data(), bytes), 0);
    EXPECT_EQ(again.grains.radius_m, t.bed.grains.radius_m);
    // A different seed gives another bed.
    s.run.seed += 1;
    const PreparedBed other = prepare_bed(s, resolve_bed_protocol(s, {}));
    EXPECT_NE(other.grains.position_m.col(0), t.bed.grains.position_m.col(0));
}

// ---------------------------------------------------------------------------------------------
// A small tiled bed: a 24 mm periodic block (8 insertion cells) tiled over a 60 mm container.

struct SmallTiledBed {
    explicit SmallTiledBed(const std::string& relax)
        : scene(load_scene_text("[bed]\ndiameter_m = 0.06\nheight_m = 0.02\nsettling_friction = 0.5\nmethod = "
                                "\"tiled\"\ntile_width_m = 0.02\ntiled_relax = \"" +
                                    relax + "\"\n[projectile]\ndiameter_m = 0.009\n[output]\npath = \"x.h5\"\n",
                                "tiled.toml")),
          protocol(resolve_bed_protocol(scene, {})),
          bed(prepare_bed(scene, protocol))
    {
    }
    Scene scene;
    BedProtocol protocol;
    PreparedBed bed;
};

/// As the scene leaves it ("auto": this small bed relaxes whole).
const SmallTiledBed& small_tiled_bed()
{
    static const SmallTiledBed b("auto");
    return b;
}

/// Only the band along the wall relaxed: the interior is the block, copied exactly.
const SmallTiledBed& small_band_relaxed_bed()
{
    static const SmallTiledBed b("band");
    return b;
}

TEST(TiledBed, TheBlockRepeatsSeamlesslyAndTheBedIsContainedFlatAndAtRest)
{
    const SmallTiledBed& t = small_band_relaxed_bed();
    ASSERT_EQ(t.protocol.method, BedMethod::Tiled);
    ASSERT_FALSE(t.protocol.relax_interior_wakes);
    const double W = t.protocol.tile_width_m, d = t.scene.grains.mean_diameter_m(), R = 0.5 * t.scene.bed.diameter_m;
    EXPECT_GE(W, 8 * 1.05 * t.scene.grains.max_diameter_m() - 1e-12);  // whole cells, at least 8
    const Particles& g = t.bed.grains;
    const BedMeasurement& m = t.bed.measurement;
    ASSERT_GT(g.size(), 1000u);
    EXPECT_EQ(m.outside_container, 0u);
    EXPECT_LT(m.max_overlap_over_diameter, 0.005);  // across the seams too: the images made them
    EXPECT_LE(t.bed.wall_rattlers, wall_rattler_limit(g.size()));
    // phi of this tiny tiled bed (settling friction 0.5) scatters from seed to seed: `cratersim bed`
    // on it gave 0.5416, 0.5296, 0.5570, 0.5512 for seeds 1-4 (and 0.5385, 0.5329, 0.5576, 0.5436
    // with the contact history in floats): the bounds hold the scatter around the calibration's
    // loose beds (0.558 poured at mu 0.45, datasets/calibration/packing_fraction.csv), not one draw.
    EXPECT_GT(m.phi, 0.52);
    EXPECT_LT(m.phi, 0.60);
    const SurfaceStats s = top_surface(g.position_m, g.radius_m, R - d, 2.0 * d);
    EXPECT_LT(s.std_m, 0.3 * d);
    // The interior is the block, copied: every grain well inside the wall band has its copy one
    // tile width away along x (when that is inside too), the same grain to round-off.
    const double inner = R - (t.protocol.wall_band_diameters + 2.0) * d;
    std::size_t checked = 0, found = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
        const Eigen::Vector3d x = g.position_m.col(static_cast<Eigen::Index>(i));
        const Eigen::Vector3d y = x + Eigen::Vector3d(W, 0.0, 0.0);
        if (std::hypot(x.x(), x.z()) > inner || std::hypot(y.x(), y.z()) > inner) continue;
        ++checked;
        for (std::size_t j = 0; j < g.size(); ++j)
            if ((g.position_m.col(static_cast<Eigen::Index>(j)) - y).norm() < 1e-12 && g.radius_m[j] == g.radius_m[i]) {
                ++found;
                break;
            }
    }
    EXPECT_GT(checked, 100u);
    EXPECT_EQ(found, checked);
    // Grains at rest (the rattlers excepted) and below the cut.
    std::size_t moving = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
        if (g.velocity_m_s.col(static_cast<Eigen::Index>(i)).norm() > 0.01) ++moving;
        EXPECT_GE(g.position_m(1, static_cast<Eigen::Index>(i)) - g.radius_m[i], -0.5 * d);
    }
    EXPECT_LE(moving, t.bed.wall_rattlers);
}

// ---------------------------------------------------------------------------------------------
// The bed's contacts (sim/README.md, "The bed's contacts"): a settled bed handed to a new solver
// with its contacts' history keeps the friction that holds it up, and stays where it was.

/// Every pair of grains that touch has a contact with history, once, and nothing else does; some
/// grains rest on the floor.
void expect_contacts_of_every_touching_pair(const Particles& g, const ContactField& c, const Scene& scene)
{
    ASSERT_EQ(c.width, history_width(scene_solver_config(scene).contacts.model()));
    ASSERT_EQ(c.pair_history.size(), c.pair_count() * static_cast<std::size_t>(c.width));
    std::vector<std::uint64_t> keys;
    for (std::size_t k = 0; k < c.pair_count(); ++k) {
        const GrainIndex a = c.pair_grains[2 * k], b = c.pair_grains[2 * k + 1];
        ASSERT_LT(a, g.size());
        ASSERT_LT(b, g.size());
        ASSERT_NE(a, b);
        EXPECT_LT((g.position_m.col(a) - g.position_m.col(b)).norm(), g.radius_m[a] + g.radius_m[b]) << "contact " << k;
        keys.push_back((std::uint64_t{std::min(a, b)} << 32) | std::max(a, b));
    }
    std::sort(keys.begin(), keys.end());
    EXPECT_EQ(std::adjacent_find(keys.begin(), keys.end()), keys.end()) << "a contact listed twice";
    std::size_t touching = 0;
    for (Eigen::Index a = 0; a < g.position_m.cols(); ++a)
        for (Eigen::Index b = a + 1; b < g.position_m.cols(); ++b)
            touching += (g.position_m.col(a) - g.position_m.col(b)).norm() <
                                g.radius_m[static_cast<std::size_t>(a)] + g.radius_m[static_cast<std::size_t>(b)]
                            ? 1
                            : 0;
    EXPECT_EQ(c.pair_count(), touching);
    std::size_t floor = 0;
    for (std::size_t k = 0; k < c.wall_count(); ++k) {
        ASSERT_LT(c.wall_grains[k], g.size());
        floor += c.wall_index[k] == 0 ? 1 : 0;
    }
    EXPECT_GT(floor, 0u);
}

/// The grains' displacements after `time_s` of a new solver on the bed (no projectile, nothing
/// sleeping) that starts from `contacts` (or from none), in mean grain diameters, sorted.
std::vector<double> drifts_after(const Scene& scene, const BedProtocol& protocol, const Particles& grains,
                                 const ContactField* contacts, double time_s)
{
    SolverConfig c = scene_solver_config(scene);
    c.dt_s = protocol.dt_s;
    Solver s(c, grains);
    if (contacts) s.seed_contact_history(*contacts);
    s.step(static_cast<std::uint64_t>(std::round(time_s / c.dt_s)));
    std::vector<double> out;
    for (std::size_t i = 0; i < s.particles().size(); ++i) {
        const auto at = static_cast<Eigen::Index>(s.particles().id[i]);
        out.push_back((s.particles().position_m.col(static_cast<Eigen::Index>(i)) - grains.position_m.col(at)).norm() /
                      scene.grains.mean_diameter_m());
    }
    std::sort(out.begin(), out.end());
    return out;
}

double quantile(const std::vector<double>& sorted, double q)
{
    return sorted.empty() ? 0.0 : sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
}

TEST(BedContacts, APouredBedKeepsItsContactsAndWithThemStaysWhereItWas)
{
    const TinyBed& t = tiny_bed();
    expect_contacts_of_every_touching_pair(t.bed.grains, t.bed.contacts, t.scene);
    // 20 ms of the bed alone. Measured: the median grain moves 8.2e-7 d with its contacts, 3.4e-5
    // d without them (every tangential spring unloaded: the grains slip until friction holds again).
    const auto with = drifts_after(t.scene, t.protocol, t.bed.grains, &t.bed.contacts, 0.02);
    const auto without = drifts_after(t.scene, t.protocol, t.bed.grains, nullptr, 0.02);
    EXPECT_LT(quantile(with, 0.99), 1e-4);
    EXPECT_GT(quantile(without, 0.5), 10.0 * quantile(with, 0.5));
}

TEST(BedContacts, ATiledBedHoldsAContactWithHistoryForEveryTouchingPairAndIsAtRestAsAWhole)
{
    // The block's contacts copied into every tile (an image's contact being the one with the next
    // tile's grain), the band's made in its relaxation: every touching pair has one, once.
    const SmallTiledBed& t = small_tiled_bed();
    expect_contacts_of_every_touching_pair(t.bed.grains, t.bed.contacts, t.scene);
    // Relaxed whole (bed.tiled_relax "auto" on this small bed), it is at rest as a whole: left alone
    // for 20 ms with every grain live, the 99th percentile grain moves 0.002 d (measured; relaxing
    // the band only against the pinned interior, 0.52 d, along the wall: sim/README.md, "Tiled
    // beds").
    ASSERT_TRUE(t.protocol.relax_interior_wakes);
    const auto drift = drifts_after(t.scene, t.protocol, t.bed.grains, &t.bed.contacts, 0.02);
    EXPECT_LT(quantile(drift, 0.99), 0.01);
}

}  // namespace
}  // namespace cratersim::sim
