// SPDX-License-Identifier: MIT
// No allocation inside the time step: counts calls of the global operator new during steps of a
// settled bed (after the lists reached their size).
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "sim/bed.h"
#include "sim/solver.h"
#include "sim_test_util.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n)
{
    if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cratersim::sim {
namespace {

long allocations_during(Solver& s, std::uint64_t steps)
{
    g_allocations = 0;
    g_counting = true;
    s.step(steps);
    g_counting = false;
    return g_allocations.load();
}

TEST(Solver, StepOfSettledBedDoesNotAllocate)
{
    SolverConfig c = test::basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 5e-6);
    c.gravity_m_s2 = Eigen::Vector3d(0, 9.81, 0);
    c.threads = 2;
    c.walls.push_back(Wall::plane(Eigen::Vector3d(0, 0.01, 0), -Eigen::Vector3d::UnitY(), 1));
    c.walls.push_back(Wall::cylinder(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY(), 0.008, 1));
    PackingSpec ps{0.008, 0.01, 60, {2.1e-3, 2.5e-3, 2.9e-3}, {1, 4, 1}, 2600, 0, 3, 1.02};
    Particles p;
    p.append(lattice_packing(ps));
    Solver s(c, p);
    settle(s, 1e-10, 0.5);
    s.step(200);
    EXPECT_EQ(allocations_during(s, 500), 0);
}

TEST(Solver, NeighborRebuildsDoNotAllocateOnceSized)
{
    // A cluster drifting as a whole: rebuilds every skin/2, same lists every time.
    SolverConfig c = test::basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 2e-6);
    c.threads = 2;
    PackingSpec ps{0.008, 0.01, 60, {2.1e-3, 2.5e-3, 2.9e-3}, {1, 4, 1}, 2600, 0, 3, 1.02};
    Particles p;
    p.append(lattice_packing(ps));
    for (Eigen::Index i = 0; i < p.velocity_m_s.cols(); ++i) p.velocity_m_s.col(i) = Eigen::Vector3d(5, 0, 0);
    Solver s(c, p);
    s.step(200);
    const auto before = s.stats().full_rebuilds;
    EXPECT_EQ(allocations_during(s, 500), 0);
    EXPECT_GT(s.stats().full_rebuilds, before + 10);
}

}  // namespace
}  // namespace cratersim::sim
