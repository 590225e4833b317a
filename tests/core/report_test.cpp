// SPDX-License-Identifier: MIT
// Report trees: read-only iteration in insertion order and appending one report to another.
#include <gtest/gtest.h>

#include "core/report.h"

namespace cratersim {
namespace {

TEST(Report, EntriesKeepInsertionOrderAndTypes)
{
    Report r;
    r.add("b_m", 2.5).add("a_count", 3).add("name", "sand");
    r.child("sub").add("x_m", 1.0);
    const auto& e = r.entries();
    ASSERT_EQ(e.size(), 4u);
    EXPECT_EQ(e[0].first, "b_m");
    EXPECT_EQ(std::get<double>(e[0].second), 2.5);
    EXPECT_EQ(std::get<std::int64_t>(e[1].second), 3);
    EXPECT_EQ(std::get<std::string>(e[2].second), "sand");
    const auto& sub = std::get<std::unique_ptr<Report>>(e[3].second);
    ASSERT_EQ(sub->entries().size(), 1u);
    EXPECT_EQ(sub->entries()[0].first, "x_m");
}

TEST(Report, AppendMovesEntriesToTheEnd)
{
    Report r;
    r.add("first", 1);
    Report other;
    other.add("second", 2);
    other.child("third").add("x", true);
    r.append(std::move(other));
    EXPECT_EQ(r.to_json(), "{\n  \"first\": 1,\n  \"second\": 2,\n  \"third\": {\n    \"x\": true\n  }\n}\n");
}

}  // namespace
}  // namespace cratersim
