// SPDX-License-Identifier: MIT
// Golden results: two runs recorded under tests/data/golden/ (program version, git hash, date and
// the tolerance in the file), compared particle by particle. A change that moves results, even by
// round-off, fails here, and its author regenerates the files on purpose and commits them with a
// message that says why the results moved:
//
//     CRATERSIM_REGENERATE_GOLDEN=1 ctest --preset release -R Golden
//
// (writes the files into the source tree; review `git diff tests/data/golden` before committing).
// The tolerance is 0 (bit for bit): results are bit-identical for any thread count and CPU path
// on the supported platform (Debian 12, GCC 12, x86-64), so any difference is a change.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/version.h"
#include "sim/bed.h"
#include "sim/solver.h"
#include "sim_test_util.h"

namespace cratersim::sim {
namespace {

using Eigen::Vector3d;
using test::basic_config;
using test::grain;

/// One particle's state, by id.
struct Row {
    std::uint32_t id = 0;
    double v[9] = {};  // x, y, z, vx, vy, vz, wx, wy, wz
};

struct Golden {
    std::string header;  // the comment lines
    double position_tolerance_m = 0.0, velocity_tolerance_m_s = 0.0;
    std::uint64_t steps = 0;
    std::vector<Row> rows;
};

std::vector<Row> rows_of(const Particles& p)
{
    std::vector<Row> rows(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        const auto c = static_cast<Eigen::Index>(i);
        Row& r = rows[i];
        r.id = p.id[i];
        for (int d = 0; d < 3; ++d) {
            r.v[d] = p.position_m(d, c);
            r.v[3 + d] = p.velocity_m_s(d, c);
            r.v[6 + d] = p.angular_velocity_rad_s(d, c);
        }
    }
    std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.id < b.id; });
    return rows;
}

std::string golden_path(const std::string& name)
{
    return std::string(CRATERSIM_TEST_DATA_DIR) + "/golden/" + name + ".txt";
}

void write_golden(const std::string& name, const std::string& what, std::uint64_t steps, const std::vector<Row>& rows)
{
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char date[32];
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    std::ofstream out(golden_path(name));
    ASSERT_TRUE(out) << "cannot write " << golden_path(name);
    out << "# cratersim golden result: " << what << "\n";
    out << "# recorded by cratersim " << kVersion << " (" << kGitHash << ") on " << date << "\n";
    out << "# compared by tests/sim/golden_test.cpp; regenerate on purpose with CRATERSIM_REGENERATE_GOLDEN=1\n";
    out << "position_tolerance_m = 0\nvelocity_tolerance_m_s = 0\n";
    out << "steps = " << steps << "\n";
    out << "# id x_m y_m z_m vx_m_s vy_m_s vz_m_s wx_rad_s wy_rad_s wz_rad_s\n";
    char b[40];
    for (const Row& r : rows) {
        out << r.id;
        for (double v : r.v) {
            std::snprintf(b, sizeof b, " %.17g", v);  // round-trips exactly
            out << b;
        }
        out << "\n";
    }
}

Golden read_golden(const std::string& name)
{
    Golden g;
    std::ifstream in(golden_path(name));
    if (!in) throw std::runtime_error("cannot read " + golden_path(name));
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        if (line[0] == '#') {
            g.header += line + "\n";
            continue;
        }
        std::istringstream s(line);
        if (line.find('=') != std::string::npos) {
            std::string key, eq;
            s >> key >> eq;
            if (key == "position_tolerance_m") s >> g.position_tolerance_m;
            if (key == "velocity_tolerance_m_s") s >> g.velocity_tolerance_m_s;
            if (key == "steps") s >> g.steps;
            continue;
        }
        Row r;
        s >> r.id;
        for (double& v : r.v) s >> v;
        if (!s) throw std::runtime_error(golden_path(name) + ": bad row: " + line);
        g.rows.push_back(r);
    }
    return g;
}

/// Regenerates (CRATERSIM_REGENERATE_GOLDEN set) or compares the state after `steps`.
void check_golden(const std::string& name, const std::string& what, std::uint64_t steps, const Particles& p)
{
    const std::vector<Row> rows = rows_of(p);
    if (const char* env = std::getenv("CRATERSIM_REGENERATE_GOLDEN"); env != nullptr && *env != '\0' && *env != '0') {
        write_golden(name, what, steps, rows);
        GTEST_SKIP() << "regenerated " << golden_path(name) << ": review the diff and commit it";
    }
    const Golden g = read_golden(name);
    ASSERT_EQ(g.steps, steps) << golden_path(name);
    ASSERT_EQ(g.rows.size(), rows.size()) << golden_path(name);
    double dx = 0.0, dv = 0.0;
    std::uint32_t worst = 0;
    for (std::size_t k = 0; k < rows.size(); ++k) {
        ASSERT_EQ(g.rows[k].id, rows[k].id);
        for (int d = 0; d < 3; ++d) {
            const double e = std::abs(g.rows[k].v[d] - rows[k].v[d]);
            if (e > dx) worst = rows[k].id;
            dx = std::max(dx, e);
        }
        for (int d = 3; d < 9; ++d) {
            const double scale = d < 6 ? 1.0 : p.radius_m[0];  // angular velocity as |omega| r
            dv = std::max(dv, std::abs(g.rows[k].v[d] - rows[k].v[d]) * scale);
        }
    }
    EXPECT_LE(dx, g.position_tolerance_m)
        << "positions moved from " << golden_path(name) << " by up to " << dx << " m (particle " << worst << ")\n"
        << g.header
        << "If the change of results is intended, regenerate with CRATERSIM_REGENERATE_GOLDEN=1 and say why in the "
           "commit.";
    EXPECT_LE(dv, g.velocity_tolerance_m_s)
        << "velocities moved from " << golden_path(name) << " by up to " << dv << " m/s";
}

/// A number in [-1, 1) from an integer hash (the same bits everywhere: no std distributions).
double hashed_unit(std::uint64_t k)
{
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    k *= 0xc4ceb9fe1a85ec53ULL;
    k ^= k >> 33;
    return static_cast<double>(k >> 11) * 0x1.0p-52 - 1.0;
}

TEST(Golden, TwoSphereObliqueCollisionWithSpin)
{
    // Two 2.5 mm sand grains meeting at 1 m/s, 0.8 mm off centre, one spinning: normal,
    // tangential (sticking then sliding) and rolling (EPSD2) laws all act; run past separation.
    SolverConfig c = basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 1e-7);
    Particles p;
    p.append({grain({0, 0, 0}, {0.5, 0, 0}, 1.25e-3, {0, 0, 300}), grain({2.6e-3, 0.8e-3, 0}, {-0.5, 0, 0}, 1.25e-3)});
    Solver s(c, p);
    const std::uint64_t steps = 3000;  // contact ~ 0.1 ms: done after about 1500
    s.step(steps);
    check_golden("two_sphere_collision", "two 2.5 mm grains, 1 m/s oblique with spin, EPSD2, dt 1e-7 s", steps,
                 s.particles());
}

TEST(Golden, FourHundredGrainsTwoHundredSteps)
{
    // 400 grains of three sizes on a lattice in a 12 mm cylinder with a floor, under gravity,
    // thrown at up to 1 m/s in hashed directions: collisions with each other and the walls.
    PackingSpec ps{0.012, 0.012, 400, {2.1e-3, 2.5e-3, 2.9e-3}, {1, 4, 1}, 2600, 0, 7, 1.02};
    std::vector<Sphere> g = lattice_packing(ps);
    for (std::size_t i = 0; i < g.size(); ++i)
        g[i].velocity_m_s = Vector3d(hashed_unit(3 * i), hashed_unit(3 * i + 1), hashed_unit(3 * i + 2));
    Particles p;
    p.append(g);
    SolverConfig c = basic_config(0.6, 0.5, 0.3, RollingModel::Epsd2, 5e-6);
    c.gravity_m_s2 = Vector3d(0, 9.81, 0);
    c.walls.push_back(Wall::plane(Vector3d(0, 0.012, 0), -Vector3d::UnitY(), 1));
    c.walls.push_back(Wall::cylinder(Vector3d::Zero(), Vector3d::UnitY(), 0.012, 1));
    Solver s(c, p);
    const std::uint64_t steps = 200;
    s.step(steps);
    EXPECT_GT(s.stats().full_rebuilds, 1u);  // grains moved through the lists
    check_golden("grains400_200_steps", "400 grains thrown in a 12 mm cylinder, gravity, EPSD2, dt 5e-6 s", steps,
                 s.particles());
}

}  // namespace
}  // namespace cratersim::sim
