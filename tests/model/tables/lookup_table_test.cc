// Lookup tables: exact at nodes, linear between, clamped outside (or linear extrapolation on
// request), and exact derivatives through ceres::Jet in both the input and the cell values.

#include "model/tables/lookup_table.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "common/test_util.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Near;

const std::vector<double> kNodes = {0.0, 1.0, 3.0, 7.0};
const std::vector<double> kValues = {2.0, -1.0, 5.0, 4.0};

TEST(Table1D, ExactAtNodes) {
  const Table1D t(kNodes, kValues);
  for (size_t i = 0; i < kNodes.size(); ++i) EXPECT_EQ(t(kNodes[i]), kValues[i]);
}

TEST(Table1D, LinearBetweenNodes) {
  const Table1D t(kNodes, kValues);
  // Between 1 and 3 the segment goes from -1 to 5: slope 3, so at 2.5 it is -1 + 1.5 * 3 = 3.5.
  EXPECT_TRUE(Near(t(2.5), 3.5, 1e-15));
  // Between 3 and 7 from 5 to 4: at 4 it is 5 - 1/4 = 4.75.
  EXPECT_TRUE(Near(t(4.0), 4.75, 1e-15));
}

TEST(Table1D, ClampedOutside) {
  const Table1D t(kNodes, kValues);
  EXPECT_EQ(t(-10.0), 2.0);
  EXPECT_EQ(t(100.0), 4.0);
}

TEST(Table1D, LinearExtrapolationOnRequest) {
  const Table1D t(kNodes, kValues, Extrapolation::kLinear);
  EXPECT_TRUE(Near(t(-1.0), 5.0, 1e-15));  // first segment slope -3: 2 + 3
  EXPECT_TRUE(Near(t(11.0), 3.0, 1e-15));  // last segment slope -1/4: 4 - 1
}

TEST(Table1D, DerivativeInInputIsTheSegmentSlope) {
  using J = ceres::Jet<double, 1>;
  const Table1D t(kNodes, kValues);
  EXPECT_TRUE(Near(t(J(2.0, 0)).v[0], 3.0, 1e-15));
  EXPECT_TRUE(Near(t(J(5.0, 0)).v[0], -0.25, 1e-15));
  EXPECT_EQ(t(J(-3.0, 0)).v[0], 0.0);  // clamped: no slope
  EXPECT_EQ(t(J(9.0, 0)).v[0], 0.0);
}

TEST(Table1D, DerivativeInCellsIsTheInterpolationWeight) {
  using J = ceres::Jet<double, 4>;
  std::vector<J> cells;
  for (int i = 0; i < 4; ++i) cells.push_back(J(kValues[i], i));
  // x = 2.5 lies at weight 0.75 between nodes 1 (index 1) and 3 (index 2).
  const J y = Interpolate1D(kNodes.data(), 4, cells.data(), 2.5);
  EXPECT_TRUE(Near(y.a, 3.5, 1e-15));
  EXPECT_TRUE(Near(y.v[0], 0.0, 0, 1e-15));
  EXPECT_TRUE(Near(y.v[1], 0.25, 1e-15));
  EXPECT_TRUE(Near(y.v[2], 0.75, 1e-15));
  EXPECT_TRUE(Near(y.v[3], 0.0, 0, 1e-15));
  // Clamped below: all weight on the first cell.
  const J below = Interpolate1D(kNodes.data(), 4, cells.data(), -1.0);
  EXPECT_EQ(below.v[0], 1.0);
  EXPECT_EQ(below.v[1], 0.0);
}

TEST(Table1D, RejectsBadAxes) {
  EXPECT_THROW(Table1D({1.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(Table1D({1.0, 1.0}, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(Table1D({1.0, 2.0}, {1.0}), std::invalid_argument);
}

// A bilinear function a + b x + c y + d x y is reproduced exactly by bilinear interpolation.
double Bilinear(double x, double y) { return 1.5 - 2.0 * x + 0.5 * y + 0.25 * x * y; }

Table2D MakeBilinearTable() {
  const std::vector<double> xs = {0.0, 2.0, 5.0};
  const std::vector<double> ys = {-1.0, 1.0, 4.0, 6.0};
  std::vector<double> values;
  for (double x : xs) {
    for (double y : ys) values.push_back(Bilinear(x, y));
  }
  return Table2D(xs, ys, values);
}

// NaN compares false with every node, so a binary search for it ran off the table's end (an
// out-of-bounds read that a scenario whose speed reached 0 triggered). It now stays in the
// first segment and the value is NaN, under either extrapolation, in 1-D and 2-D, for
// doubles and Jets.
TEST(Table1D, NaNStaysInsideTheTableAndGivesNaN) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const table_internal::Bracket b = table_internal::Locate(kNodes.data(), 4, nan);
  EXPECT_GE(b.index, 0);
  EXPECT_LE(b.index, 2);
  for (Extrapolation e : {Extrapolation::kClamp, Extrapolation::kLinear}) {
    EXPECT_TRUE(std::isnan(Table1D(kNodes, kValues, e)(nan)));
    const Table2D t2({0.0, 1.0, 2.0}, {0.0, 1.0}, {0, 1, 2, 3, 4, 5}, e);
    EXPECT_TRUE(std::isnan(t2(nan, 0.5)));
    EXPECT_TRUE(std::isnan(t2(0.5, nan)));
    const ceres::Jet<double, 1> jet = Table1D(kNodes, kValues, e)(ceres::Jet<double, 1>(nan, 0));
    EXPECT_TRUE(std::isnan(jet.a));
  }
}

TEST(Table2D, ExactAtNodesAndForBilinearFunctions) {
  const Table2D t = MakeBilinearTable();
  for (double x : t.xs()) {
    for (double y : t.ys()) EXPECT_EQ(t(x, y), Bilinear(x, y));
  }
  for (double x : {0.3, 1.7, 2.5, 4.9}) {
    for (double y : {-0.5, 0.0, 2.2, 5.5}) {
      EXPECT_TRUE(Near(t(x, y), Bilinear(x, y), 1e-14, 1e-14)) << x << ", " << y;
    }
  }
}

TEST(Table2D, ClampedOutsideEdgesAndCorners) {
  const Table2D t = MakeBilinearTable();
  EXPECT_TRUE(Near(t(-3.0, 2.0), Bilinear(0.0, 2.0), 1e-14));
  EXPECT_TRUE(Near(t(9.0, 2.0), Bilinear(5.0, 2.0), 1e-14));
  EXPECT_TRUE(Near(t(1.0, -9.0), Bilinear(1.0, -1.0), 1e-14));
  EXPECT_TRUE(Near(t(9.0, 9.0), Bilinear(5.0, 6.0), 1e-14));
}

TEST(Table2D, DerivativesInInputsAndCells) {
  using J = ceres::Jet<double, 2>;
  const Table2D t = MakeBilinearTable();
  // d/dx = -2 + 0.25 y, d/dy = 0.5 + 0.25 x, exactly, inside the table.
  const J y = t(J(1.0, 0), J(2.0, 1));
  EXPECT_TRUE(Near(y.v[0], -2.0 + 0.25 * 2.0, 1e-14));
  EXPECT_TRUE(Near(y.v[1], 0.5 + 0.25 * 1.0, 1e-14));

  // Weights on the four cells around (1, 2): wx = 0.5 in [0, 2], wy = 1/3 in [1, 4].
  using J12 = ceres::Jet<double, 12>;
  std::vector<J12> cells;
  for (int i = 0; i < 12; ++i) cells.push_back(J12(t.values()[i], i));
  const J12 z = Interpolate2D(t.xs().data(), 3, t.ys().data(), 4, cells.data(), 1.0, 2.0);
  EXPECT_TRUE(Near(z.v[0 * 4 + 1], 0.5 * (2.0 / 3.0), 1e-14));
  EXPECT_TRUE(Near(z.v[0 * 4 + 2], 0.5 * (1.0 / 3.0), 1e-14));
  EXPECT_TRUE(Near(z.v[1 * 4 + 1], 0.5 * (2.0 / 3.0), 1e-14));
  EXPECT_TRUE(Near(z.v[1 * 4 + 2], 0.5 * (1.0 / 3.0), 1e-14));
  double sum = 0.0;
  for (int i = 0; i < 12; ++i) sum += z.v[i];
  EXPECT_TRUE(Near(sum, 1.0, 1e-14));
}

}  // namespace
}  // namespace mvemcal
