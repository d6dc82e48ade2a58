// MVEMCAL_DEMAND, the broken-invariant tier: it aborts with the condition, the file and the
// line in every build (this test runs in the release and sanitizer builds, both NDEBUG), and
// a condition that holds costs nothing else.

#include "model/common/demand.h"

#include <gtest/gtest.h>

namespace mvemcal {
namespace {

int Half(int even) {
  MVEMCAL_DEMAND(even % 2 == 0 && "Half: an even number");
  return even / 2;
}

TEST(Demand, AHoldingConditionPassesThrough) { EXPECT_EQ(Half(8), 4); }

TEST(DemandDeathTest, ABrokenInvariantAbortsWithItsConditionAndPlace) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(Half(3),
               "mvemcal: internal error at .*demand_test.cc:13 in Half\\(\\): 'even % 2 == 0 "
               "&& \"Half: an even number\"' failed");
}

}  // namespace
}  // namespace mvemcal
