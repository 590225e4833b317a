// SPDX-License-Identifier: MIT
// Tiled beds (sim/README.md, "Tiled beds"): the paper's protocol in a periodic block (a square box
// with a floor, periodic in x and z through images of the grains near its faces), the block
// tiled to the container with its contacts' history, the grains crossing its wall removed, and the
// band along the wall relaxed with sleeping grains (the tiled interior asleep from the start,
// pinned or, with bed.tiled_relax "whole", free to wake until the whole bed is at rest).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <tuple>

#include "core/errors.h"
#include "core/log.h"
#include "sim/bed.h"
#include "sim/bed_prep.h"
#include "sim/impact.h"
#include "sim/solver.h"

namespace cratersim::sim {

namespace {

std::string num(double v)
{
    char b[40];
    std::snprintf(b, sizeof b, "%.4g", v);
    return b;
}

/// Periodic images ("ghosts") of a block's grains across its x and z faces: fixed particles
/// (ids reals, reals + 1, ...) that follow their grain, shifted by the block's side, every step.
/// A grain's contact across a face is with the image of its neighbour there; the neighbour has the
/// mirrored contact with this grain's image, so each feels the pair's force.
struct Images {
    std::size_t reals = 0;
    double side_m = 0.0;
    std::vector<std::uint32_t> real_id;  ///< per image: the grain it copies
    std::vector<int> sx, sz;  ///< per image: shift in sides along x and z (-1, 0, +1)
    Eigen::Matrix2Xd built_at;  ///< (x, z) of every grain when the images were made
};

/// Wraps the grains' x and z into [-W/2, W/2) and returns them followed by their images: every
/// grain within `band` of a face gets one across it (and across both faces at a corner).
Particles with_images(std::vector<Sphere> grains, double side, double band, Images& im)
{
    const double h = 0.5 * side;
    im = Images{};
    im.reals = grains.size();
    im.side_m = side;
    std::vector<Sphere> images;
    for (std::size_t i = 0; i < grains.size(); ++i) {
        Sphere& g = grains[i];
        for (int d : {0, 2}) {
            double& c = g.position_m[d];
            c -= side * std::floor((c + h) / side);
        }
        const double x = g.position_m.x(), z = g.position_m.z();
        // Shifts that bring an image within the band of the box: +1 for a grain near the low face.
        const int ox = x < -h + band ? 1 : x >= h - band ? -1 : 0;
        const int oz = z < -h + band ? 1 : z >= h - band ? -1 : 0;
        for (int a = 0; a <= 1; ++a)
            for (int b = 0; b <= 1; ++b) {
                const int sx = a ? ox : 0, sz = b ? oz : 0;
                if ((a && ox == 0) || (b && oz == 0) || (sx == 0 && sz == 0)) continue;
                Sphere img = g;
                img.position_m += Eigen::Vector3d(sx * side, 0.0, sz * side);
                img.fixed = true;
                images.push_back(img);
                im.real_id.push_back(static_cast<std::uint32_t>(i));
                im.sx.push_back(sx);
                im.sz.push_back(sz);
            }
    }
    im.built_at.resize(2, static_cast<Eigen::Index>(grains.size()));
    for (std::size_t i = 0; i < grains.size(); ++i)
        im.built_at.col(static_cast<Eigen::Index>(i)) =
            Eigen::Vector2d(grains[i].position_m.x(), grains[i].position_m.z());
    Particles p;
    p.append(grains);
    p.append(images);
    // Images take their grain's motion from the first step (append zeroes a fixed sphere's).
    for (std::size_t k = 0; k < images.size(); ++k) {
        const auto c = static_cast<Eigen::Index>(im.reals + k);
        p.velocity_m_s.col(c) = grains[im.real_id[k]].velocity_m_s;
        p.angular_velocity_rad_s.col(c) = grains[im.real_id[k]].angular_velocity_rad_s;
    }
    return p;
}

/// After a step: every image at its grain's place, moving as its grain will during the next
/// step's drift: the grain's velocity after the next first half kick (an image is fixed, so the
/// kick leaves it alone), so that the image is where its grain is when the next forces are taken
/// and its velocity is the one the contact law sees for the grain.
void follow(Solver& s, const Images& im)
{
    Particles& p = s.kinematics();
    const double half = 0.5 * s.config().dt_s;
    const Eigen::Vector3d g = s.config().gravity_m_s2;
    for (std::size_t k = 0; k < im.real_id.size(); ++k) {
        const auto c = static_cast<Eigen::Index>(s.index_of(static_cast<std::uint32_t>(im.reals + k)));
        const std::size_t ri = s.index_of(im.real_id[k]);
        const auto r = static_cast<Eigen::Index>(ri);
        p.position_m.col(c) = p.position_m.col(r) + Eigen::Vector3d(im.sx[k] * im.side_m, 0.0, im.sz[k] * im.side_m);
        p.velocity_m_s.col(c) = p.velocity_m_s.col(r) + half * (p.inv_mass_1_kg[ri] * p.force_n.col(r) + g);
        p.angular_velocity_rad_s.col(c) =
            p.angular_velocity_rad_s.col(r) + half * p.inv_inertia_1_kg_m2[ri] * p.torque_n_m.col(r);
    }
}

/// The block's grains (no images) in id order as spheres, keeping those for which keep(index).
template <class Keep>
std::vector<Sphere> grains_of(const Particles& p, std::size_t reals, double rho, Keep keep)
{
    std::vector<std::size_t> by_id(reals);
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.id[i] < reals) by_id[p.id[i]] = i;
    std::vector<Sphere> out;
    out.reserve(reals);
    for (const std::size_t i : by_id) {
        if (!keep(i)) continue;
        const auto c = static_cast<Eigen::Index>(i);
        out.push_back(Sphere{p.position_m.col(c), p.velocity_m_s.col(c), p.angular_velocity_rad_s.col(c), p.radius_m[i],
                             rho, p.type[i]});
    }
    return out;
}

/// A contact of the periodic block: grain `a` with grain `b` of the tile (sx, sz) sides away (0, 0:
/// the same tile; a grain's contact with an image), `h` as `a` sees it; or, with b = kFloor, with
/// the floor.
struct BlockContact {
    static constexpr std::uint32_t kFloor = UINT32_MAX;
    std::uint32_t a = 0, b = 0;
    int sx = 0, sz = 0;
    double h[6] = {0, 0, 0, 0, 0, 0};
};

/// The block solver's contacts between its grains (images read as their grain in the next tile),
/// each once: a contact across a face appears twice in the block (each grain with the other's
/// image, mirrored), and the first in (a, b, sx, sz) order is kept.
std::vector<BlockContact> block_contacts(const Solver& s, const Images& im)
{
    const ContactField c = s.contact_history();
    const auto w = static_cast<std::size_t>(c.width);
    const auto real = [&](std::uint32_t id, std::uint32_t& g, int& sx, int& sz) {
        if (id < im.reals) {
            g = id;
            sx = sz = 0;
            return;
        }
        const std::size_t k = id - im.reals;
        g = im.real_id[k];
        sx = im.sx[k];
        sz = im.sz[k];
    };
    std::vector<BlockContact> out;
    out.reserve(c.pair_count() + c.wall_count());
    for (std::size_t k = 0; k < c.pair_count(); ++k) {
        BlockContact b;
        int ax = 0, az = 0, bx = 0, bz = 0;
        real(c.pair_grains[2 * k], b.a, ax, az);
        real(c.pair_grains[2 * k + 1], b.b, bx, bz);
        if ((ax || az) && (bx || bz)) continue;  // two images: each has its grains' contact
        b.sx = bx - ax;
        b.sz = bz - az;
        double sign = 1.0;
        if (b.a > b.b) {  // the lower grain first: the history is antisymmetric
            std::swap(b.a, b.b);
            b.sx = -b.sx;
            b.sz = -b.sz;
            sign = -1.0;
        }
        for (std::size_t q = 0; q < w; ++q) b.h[q] = sign * c.pair_history[w * k + q];
        out.push_back(b);
    }
    for (std::size_t k = 0; k < c.wall_count(); ++k) {
        if (c.wall_grains[k] >= im.reals) continue;  // an image's: its grain has its own
        BlockContact b;
        b.a = c.wall_grains[k];
        b.b = BlockContact::kFloor;
        std::copy(c.wall_history.begin() + static_cast<std::ptrdiff_t>(w * k),
                  c.wall_history.begin() + static_cast<std::ptrdiff_t>(w * (k + 1)), b.h);
        out.push_back(b);
    }
    const auto key = [](const BlockContact& x) { return std::tuple(x.a, x.b, x.sx, x.sz); };
    std::stable_sort(out.begin(), out.end(),
                     [&](const BlockContact& x, const BlockContact& y) { return key(x) < key(y); });
    out.erase(std::unique(out.begin(), out.end(),
                          [&](const BlockContact& x, const BlockContact& y) { return key(x) == key(y); }),
              out.end());
    return out;
}

using Clock = std::chrono::steady_clock;

/// One stage of the protocol in the periodic block: steps until the mean kinetic energy per grain
/// (images left out) is below the criterion and at least min_time_s has passed, or the stage cap.
/// Images are made anew when a grain has drifted sideways by more than half their margin (the
/// contact history of image contacts is then lost: counted).
struct BlockStage {
    const Scene& scene;
    const BedProtocol& protocol;
    const BedProgressCallback& progress;
    SolverConfig config;
    double band_m = 0.0, margin_m = 0.0;
    double time_offset_s = 0.0;
    std::size_t memory_bytes = 0;
    int image_rebuilds = 0;
    bool keep_contacts = false;  ///< run() reads the block's contacts at its end into `contacts`
    std::vector<BlockContact> contacts{};  ///< grains indexed as `grains`

    bool run(std::vector<Sphere>& grains, const std::string& phase, double min_time_s)
    {
        Images im;
        auto solver = std::make_unique<Solver>(config, with_images(grains, protocol.tile_width_m, band_m, im));
        solver->on_step([&im](Solver& s) { follow(s, im); });
        const auto steps =
            static_cast<std::uint64_t>(std::max(1.0, std::round(protocol.check_interval_s / config.dt_s)));
        const double rho = scene.grain_material().density_kg_m3;
        const double criterion = scene.bed.settle_kinetic_energy_j;
        double t = 0.0;
        bool done = false;
        for (;;) {
            solver->step(steps);
            t += static_cast<double>(steps) * config.dt_s;
            memory_bytes = std::max(memory_bytes, solver->memory_bytes());
            const Particles& p = solver->particles();
            double ke = 0.0, drift2 = 0.0;
            std::size_t settled = 0;
            for (std::size_t i = 0; i < p.size(); ++i) {
                if (p.id[i] >= im.reals) continue;
                const auto c = static_cast<Eigen::Index>(i);
                const double e = 0.5 * p.mass_kg[i] * p.velocity_m_s.col(c).squaredNorm() +
                                 0.5 * p.angular_velocity_rad_s.col(c).squaredNorm() / p.inv_inertia_1_kg_m2[i];
                ke += e;
                settled += e < criterion ? 1 : 0;
                const Eigen::Vector2d at(p.position_m(0, c), p.position_m(2, c));
                drift2 = std::max(drift2, (at - im.built_at.col(static_cast<Eigen::Index>(p.id[i]))).squaredNorm());
            }
            ke /= static_cast<double>(std::max<std::size_t>(im.reals, 1));
            done = t >= min_time_s - 1e-12 && ke < criterion;
            if (progress) {
                BedProgress b;
                b.phase = phase;
                b.time_s = time_offset_s + t;
                b.kinetic_energy_per_grain_j = ke;
                b.grains = im.reals;
                b.grains_settled = settled;
                progress(b);
            }
            if (done || t >= protocol.max_stage_time_s) break;
            if (drift2 > 0.25 * margin_m * margin_m) {
                grains = grains_of(p, im.reals, rho, [](std::size_t) { return true; });
                solver = std::make_unique<Solver>(config, with_images(grains, protocol.tile_width_m, band_m, im));
                solver->on_step([&im](Solver& s) { follow(s, im); });
                ++image_rebuilds;
            }
        }
        time_offset_s += t;
        grains = grains_of(solver->particles(), im.reals, rho, [](std::size_t) { return true; });
        if (keep_contacts) contacts = block_contacts(*solver, im);
        return done;
    }
};

}  // namespace

PreparedBed prepare_tiled_bed(const Scene& scene, const BedProtocol& protocol, const BedProgressCallback& progress)
{
    const double W = protocol.tile_width_m;
    const double R = 0.5 * scene.bed.diameter_m;
    const double d = scene.grains.mean_diameter_m(), d_max = scene.grains.max_diameter_m();
    const double rho = scene.grain_material().density_kg_m3;
    SolverConfig base = scene_solver_config(scene);
    base.dt_s = protocol.dt_s;
    // The block: the floor only (periodic sideways); images teleport with their grain, so the
    // energy monitor's growth test does not apply (overlap and NaN checks do).
    SolverConfig block = base;
    block.walls.erase(block.walls.begin() + 1);  // the cylinder
    block.stability.energy_growth_fraction = 1e300;
    const SolverConfig settling = with_settling_friction(block, scene, protocol);

    InsertionSpec ins = protocol_insertion(scene, protocol, protocol.block_inserted_grains);
    ins.square_half_width_m = 0.5 * W;

    PreparedBed out;
    out.inserted_grains = protocol.block_inserted_grains;
    // Images within a list cutoff plus a margin of every face; the grains drift less than that.
    const double margin = 2.0 * d_max;
    BlockStage stage{scene, protocol, progress, settling, d_max + 0.2 * scene.grains.min_diameter_m() + margin, margin};
    bool settled = true;
    std::vector<Sphere> grains = grid_insertion(ins);
    settled &= stage.run(grains, "block: settle", 0.0);
    stage.config = block;
    settled &= stage.run(grains, "block: restore friction", 0.0);
    {
        Particles col;
        col.append(grains);
        const SurfaceStats top =
            top_surface(col.position_m, col.radius_m, 0.45 * W, protocol.surface_cell_diameters * d);
        out.column_surface = top;
        if (!(top.mean_y_m + 2.0 * top.std_m < -0.5 * d))
            throw NumericalError("bed: the settled block reaches only " + num(scene.bed.height_m - top.mean_y_m) +
                                 " m above the floor, not h_bed = " + num(scene.bed.height_m) +
                                 " m with a margin: insert more grains (the packing came out looser than expected)");
    }
    std::erase_if(grains, [](const Sphere& g) { return g.position_m.y() - g.radius_m < 0.0; });  // the flat cut
    stage.keep_contacts = true;  // the tiles start from this stage's
    settled &= stage.run(grains, "block: relax", std::max(scene.bed.relax_time_s, protocol.block_rest_time_s));

    // Tiles over the container; grains crossing its wall are left out.
    std::vector<Sphere> bed;
    const int n = static_cast<int>(std::ceil(R / W + 0.5));
    const int side = 2 * n + 1;
    // Bed index of block grain g in tile (ix, iz): copy[(iz + n) side + ix + n) reals + g], or -1.
    const std::size_t reals = grains.size();
    std::vector<std::int64_t> copy(static_cast<std::size_t>(side) * static_cast<std::size_t>(side) * reals, -1);
    for (int iz = -n; iz <= n; ++iz)
        for (int ix = -n; ix <= n; ++ix)
            for (std::size_t k = 0; k < reals; ++k) {
                Sphere t = grains[k];
                t.position_m += Eigen::Vector3d(ix * W, 0.0, iz * W);
                t.velocity_m_s.setZero();
                t.angular_velocity_rad_s.setZero();
                if (std::hypot(t.position_m.x(), t.position_m.z()) + t.radius_m > R) continue;
                copy[(static_cast<std::size_t>((iz + n) * side + ix + n)) * reals + k] =
                    static_cast<std::int64_t>(bed.size());
                bed.push_back(t);
            }
    // The block's contacts in every tile, with the history they had there (sim/README.md, "The
    // bed's contacts"): the tiled interior is at rest in them.
    ContactField tiled_contacts;
    {
        const int width = history_width(base.contacts.model());
        const auto w = static_cast<std::size_t>(width);
        tiled_contacts.width = width;
        const auto at = [&](int ix, int iz, std::uint32_t g) -> std::int64_t {
            if (ix < -n || ix > n || iz < -n || iz > n) return -1;
            return copy[(static_cast<std::size_t>((iz + n) * side + ix + n)) * reals + g];
        };
        for (int iz = -n; iz <= n; ++iz)
            for (int ix = -n; ix <= n; ++ix)
                for (const BlockContact& b : stage.contacts) {
                    const std::int64_t i = at(ix, iz, b.a);
                    if (i < 0) continue;
                    if (b.b == BlockContact::kFloor) {
                        tiled_contacts.wall_grains.push_back(static_cast<GrainIndex>(i));
                        tiled_contacts.wall_index.push_back(0);  // the floor: the container's first wall
                        tiled_contacts.wall_history.insert(tiled_contacts.wall_history.end(), b.h, b.h + w);
                        continue;
                    }
                    const std::int64_t j = at(ix + b.sx, iz + b.sz, b.b);
                    if (j < 0) continue;
                    tiled_contacts.pair_grains.push_back(static_cast<GrainIndex>(i));
                    tiled_contacts.pair_grains.push_back(static_cast<GrainIndex>(j));
                    for (std::size_t q = 0; q < w; ++q)
                        tiled_contacts.pair_history.push_back(static_cast<float>(b.h[q]));
                }
    }
    std::vector<std::int64_t>().swap(copy);
    // The band along the wall relaxes; the tiled interior is at rest in the contacts of the
    // periodic block, which it starts from, and sleeps from the start, pinned (the grains of the
    // band settle against it).
    SolverConfig wall = base;
    wall.sleep = relax_sleep_settings(scene, protocol);
    Particles tiled;
    tiled.append(bed);
    const double band = R - protocol.wall_band_diameters * d;
    for (std::size_t i = 0; i < tiled.size(); ++i)
        if (std::hypot(tiled.position_m(0, static_cast<Eigen::Index>(i)),
                       tiled.position_m(2, static_cast<Eigen::Index>(i))) < band)
            tiled.asleep[i] = 2;
    Solver relax(wall, std::move(tiled));
    relax.seed_contact_history(tiled_contacts);
    tiled_contacts = ContactField{};
    const auto steps = static_cast<std::uint64_t>(std::max(1.0, std::round(protocol.check_interval_s / wall.dt_s)));
    double t = 0.0, rattlers_since = -1.0;
    bool wall_done = false;
    const std::size_t rattler_limit = wall_rattler_limit(relax.particles().size());
    for (;;) {
        relax.step(steps);
        t += static_cast<double>(steps) * wall.dt_s;
        stage.memory_bytes = std::max(stage.memory_bytes, relax.memory_bytes());
        const Particles& p = relax.particles();
        const std::size_t awake = relax.awake_grains();
        const double ke = p.kinetic_energy_j() / static_cast<double>(std::max<std::size_t>(awake, 1));
        // A few grains can slide round the wall for ever (v^2/R mu > g): once only they are left
        // awake, for bed.relax_time_s, the band is done (seen: 27 of 990 000 grains at 13 mm/s, to the
        // 4 s stage cap).
        if (awake > rattler_limit) rattlers_since = -1.0;
        else if (rattlers_since < 0.0) rattlers_since = t;
        const bool rattlers_only = rattlers_since >= 0.0 && t - rattlers_since >= scene.bed.relax_time_s - 1e-12;
        wall_done = t >= scene.bed.relax_time_s - 1e-12 &&
                    (awake == 0 || ke < scene.bed.settle_kinetic_energy_j || rattlers_only);
        out.wall_rattlers = wall_done && !(awake == 0 || ke < scene.bed.settle_kinetic_energy_j) ? awake : 0;
        if (progress) {
            BedProgress b;
            b.phase = "relax at the wall";
            b.time_s = stage.time_offset_s + t;
            b.kinetic_energy_per_grain_j = ke;
            b.grains = p.size();
            b.grains_settled = p.size() - awake;
            progress(b);
        }
        if (wall_done || t >= protocol.max_stage_time_s) break;
    }
    settled &= wall_done;
    out.grains = Particles{};
    {
        const Particles& p = relax.particles();
        std::vector<Sphere> final_grains(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) {
            const auto col = static_cast<Eigen::Index>(i);
            final_grains[p.id[i]] = Sphere{p.position_m.col(col),
                                           p.velocity_m_s.col(col),
                                           p.angular_velocity_rad_s.col(col),
                                           p.radius_m[i],
                                           rho,
                                           p.type[i]};
        }
        out.grains.append(final_grains);
    }
    out.contacts = relax.contact_history();
    out.simulated_time_s = stage.time_offset_s + t;
    out.settled = settled;
    out.solver_memory_bytes = stage.memory_bytes;
    out.image_rebuilds = stage.image_rebuilds;
    out.measurement = measure_bed(out.grains, scene, protocol);
    return out;
}

}  // namespace cratersim::sim
