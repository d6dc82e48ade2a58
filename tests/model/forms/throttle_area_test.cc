// Throttle area: the saturated area 4.6 at and beyond the angle of 4.5, zero at the closed
// angle, Harrington-Bolt (corrected) against Moskwa, and the small-angle correction 4.7.

#include "model/forms/throttle_area.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/test_util.h"
#include "model/forms/form_eval.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Eval;
using mvemcal::testing::Near;

double Deg(double d) { return d * kPi / 180.0; }

// The seed's throttle: D = 64 mm, d = 8 mm, a = 0.125, closed at 7 deg.
// 4.6: D^2/2 asin(sqrt(1 - a^2)) - dD/2 sqrt(1 - a^2)
//    = 0.002048 * 1.445468 - 0.000256 * 0.992157 = 0.0029603 - 0.0002540 = 0.00270633 m^2
// (close to the bore area minus the pin's projection, 0.0032170 - 0.000512 = 0.002705).
constexpr double kSaturatedArea = 0.00270632735318155;
// 4.5 in the absolute angle: arccos(0.125 cos 7 deg) = arccos(0.124068) = 82.873 deg.
constexpr double kSaturationDeg = 82.87304731678925;

TEST(ThrottleArea, SaturatedAreaAtAndBeyondTheSaturationAngle) {
  for (double deg : {kSaturationDeg, kSaturationDeg + 0.5, 85.0, 90.0}) {
    EXPECT_TRUE(Near(Eval<MoskwaArea<false>>({Deg(deg)}), kSaturatedArea, 1e-12)) << deg;
    EXPECT_TRUE(Near(Eval<HarringtonBoltArea<false>>({Deg(deg)}), kSaturatedArea, 1e-12)) << deg;
  }
  // Continuous into saturation from below.
  EXPECT_TRUE(Near(Eval<MoskwaArea<false>>({Deg(kSaturationDeg - 1e-6)}), kSaturatedArea, 1e-6));
}

TEST(ThrottleArea, ZeroAtTheClosedAngle) {
  EXPECT_EQ(Eval<MoskwaArea<false>>({Deg(7.0)}), 0.0);
  EXPECT_EQ(Eval<MoskwaArea<false>>({Deg(3.0)}), 0.0);           // below closed: no negative area
  EXPECT_LT(Eval<MoskwaArea<false>>({Deg(7.0 + 1e-6)}), 1e-10);  // vs 2.7e-3 wide open
  EXPECT_GT(Eval<MoskwaArea<false>>({Deg(7.5)}), 0.0);
}

TEST(ThrottleArea, ValuesByHand) {
  // Moskwa at 45 deg: k = cos45/cos7 = 0.712415, u = a/k = 0.175460, s = sqrt(1-u^2) = 0.984487:
  // -0.000256*0.992157 + 0.000256*0.984487 + 0.002048*1.445468 - 0.002048*0.712415*asin(s)
  // = 0.00092385 m^2.
  EXPECT_TRUE(Near(Eval<MoskwaArea<false>>({Deg(45.0)}), 0.0009238489400007432, 1e-12));
  EXPECT_TRUE(Near(Eval<MoskwaArea<false>>({Deg(30.0)}), 0.0004096523816978833, 1e-12));
}

TEST(ThrottleArea, HarringtonBoltAgreesWithMoskwa) {
  // With the corrected sign, 4.3 and 4.4 are the same function; they agree to rounding.
  for (double deg = 10.0; deg <= 80.0; deg += 0.5) {
    EXPECT_TRUE(Near(Eval<HarringtonBoltArea<false>>({Deg(deg)}),
                     Eval<MoskwaArea<false>>({Deg(deg)}), 1e-9))
        << deg;
    EXPECT_TRUE(
        Near(Eval<HarringtonBoltArea<true>>({Deg(deg)}), Eval<MoskwaArea<true>>({Deg(deg)}), 1e-9))
        << deg;
  }
}

TEST(ThrottleArea, SmallAngleCorrectionLeavesALeak) {
  // phi_0* = 0.91 * 7 - 2.59 = 3.78 deg; at the mechanical closed angle the corrected area is
  // the Moskwa area of a plate closing at 3.78 deg, evaluated at 7 deg: 1.7003e-5 m^2.
  EXPECT_TRUE(Near(Eval<MoskwaArea<true>>({Deg(7.0)}), 1.7003266167840616e-05, 1e-9));
  EXPECT_EQ(Eval<MoskwaArea<true>>({Deg(3.0)}), 0.0);
  EXPECT_TRUE(Near(Eval<MoskwaArea<true>>({Deg(90.0)}), kSaturatedArea, 1e-12));
}

TEST(ThrottleArea, MonotoneOverTheWholeRange) {
  double previous = -1.0;
  for (double deg = 7.0; deg <= 90.0; deg += 0.25) {
    const double a = Eval<MoskwaArea<false>>({Deg(deg)});
    EXPECT_GE(a, previous) << deg;
    previous = a;
  }
}

}  // namespace
}  // namespace mvemcal
