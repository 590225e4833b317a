// SPDX-License-Identifier: MIT
// Invariant checks: a failed CRATERSIM_CHECK throws LogicError (a bug: exit 1), not InputError
// (bad input: exit 2), naming the file, line, condition and message; CRATERSIM_DCHECK is checked
// only without NDEBUG and, in a release build, does not evaluate its condition.
#include <string>

#include <gtest/gtest.h>

#include "core/check.h"

namespace cratersim {
namespace {

TEST(Check, FailedCheckIsALogicErrorWithWhereAndWhat)
{
    const int lists = 3, rows = 2;
    try {
        CRATERSIM_CHECK(lists == rows, "every row has a list");
        FAIL() << "no throw";
    } catch (const InputError&) {
        FAIL() << "a broken invariant is not bad input";
    } catch (const LogicError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("check_test.cpp:"), std::string::npos) << m;
        EXPECT_NE(m.find("lists == rows"), std::string::npos) << m;
        EXPECT_NE(m.find("every row has a list"), std::string::npos) << m;
    }
    EXPECT_NO_THROW(CRATERSIM_CHECK(lists > rows, ""));
}

TEST(Check, DebugCheckOnlyWithoutNdebug)
{
    int evaluated = 0;
    const auto cond = [&] {
        ++evaluated;
        return false;
    };
#ifdef NDEBUG
    EXPECT_NO_THROW(CRATERSIM_DCHECK(cond(), "not evaluated"));
    EXPECT_EQ(evaluated, 0);
#else
    EXPECT_THROW(CRATERSIM_DCHECK(cond(), "evaluated"), LogicError);
    EXPECT_EQ(evaluated, 1);
#endif
}

}  // namespace
}  // namespace cratersim
