// SPDX-License-Identifier: MIT
// The impact run: launch, stepping, end criteria, trajectory, snapshots, state.
#include "sim/impact.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "core/check.h"
#include "core/errors.h"
#include "core/material.h"
#include "sim/bed.h"
#include "sim/contact_model.h"

namespace cratersim::sim {

const char* to_string(ImpactEnd e)
{
    switch (e) {
        case ImpactEnd::Running: return "running";
        case ImpactEnd::Rest: return "rest";
        case ImpactEnd::LeftDomain: return "left_domain";
        case ImpactEnd::Rebounding: return "rebounding";
        case ImpactEnd::TimeCap: return "time_cap";
    }
    return "running";
}

Launch scene_launch(const Scene& scene)
{
    Launch l;
    const double r = 0.5 * scene.projectile.diameter_m;
    const double g = scene.gravity_m_s2;
    const Vec3 v = scene.impact_velocity_m_s();
    const Vec3 w = scene.spin_rad_s();
    const Eigen::Vector3d vc(v[0], v[1], v[2]);
    l.contact_position_m = Eigen::Vector3d(scene.impact.point_m[0], -r, scene.impact.point_m[1]);
    l.spin_rad_s = Eigen::Vector3d(w[0], w[1], w[2]);
    // Back along the ballistic path (y down, gravity +g y) until the lowest point is `gap` above
    // the surface: vy tau - g tau^2 / 2 = gap, the earlier root. The path's highest point above the
    // contact is vy^2 / (2 g): ask for at most half of it.
    const double vy = vc.y();
    double gap = 0.5 * scene.grains.mean_diameter_m();
    if (g > 0.0) gap = std::min(gap, 0.25 * vy * vy / g);
    const double tau = g > 0.0 ? (vy - std::sqrt(std::max(0.0, vy * vy - 2.0 * g * gap))) / g : gap / vy;
    l.gap_m = gap;
    l.time_to_contact_s = tau;
    l.position_m = l.contact_position_m - vc * tau + Eigen::Vector3d(0.0, 0.5 * g * tau * tau, 0.0);
    l.velocity_m_s = vc - Eigen::Vector3d(0.0, g * tau, 0.0);
    return l;
}

SleepSettings scene_sleep_settings(const Scene& scene)
{
    SleepSettings z;
    z.enabled = scene.run.sleeping;
    const double d = scene.grains.mean_diameter_m();
    z.speed_m_s = scene.run.sleep_speed_m_s(scene.gravity_m_s2, d);
    z.hold_s = scene.run.sleep_hold_s;
    z.drift_m = scene.run.sleep_drift_diameters * d;
    z.wake_speed_m_s = scene.run.wake_speed_factor * z.speed_m_s;
    z.wake_force_fraction = scene.run.wake_force_factor;
    z.wake_shell_m = scene.run.wake_shell_diameters * d;
    return z;
}

namespace {

Particles initial_particles(const Scene& scene, const GrainField& bed, const Launch& launch)
{
    if (bed.size() == 0) throw InputError("impact: the bed holds no grains");
    const std::vector<double> density(bed.material_names.size(), scene.grain_material().density_kg_m3);
    const std::vector<TypeId> type(bed.material_names.size(), kGrainType);
    Particles p = from_grain_field(bed, density, type);
    Sphere s;
    s.position_m = launch.position_m;
    s.velocity_m_s = launch.velocity_m_s;
    s.angular_velocity_rad_s = launch.spin_rad_s;
    s.radius_m = 0.5 * scene.projectile.diameter_m;
    s.density_kg_m3 = scene.projectile_material().density_kg_m3;
    s.type = kProjectileType;
    p.add(s);
    return p;
}

/// The blow-up limit on overlaps, raised to what the fastest physical grain collision of this
/// impact can reach. A grain struck by the projectile leaves at up to (1 + e) times the speed of
/// the projectile's surface, V_p + |omega| R_p, and may then meet a grain at rest head on; the
/// elastic Hertz overlap of the two smallest grains at that speed, with a 1.5 safety factor, is
/// physics (soft sand, E = 1e8 Pa, at 26 m/s: about 0.4 of the radius), not a numerical failure.
/// Never below the solver's default (0.3 of the smaller radius).
double overlap_limit(const Scene& scene, double default_limit)
{
    const Material& g = scene.grain_material();
    const double r = 0.5 * scene.grains.min_diameter_m();
    const double m = g.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    const Vec3 w = scene.spin_rad_s();
    const double surface = scene.impact_speed_m_s() +
                           std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * 0.5 * scene.projectile.diameter_m;
    const double v = (1.0 + scene.grain_projectile.restitution) * surface;
    const double overlap = hertz_max_overlap(0.5 * m, 0.5 * r, effective_youngs_modulus(g, g), v);
    return std::max(default_limit, 1.5 * overlap / r);
}

SolverConfig impact_config(const Scene& scene)
{
    SolverConfig c = scene_solver_config(scene);
    c.reference_speed_m_s = scene.impact_speed_m_s();
    c.stability.max_overlap_fraction = scene.run.max_overlap_fraction > 0.0
                                           ? scene.run.max_overlap_fraction
                                           : overlap_limit(scene, c.stability.max_overlap_fraction);
    c.sleep = scene_sleep_settings(scene);
    return c;
}

template <class Archive>
void serialize_field(Archive& a, GrainField& f)
{
    a.tag(0x4649454Cu);  // "FIEL"
    a.value(f.time_s);
    a.matrix(f.position_m);
    a.matrix(f.velocity_m_s);
    a.matrix(f.angular_velocity_rad_s);
    std::vector<double> r(f.radius_m.data(), f.radius_m.data() + f.radius_m.size());
    a.vector(r);
    if constexpr (Archive::kReading)
        f.radius_m = Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
    a.vector(f.material_id);
    auto names = static_cast<std::uint64_t>(f.material_names.size());
    a.value(names);
    if constexpr (Archive::kReading)
        f.material_names.resize(static_cast<std::size_t>(std::min<std::uint64_t>(names, 256)));
    for (std::string& s : f.material_names) a.string(s);
}

template <class Archive>
void serialize_vec3(Archive& a, Eigen::Vector3d& v)
{
    double d[3] = {v[0], v[1], v[2]};
    a.value(d);
    v = Eigen::Vector3d(d[0], d[1], d[2]);
}

template <class Archive>
void serialize_trajectory(Archive& a, Trajectory& t)
{
    a.tag(0x5452414Au);  // "TRAJ"
    a.vector(t.time_s);
    a.matrix(t.position_m);
    a.matrix(t.velocity_m_s);
    a.matrix(t.angular_velocity_rad_s);
}

template <class Archive>
void serialize_status(Archive& a, ImpactStatus& s)
{
    a.tag(0x53544154u);  // "STAT"
    a.value(s.time_s);
    a.value(s.steps);
    a.value(s.projectile_active);
    a.value(s.contacted);
    serialize_vec3(a, s.projectile_position_m);
    a.value(s.projectile_speed_m_s);
    a.value(s.max_grain_speed_m_s);
    serialize_vec3(a, s.fastest_grain_position_m);
    a.value(s.rest_held_s);
    a.value(s.max_region_grain_speed_m_s);
    a.value(s.stragglers);
    a.value(s.straggler_max_speed_m_s);
    a.value(s.straggler_mean_radius_m);
    a.value(s.projectile_end);
    a.value(s.finished);
    a.value(s.run_end);
    a.value(s.reached_wall_in_bed);
}

/// The live region as it grew (run.grow_live_region) and its growths.
template <class Archive>
void serialize_live(Archive& a, LiveRegion& z, std::vector<LiveGrowth>& growths)
{
    a.tag(0x4C495645u);  // "LIVE"
    a.value(z.radial);
    a.value(z.floor);
    a.value(z.center_m[0]);
    a.value(z.center_m[1]);
    a.value(z.diameter_m);
    a.value(z.height_m);
    auto n = static_cast<std::uint64_t>(growths.size());
    a.value(n);
    if constexpr (std::is_same_v<Archive, StateReader>) {
        if (n > a.remaining()) throw InputError("checkpoint: state is truncated");
        growths.assign(static_cast<std::size_t>(n), LiveGrowth{});
    }
    for (LiveGrowth& g : growths) {
        a.value(g.time_s);
        serialize_vec3(a, g.projectile_m);
        a.value(g.center_m[0]);
        a.value(g.center_m[1]);
        a.value(g.diameter_m);
        a.value(g.height_m);
        a.value(g.released);
    }
}

}  // namespace

ImpactRun::ImpactRun(const Scene& scene, const GrainField& bed, const ContactField& contacts)
    : scene_(scene),
      launch_(scene_launch(scene)),
      grain_count_(bed.size()),
      solver_(impact_config(scene), initial_particles(scene, bed, launch_)),
      end_time_s_(scene.run.end_time_s),
      sample_dt_s_(scene.run.dt_s * scene.run.trajectory_every_steps)
{
    // The scene validator refuses it first.
    CRATERSIM_CHECK(scene.run.trajectory_every_steps >= 1, "impact: run.trajectory_every_steps must be >= 1");
    next_snapshot_s_ = 0.0;
    if (!contacts.empty()) {
        const int width = history_width(solver_.config().contacts.model());
        if (contacts.width != width)
            throw InputError("impact: the bed's contacts hold " + std::to_string(contacts.width) +
                             " history values each, the scene's contact law " + std::to_string(width) +
                             " (a bed prepared with another rolling model)");
        for (const GrainIndex g : contacts.pair_grains)
            if (g >= grain_count_)
                throw InputError("impact: a contact of the bed names grain " + std::to_string(g) + " of " +
                                 std::to_string(grain_count_) + " (contacts of another bed)");
        for (const GrainIndex g : contacts.wall_grains)
            if (g >= grain_count_)
                throw InputError("impact: a wall contact of the bed names grain " + std::to_string(g) + " of " +
                                 std::to_string(grain_count_) + " (contacts of another bed)");
        for (const std::uint8_t w : contacts.wall_index)
            if (w >= solver_.config().walls.size())
                throw InputError("impact: a contact of the bed names wall " + std::to_string(w) + " of " +
                                 std::to_string(solver_.config().walls.size()));
        solver_.seed_contact_history(contacts);
    }
    rest_region_m_ = std::max(scene.run.rest_region_factor * derive(scene).uehara_crater_diameter_m,
                              2.0 * scene.projectile.diameter_m);
    path_end_ = Eigen::Vector2d(launch_.contact_position_m.x(), launch_.contact_position_m.z());
    // The prepared bed has been settled to rest: its quiet grains start asleep.
    solver_.sleep_quiet_grains();
    // The bed beyond what this impact needs (run.hold_far_bed, core/scene.h live_region): held.
    live_ = cratersim::live_region(scene);
    if (holds_far_bed(scene, live_)) {
        held_grains_ =
            solver_.hold_sleepers([this](const Eigen::Vector3d& x) { return live_.held(x.x(), x.y(), x.z()); });
        const BedSizing z = estimate_bed_size(scene);
        grow_live_ = scene.run.grow_live_region && held_grains_ > 0;
        live_disk_m_ = z.capsule_radius_m;
        live_floor_margin_m_ = z.floor_margin_m;
        live_step_m_ = kWallBandDiameters * scene.grains.mean_diameter_m();
    }
    sample();  // the launch: first trajectory sample (and snapshot 0 when snapshots are on)
}

GrainField ImpactRun::grain_field() const
{
    const Particles& p = solver_.particles();
    GrainField f;
    f.resize(grain_count_);
    f.time_s = solver_.time_s();
    f.material_names = {scene_.grains.material};
    for (std::size_t i = 0; i < p.size(); ++i) {
        const std::uint32_t id = p.id[i];
        if (id >= grain_count_) continue;  // the projectile
        const auto c = static_cast<Eigen::Index>(id);
        const auto s = static_cast<Eigen::Index>(i);
        f.position_m.col(c) = p.position_m.col(s);
        f.velocity_m_s.col(c) = p.velocity_m_s.col(s);
        f.angular_velocity_rad_s.col(c) = p.angular_velocity_rad_s.col(s);
        f.radius_m(c) = p.radius_m[i];
        f.material_id[id] = 0;
    }
    return f;
}

void ImpactRun::advance(std::uint64_t samples)
{
    const auto every = static_cast<std::uint64_t>(scene_.run.trajectory_every_steps);
    for (std::uint64_t s = 0; s < samples && !status_.finished; ++s) {
        solver_.step(every);
        sample();
    }
}

void ImpactRun::record_trajectory()
{
    const Particles& p = solver_.particles();
    const auto k = static_cast<Eigen::Index>(solver_.index_of(static_cast<std::uint32_t>(grain_count_)));
    Trajectory& t = trajectory_;
    const auto n = static_cast<Eigen::Index>(t.size());
    // Grow by doubling (the columns past size() are spare): one copy per sample would be O(T^2).
    if (t.position_m.cols() <= n) {
        const Eigen::Index cap = std::max<Eigen::Index>(64, 2 * n);
        t.position_m.conservativeResize(3, cap);
        t.velocity_m_s.conservativeResize(3, cap);
        t.angular_velocity_rad_s.conservativeResize(3, cap);
    }
    t.time_s.push_back(solver_.time_s());
    t.position_m.col(n) = p.position_m.col(k);
    t.velocity_m_s.col(n) = p.velocity_m_s.col(k);
    t.angular_velocity_rad_s.col(n) = p.angular_velocity_rad_s.col(k);
}

void ImpactRun::park_projectile(ImpactEnd why)
{
    status_.projectile_end = why;
    status_.projectile_active = false;
    status_.rest_held_s = 0.0;
    // Held far above the container's axis, out of every contact, for the rest of the run.
    Particles& p = solver_.modify_particles();
    const auto k = solver_.index_of(static_cast<std::uint32_t>(grain_count_));
    const auto c = static_cast<Eigen::Index>(k);
    p.position_m.col(c) = Eigen::Vector3d(0.0, -(1.0 + scene_.bed.diameter_m), 0.0);
    p.velocity_m_s.col(c).setZero();
    p.angular_velocity_rad_s.col(c).setZero();
    p.force_n.col(c).setZero();
    p.torque_n_m.col(c).setZero();
    p.inv_mass_1_kg[k] = 0.0;
    p.inv_inertia_1_kg_m2[k] = 0.0;
    solver_.step(0);  // lists rebuilt now, so that the state can be saved at once
}

void ImpactRun::grow_live_region(const Eigen::Vector3d& x, double lowest)
{
    // The region was sized to hold the crater's disk about the end of the estimated travel, and
    // the projectile's depth plus the floor margin: where the projectile, in the bed, has gone
    // further, it grows around it (a wall band more, so that it grows in steps, not every sample).
    const bool side = live_.radial && std::hypot(x.x() - live_.center_m[0], x.z() - live_.center_m[1]) + live_disk_m_ >
                                          0.5 * live_.diameter_m;
    const bool floor = live_.floor && lowest + live_floor_margin_m_ > live_.height_m;
    if (!side && !floor) return;
    const LiveRegion grown =
        cratersim::grown_live_region(scene_, live_, {x.x(), x.z()}, side ? live_disk_m_ + live_step_m_ : 0.0,
                                     floor ? lowest + live_floor_margin_m_ + live_step_m_ : 0.0);
    LiveGrowth g;
    g.time_s = solver_.time_s();
    g.projectile_m = x;
    g.center_m = grown.center_m;
    g.diameter_m = grown.diameter_m;
    g.height_m = grown.height_m;
    g.released = solver_.release_held([&](const Eigen::Vector3d& q) { return !grown.held(q.x(), q.y(), q.z()); });
    live_ = grown;
    live_growths_.push_back(g);
}

std::size_t ImpactRun::released_grains() const
{
    std::size_t n = 0;
    for (const LiveGrowth& g : live_growths_) n += static_cast<std::size_t>(g.released);
    return n;
}

void ImpactRun::sample()
{
    const Particles& p = solver_.particles();
    status_.time_s = solver_.time_s();
    status_.steps = solver_.step_count();
    double vmax2 = -1.0;
    std::size_t fastest = 0;
    // Which grains matter for rest: those within rest_region_m_ of the projectile's path in the
    // bed (from the impact point to where it is, or was last seen), and those flying to land
    // there. Faster ones elsewhere are stragglers (a grain orbiting the container wall, say).
    if (status_.projectile_active) {
        const auto k = static_cast<Eigen::Index>(solver_.index_of(static_cast<std::uint32_t>(grain_count_)));
        path_end_ = Eigen::Vector2d(p.position_m(0, k), p.position_m(2, k));
    }
    const Eigen::Vector2d a(launch_.contact_position_m.x(), launch_.contact_position_m.z());
    const Eigen::Vector2d ab = path_end_ - a;
    const double ab2 = ab.squaredNorm();
    const double region2 = rest_region_m_ * rest_region_m_;
    const double gravity = scene_.gravity_m_s2;
    // The wall band is out of the region: a grain sliding round the wall (held up by its friction,
    // v^2/R mu > g) never reaches the crater, and a crater reaching the band is flagged anyway.
    // (At most half the radius: in a container narrower than two bands the middle still counts.)
    const double radius = 0.5 * scene_.bed.diameter_m;
    const double inner = std::max(radius - kWallBandDiameters * scene_.grains.mean_diameter_m(), 0.5 * radius);
    const double inner2 = inner * inner;
    const auto in_region = [&](double x, double z) {
        const Eigen::Vector2d q(x, z);
        if (q.squaredNorm() >= inner2) return false;
        const double u = ab2 > 0.0 ? std::clamp((q - a).dot(ab) / ab2, 0.0, 1.0) : 0.0;
        return (q - a - u * ab).squaredNorm() < region2;
    };
    const double rest2 = scene_.run.rest_grain_speed_m_s * scene_.run.rest_grain_speed_m_s;
    double region_v2 = 0.0, straggler_v2 = 0.0, straggler_r = 0.0;
    std::size_t stragglers = 0;
    // Sleeping grains are at rest: the active block and the large particles hold every speed.
    const std::size_t act = solver_.neighbor_lists().active_count(), ns = solver_.neighbor_lists().small_count();
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (i == act) i = ns;
        if (i >= p.size()) break;
        if (p.id[i] >= grain_count_) continue;  // the projectile
        const auto c = static_cast<Eigen::Index>(i);
        const double v2 = p.velocity_m_s.col(c).squaredNorm();
        if (v2 > vmax2) {
            vmax2 = v2;
            fastest = i;
        }
        if (v2 < rest2) continue;
        const double x = p.position_m(0, c), y = p.position_m(1, c), z = p.position_m(2, c);
        bool matters = in_region(x, z);
        if (!matters && y < 0.0 && gravity > 0.0) {
            const double vx = p.velocity_m_s(0, c), vz = p.velocity_m_s(2, c), rho2 = x * x + z * z;
            // In the wall band and not flying inwards: held against the wall (orbiting it), not in flight.
            const bool held = rho2 >= inner2 && (x * vx + z * vz) > -0.5 * std::sqrt(rho2 * (vx * vx + vz * vz));
            if (!held) {
                // Above the surface: where it comes down to y = 0 in free flight (y down).
                const double vy = p.velocity_m_s(1, c);
                const double t = (-vy + std::sqrt(vy * vy - 2.0 * gravity * y)) / gravity;
                matters = in_region(x + vx * t, z + vz * t);
            }
        }
        if (matters) {
            region_v2 = std::max(region_v2, v2);
        } else {
            ++stragglers;
            straggler_v2 = std::max(straggler_v2, v2);
            straggler_r += std::hypot(x, z);
        }
    }
    status_.max_region_grain_speed_m_s = std::sqrt(region_v2);
    status_.stragglers = stragglers;
    status_.straggler_max_speed_m_s = std::sqrt(straggler_v2);
    status_.straggler_mean_radius_m = stragglers ? straggler_r / static_cast<double>(stragglers) : 0.0;
    if (scene_.run.sleeping) {
        awake_time_s_.push_back(solver_.time_s());
        awake_grains_.push_back(static_cast<double>(solver_.awake_grains()));
        listed_grains_.push_back(static_cast<double>(solver_.neighbor_lists().active_count()));
    }
    status_.max_grain_speed_m_s = std::sqrt(std::max(vmax2, 0.0));
    status_.fastest_grain_position_m = p.position_m.col(static_cast<Eigen::Index>(fastest));
    const bool grains_quiet = status_.max_region_grain_speed_m_s < scene_.run.rest_grain_speed_m_s;
    const bool capped = status_.time_s >= end_time_s_ * (1.0 - 1e-12);

    if (status_.projectile_active) {
        const auto k = static_cast<Eigen::Index>(solver_.index_of(static_cast<std::uint32_t>(grain_count_)));
        const Eigen::Vector3d x = p.position_m.col(k);
        const Eigen::Vector3d v = p.velocity_m_s.col(k);
        const double r = 0.5 * scene_.projectile.diameter_m;
        const double dp = scene_.projectile.diameter_m;
        status_.projectile_position_m = x;
        status_.projectile_speed_m_s = v.norm();
        record_trajectory();
        const double lowest = x.y() + r;  // y of the lowest point (y down)
        // The wall region: the projectile within half a mean grain diameter of the cylinder.
        const bool at_wall =
            std::hypot(x.x(), x.z()) + r >= 0.5 * scene_.bed.diameter_m - 0.5 * scene_.grains.mean_diameter_m();
        if (lowest >= 0.0) status_.contacted = true;
        if (lowest >= 0.0 && grow_live_) grow_live_region(x, lowest);
        if (lowest >= 0.0 && at_wall) status_.reached_wall_in_bed = true;
        const bool at_rest = status_.projectile_speed_m_s < scene_.run.rest_speed_m_s && grains_quiet;
        status_.rest_held_s = at_rest ? status_.rest_held_s + sample_dt_s_ : 0.0;
        const double g = scene_.gravity_m_s2;
        const double apex = v.y() < 0.0 && g > 0.0 ? lowest - v.y() * v.y() / (2.0 * g) : lowest;
        if (status_.contacted && status_.rest_held_s >= scene_.run.rest_hold_s * (1.0 - 1e-12)) {
            status_.projectile_end = ImpactEnd::Rest;
            status_.run_end = ImpactEnd::Rest;
            status_.finished = true;
        } else if (at_wall && lowest < 0.0) {
            park_projectile(ImpactEnd::LeftDomain);
        } else if (status_.contacted && lowest < -rebound_.min_clearance_dp * dp && v.y() < 0.0 &&
                   apex < -rebound_.min_rise_dp * dp) {
            park_projectile(ImpactEnd::Rebounding);
        } else if (capped) {
            status_.projectile_end = ImpactEnd::TimeCap;
            status_.run_end = ImpactEnd::TimeCap;
            status_.finished = true;
        }
    } else {
        // The projectile has gone: the bed runs on until it is quiet.
        status_.rest_held_s = grains_quiet ? status_.rest_held_s + sample_dt_s_ : 0.0;
        if (status_.rest_held_s >= scene_.run.rest_hold_s * (1.0 - 1e-12)) {
            status_.run_end = ImpactEnd::Rest;
            status_.finished = true;
        } else if (capped) {
            status_.run_end = ImpactEnd::TimeCap;
            status_.finished = true;
        }
    }
    const double interval = scene_.output.snapshot_interval_s;
    if (interval > 0.0 && status_.time_s >= next_snapshot_s_ - 0.5 * sample_dt_s_) {
        snapshots_.push_back(grain_field());
        next_snapshot_s_ += interval;
    }
}

Trajectory ImpactRun::trajectory() const
{
    Trajectory t = trajectory_;
    const auto n = static_cast<Eigen::Index>(t.size());
    t.position_m.conservativeResize(3, n);
    t.velocity_m_s.conservativeResize(3, n);
    t.angular_velocity_rad_s.conservativeResize(3, n);
    return t;
}

void ImpactRun::save(StateWriter& out) const
{
    auto* self = const_cast<ImpactRun*>(this);  // the writer only reads
    out.tag(0x494D5043u);  // "IMPC"
    auto grains = static_cast<std::uint64_t>(grain_count_);
    out.value(grains);
    solver_.save_state(out);
    serialize_status(out, self->status_);
    Trajectory t = trajectory();
    serialize_trajectory(out, t);
    out.value(next_snapshot_s_);
    out.vector(awake_time_s_);
    out.vector(awake_grains_);
    out.vector(listed_grains_);
    out.value(self->path_end_(0));
    out.value(self->path_end_(1));
    serialize_live(out, self->live_, self->live_growths_);
    auto count = static_cast<std::uint64_t>(snapshots_.size());
    out.value(count);
    for (GrainField& f : self->snapshots_) serialize_field(out, f);
    out.tag(0x454E4449u);  // "ENDI"
}

void ImpactRun::load(StateReader& in)
{
    in.tag(0x494D5043u);
    std::uint64_t grains = 0;
    in.value(grains);
    if (grains != grain_count_)
        throw InputError("checkpoint holds a run of " + std::to_string(grains) + " grains; this bed has " +
                         std::to_string(grain_count_));
    solver_.load_state(in);
    serialize_status(in, status_);
    serialize_trajectory(in, trajectory_);
    if (trajectory_.position_m.cols() != static_cast<Eigen::Index>(trajectory_.size()) ||
        trajectory_.velocity_m_s.cols() != trajectory_.position_m.cols() ||
        trajectory_.angular_velocity_rad_s.cols() != trajectory_.position_m.cols())
        throw InputError("checkpoint: inconsistent trajectory");
    in.value(next_snapshot_s_);
    in.vector(awake_time_s_);
    in.vector(awake_grains_);
    in.vector(listed_grains_);
    in.value(path_end_(0));
    in.value(path_end_(1));
    serialize_live(in, live_, live_growths_);
    std::uint64_t count = 0;
    in.value(count);
    if (count > in.remaining()) throw InputError("checkpoint: state is truncated");
    snapshots_.assign(static_cast<std::size_t>(count), GrainField{});
    for (GrainField& f : snapshots_) serialize_field(in, f);
    in.tag(0x454E4449u);
}

}  // namespace cratersim::sim
