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

// Each bed settles for minutes (the dense one about 5 on 2 shared cores, the loose and medium
// ones several times longer), so all three run with the long label (`scripts/test --long`), not
// in CI's time; tests/sim/CMakeLists.txt builds this file for that label only.
TEST(BedPhi, Loose0559) { expect_phi(0.559); }
TEST(BedPhi, Medium0590) { expect_phi(0.590); }
TEST(BedPhi, Dense0638) { expect_phi(0.638); }

}  // namespace
}  // namespace cratersim::sim
