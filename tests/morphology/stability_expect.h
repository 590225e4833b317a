// SPDX-License-Identifier: MIT
// The stability criterion shared by the unit sweep and the larger physics sweep.
#pragma once

#include <vector>

#include <gtest/gtest.h>

#include "morphology/stability.h"

namespace cratersim::morphology {

/// Away from boundaries: the designed class, unchanged in >= 95 % of variants, margins clear of 0,
/// metrics within 2 % of the analytic values. On boundaries: small margins.
inline void expect_stable(const std::vector<StabilityRow>& rows)
{
    for (const StabilityRow& r : rows) {
        EXPECT_EQ(r.reference, r.expected) << r.name;
        if (r.near_boundary) {
            EXPECT_LT(r.reference_margin, 0.05) << r.name;
            EXPECT_LT(r.margin_median, 0.25) << r.name;
            continue;
        }
        EXPECT_GE(r.fraction_unchanged, 0.95) << r.name << ": " << r.unchanged << " of " << r.variants;
        EXPECT_GT(r.margin_min, 0.25) << r.name;
        for (const double e :
             {r.area_error, r.perimeter_error, r.d_eq_error, r.l_x_error, r.l_z_error, r.depth_error, r.volume_error})
            EXPECT_LT(e, 0.02) << r.name;
    }
}

}  // namespace cratersim::morphology
