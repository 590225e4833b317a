// SPDX-License-Identifier: MIT
// Beds that cannot fit in memory are refused before any work, with the numbers.
#include <string>

#include <gtest/gtest.h>

#include "core/capacity.h"
#include "core/errors.h"
#include "core/scene.h"

namespace cratersim {
namespace {

constexpr std::uint64_t kGiB = 1ull << 30;

std::string refusal(const Scene& s, std::uint64_t memory)
{
    try {
        check_bed_fits(s, "scene.toml", memory);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(Capacity, DefaultSceneFitsInAGigabyte)
{
    const Scene s = load_default_scene();
    EXPECT_EQ(refusal(s, kGiB), "");
    const MemoryNeed need = bed_memory_need(s);
    EXPECT_NEAR(need.grains, derive(s).expected_grain_count, 1e-6);
    EXPECT_EQ(need.bytes, need.grains * kBedBytesPerGrain);
}

TEST(Capacity, AKilometreBedIsRefusedWithWhatItNeeds)
{
    Scene s = load_default_scene();
    s.bed.diameter_m = 2.0;  // ~1e7 grains, ~30 GiB
    const std::string msg = refusal(s, kGiB);
    EXPECT_EQ(msg.rfind("scene.toml: bed.diameter_m = 2, bed.height_m = ", 0), 0u) << msg;
    EXPECT_NE(msg.find("GiB of memory"), std::string::npos) << msg;
    EXPECT_NE(msg.find("this machine has 1 GiB"), std::string::npos) << msg;
    EXPECT_EQ(refusal(s, 1024 * kGiB), "");
}

TEST(Capacity, MoreGrainsThanAnIndexCountsAreRefusedEverywhere)
{
    Scene s = load_default_scene();
    s.bed.diameter_m = 1e9;  // 6e24 grains
    const std::string msg = refusal(s, ~std::uint64_t{0});
    EXPECT_NE(msg.find("a grain index can count"), std::string::npos) << msg;
}

TEST(Capacity, ThisMachineHasMemory) { EXPECT_GT(available_memory_bytes(), 64u << 20); }

}  // namespace
}  // namespace cratersim
