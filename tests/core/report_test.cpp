// SPDX-License-Identifier: MIT
// Report trees: JSON must be valid and exact, numbers round-trip, entries iterate in order.
#include <cmath>
#include <cstdlib>
#include <limits>

#include <gtest/gtest.h>

#include "core/format.h"
#include "core/report.h"

namespace cratersim {
namespace {

TEST(Report, JsonIsExactAndEscaped)
{
    Report r;
    r.add("area_m2", 0.1);
    r.add("count", 3);
    r.add("ok", true);
    r.add("name", "a \"b\"\\\n");
    r.add("v_m_s", std::vector<double>{1.5, -2e-6});
    r.add("bad", std::numeric_limits<double>::quiet_NaN());
    r.child("sub").add("x_m", 2.0);
    r.child("empty");
    EXPECT_EQ(r.to_json(),
              "{\n  \"area_m2\": 0.1,\n  \"count\": 3,\n  \"ok\": true,\n  \"name\": \"a \\\"b\\\"\\\\\\n\",\n"
              "  \"v_m_s\": [1.5, -2e-06],\n  \"bad\": null,\n  \"sub\": {\n    \"x_m\": 2\n  },\n"
              "  \"empty\": {}\n}\n");
}

TEST(Format, ShortestRoundTrip)
{
    for (double v : {0.1, 2e-6, 1.0 / 3.0, 6.02214076e23, -0.0, 5e-324}) {
        const std::string s = format_number(v);
        EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
    }
    EXPECT_EQ(format_number(0.1), "0.1");
    EXPECT_EQ(format_number(std::numeric_limits<double>::infinity()), "inf");
}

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
