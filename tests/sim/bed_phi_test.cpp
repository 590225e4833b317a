// SPDX-License-Identifier: MIT
// The paper's three packing fractions (0.559, 0.590, 0.638) asked for in the scene, on a small bed
// (50 mm x 30 mm, ~3500 grains, the calibration's size) with another seed than the calibration's:
// the friction comes from the shipped table and the phi obtained must be within 0.005.
#include <gtest/gtest.h>

#include <string>

#include "core/scene.h"
#include "sim/bed_prep.h"

namespace cratersim::sim {
namespace {

void expect_phi(double target)
{
    const Scene s =
        load_scene_text("[bed]\ndiameter_m = 0.05\nheight_m = 0.03\npacking_fraction = " + std::to_string(target) +
                            "\n[run]\nseed = 2\n[output]\npath = \"x.h5\"\n",
                        "phi.toml");
    const BedProtocol p = resolve_bed_protocol(s, load_packing_calibration());
    EXPECT_TRUE(p.friction_from_calibration);
    const PreparedBed b = prepare_bed(s, p);
    EXPECT_TRUE(b.settled);
    EXPECT_NEAR(b.measurement.phi, target, 0.005) << "settling friction " << p.settling_friction;
    ::testing::Test::RecordProperty("phi", std::to_string(b.measurement.phi));
    ::testing::Test::RecordProperty("settling_friction", std::to_string(p.settling_friction));
}

// The dense bed settles in minutes and runs with the physics label (CI); the loose and medium
// beds, whose frictional settling takes several times longer, run with the long label
// (`scripts/test --long`). tests/sim/CMakeLists.txt builds this file once for each.
#ifdef CRATERSIM_BED_PHI_LONG
TEST(BedPhi, Loose0559) { expect_phi(0.559); }
TEST(BedPhi, Medium0590) { expect_phi(0.590); }
#else
TEST(BedPhi, Dense0638) { expect_phi(0.638); }
#endif

}  // namespace
}  // namespace cratersim::sim
