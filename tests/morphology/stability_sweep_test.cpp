// SPDX-License-Identifier: MIT
// The larger stability sweep (label physics): 100 perturbed variants per analytic case.
#include <gtest/gtest.h>

#include "morphology/stability.h"
#include "stability_expect.h"

namespace cratersim::morphology {
namespace {

TEST(ShapeStabilityLarge, ClassUnchangedInManyVariants)
{
    StabilityOptions o;
    o.variants = 100;
    expect_stable(run_stability(o));
}

}  // namespace
}  // namespace cratersim::morphology
