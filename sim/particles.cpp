// SPDX-License-Identifier: MIT
// Particle store: insertion, reordering, conversion to and from the grain-field value type.
#include "sim/particles.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>

#include "core/check.h"
#include "core/errors.h"

namespace cratersim::sim {

namespace {

/// Calls f(column of a, the same column of b) for every per-particle column.
template <class F>
void for_each_column(Particles& a, Particles& b, F&& f)
{
    f(a.position_m, b.position_m);
    f(a.velocity_m_s, b.velocity_m_s);
    f(a.angular_velocity_rad_s, b.angular_velocity_rad_s);
    f(a.force_n, b.force_n);
    f(a.torque_n_m, b.torque_n_m);
    f(a.sleep_force_n, b.sleep_force_n);
    f(a.wake_impulse_n_s, b.wake_impulse_n_s);
    f(a.quiet_anchor_m, b.quiet_anchor_m);
    f(a.radius_m, b.radius_m);
    f(a.mass_kg, b.mass_kg);
    f(a.inv_mass_1_kg, b.inv_mass_1_kg);
    f(a.inv_inertia_1_kg_m2, b.inv_inertia_1_kg_m2);
    f(a.type, b.type);
    f(a.id, b.id);
    f(a.asleep, b.asleep);
    f(a.quiet_steps, b.quiet_steps);
}

template <class T>
void permute_column(std::vector<T>& v, const std::vector<ParticleIndex>& order, std::vector<T>& scratch, bool parallel,
                    int threads)
{
    scratch.resize(v.size());
    const auto n = static_cast<std::int64_t>(order.size());
#pragma omp parallel for if (parallel) num_threads(threads) schedule(static)
    for (std::int64_t k = 0; k < n; ++k) scratch[static_cast<std::size_t>(k)] = v[order[static_cast<std::size_t>(k)]];
    v.swap(scratch);
}

void permute_column(Eigen::Matrix3Xd& m, const std::vector<ParticleIndex>& order, Eigen::Matrix3Xd& scratch,
                    bool parallel, int threads)
{
    if (scratch.cols() != m.cols()) scratch.resize(3, m.cols());
    const auto n = static_cast<std::int64_t>(order.size());
    const double* from = m.data();
    double* to = scratch.data();
#pragma omp parallel for if (parallel) num_threads(threads) schedule(static)
    for (std::int64_t k = 0; k < n; ++k) {
        const std::size_t o = order[static_cast<std::size_t>(k)];
        for (int d = 0; d < 3; ++d) to[3 * k + d] = from[3 * o + d];
    }
    m.swap(scratch);
}

}  // namespace

void Particles::append(const std::vector<Sphere>& spheres)
{
    const std::size_t n0 = size();
    const std::size_t n = n0 + spheres.size();
    const auto cols = static_cast<Eigen::Index>(n);
    for (Eigen::Matrix3Xd* m : {&position_m, &velocity_m_s, &angular_velocity_rad_s, &force_n, &torque_n_m,
                                &sleep_force_n, &wake_impulse_n_s, &quiet_anchor_m})
        m->conservativeResize(3, cols);
    radius_m.resize(n);
    mass_kg.resize(n);
    inv_mass_1_kg.resize(n);
    inv_inertia_1_kg_m2.resize(n);
    type.resize(n);
    id.resize(n);
    asleep.resize(n, 0);
    quiet_steps.resize(n, 0);
    for (std::size_t k = 0; k < spheres.size(); ++k) {
        const Sphere& s = spheres[k];
        // Grain fields are validated when read (io::read_run_file), densities with the scene.
        CRATERSIM_CHECK(s.radius_m > 0.0 && s.density_kg_m3 > 0.0, "particle radius and density must be positive");
        const std::size_t i = n0 + k;
        const auto c = static_cast<Eigen::Index>(i);
        position_m.col(c) = s.position_m;
        velocity_m_s.col(c) = s.fixed ? Eigen::Vector3d::Zero() : s.velocity_m_s;
        angular_velocity_rad_s.col(c) = s.fixed ? Eigen::Vector3d::Zero() : s.angular_velocity_rad_s;
        force_n.col(c).setZero();
        torque_n_m.col(c).setZero();
        sleep_force_n.col(c).setZero();
        wake_impulse_n_s.col(c).setZero();
        quiet_anchor_m.col(c) = s.position_m;
        const double r = s.radius_m;
        const double m = s.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
        radius_m[i] = r;
        mass_kg[i] = m;
        inv_mass_1_kg[i] = s.fixed ? 0.0 : 1.0 / m;
        inv_inertia_1_kg_m2[i] = s.fixed ? 0.0 : 1.0 / (0.4 * m * r * r);
        type[i] = s.type;
        id[i] = static_cast<std::uint32_t>(i);
    }
}

std::uint32_t Particles::add(const Sphere& sphere)
{
    append({sphere});
    return static_cast<std::uint32_t>(size() - 1);
}

void Particles::permute(const std::vector<ParticleIndex>& order, Particles& s, int threads)
{
    // Below a few thousand particles a thread team costs more than the copies.
    const bool par = threads > 1 && order.size() >= 4096;
    for_each_column(*this, s,
                    [&](auto& column, auto& scratch) { permute_column(column, order, scratch, par, threads); });
}

namespace {

// rearrange(): the sources of the changed slots are copied out first (a slot may be both a
// source and a destination), then written to their destinations.
template <class T>
void rearrange_column(std::vector<T>& v, const std::vector<ParticleIndex>& order,
                      const std::vector<std::pair<ParticleIndex, ParticleIndex>>& moves, std::vector<T>& scratch)
{
    scratch.resize(order.size() + moves.size());
    for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = v[order[k]];
    for (std::size_t m = 0; m < moves.size(); ++m) scratch[order.size() + m] = v[moves[m].second];
    for (std::size_t k = 0; k < order.size(); ++k) v[k] = scratch[k];
    for (std::size_t m = 0; m < moves.size(); ++m) v[moves[m].first] = scratch[order.size() + m];
}

void rearrange_column(Eigen::Matrix3Xd& a, const std::vector<ParticleIndex>& order,
                      const std::vector<std::pair<ParticleIndex, ParticleIndex>>& moves, Eigen::Matrix3Xd& scratch)
{
    const auto need = static_cast<Eigen::Index>(order.size() + moves.size());
    if (scratch.cols() < need) scratch.resize(3, std::max<Eigen::Index>(need, a.cols()));
    for (std::size_t k = 0; k < order.size(); ++k) scratch.col(static_cast<Eigen::Index>(k)) = a.col(order[k]);
    for (std::size_t m = 0; m < moves.size(); ++m)
        scratch.col(static_cast<Eigen::Index>(order.size() + m)) = a.col(moves[m].second);
    for (std::size_t k = 0; k < order.size(); ++k)
        a.col(static_cast<Eigen::Index>(k)) = scratch.col(static_cast<Eigen::Index>(k));
    for (std::size_t m = 0; m < moves.size(); ++m)
        a.col(moves[m].first) = scratch.col(static_cast<Eigen::Index>(order.size() + m));
}

}  // namespace

void Particles::rearrange(const std::vector<ParticleIndex>& order,
                          const std::vector<std::pair<ParticleIndex, ParticleIndex>>& moves, Particles& s)
{
    for_each_column(*this, s, [&](auto& column, auto& scratch) { rearrange_column(column, order, moves, scratch); });
}

double Particles::kinetic_energy_j() const
{
    constexpr std::size_t kBlock = 4096;
    const std::size_t n = size();
    double total = 0.0;
    for (std::size_t b = 0; b < n; b += kBlock) {
        double sum = 0.0;
        for (std::size_t i = b; i < std::min(n, b + kBlock); ++i) {
            const auto c = static_cast<Eigen::Index>(i);
            if (fixed(i)) continue;  // at rest by definition (and 1/I is 0)
            sum += 0.5 * mass_kg[i] * velocity_m_s.col(c).squaredNorm() +
                   0.5 / inv_inertia_1_kg_m2[i] * angular_velocity_rad_s.col(c).squaredNorm();
        }
        total += sum;
    }
    return total;
}

GrainField to_grain_field(const Particles& p, const std::vector<std::string>& type_names, double time_s)
{
    GrainField f;
    f.resize(p.size());
    f.time_s = time_s;
    std::vector<int> material_of_type(256, -1);
    for (std::size_t i = 0; i < p.size(); ++i) {
        const TypeId t = p.type[i];
        if (material_of_type[t] < 0) {
            material_of_type[t] = static_cast<int>(f.material_names.size());
            f.material_names.push_back(t < type_names.size() ? type_names[t] : "type" + std::to_string(t));
        }
    }
    // Output in id order, so that a field does not depend on the solver's internal sorting.
    std::vector<std::size_t> by_id(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.id[i] >= p.size()) throw InputError("particle ids must be 0..n-1");
        by_id[p.id[i]] = i;
    }
    for (std::size_t k = 0; k < p.size(); ++k) {
        const auto i = static_cast<Eigen::Index>(by_id[k]);
        const auto c = static_cast<Eigen::Index>(k);
        f.position_m.col(c) = p.position_m.col(i);
        f.velocity_m_s.col(c) = p.velocity_m_s.col(i);
        f.angular_velocity_rad_s.col(c) = p.angular_velocity_rad_s.col(i);
        f.radius_m(c) = p.radius_m[by_id[k]];
        f.material_id[k] = static_cast<std::uint8_t>(material_of_type[p.type[by_id[k]]]);
    }
    return f;
}

Particles from_grain_field(const GrainField& field, const std::vector<double>& density_by_material,
                           const std::vector<TypeId>& type_by_material)
{
    std::vector<Sphere> spheres(field.size());
    for (std::size_t k = 0; k < field.size(); ++k) {
        const std::uint8_t m = field.material_id[k];
        if (m >= density_by_material.size() || m >= type_by_material.size())
            throw InputError("grain field material id " + std::to_string(m) + " has no density or type");
        const auto c = static_cast<Eigen::Index>(k);
        spheres[k] = Sphere{field.position_m.col(c), field.velocity_m_s.col(c), field.angular_velocity_rad_s.col(c),
                            field.radius_m(c),       density_by_material[m],    type_by_material[m]};
    }
    Particles p;
    p.append(spheres);
    return p;
}

}  // namespace cratersim::sim
