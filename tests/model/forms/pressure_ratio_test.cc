// Pressure-ratio functions: literature constants, continuity at every switch point, f(1) = 0,
// flow reversal by sign, and the compressible orifice flow against the textbook choked-flow
// coefficient and the thesis' Modelica listing.

#include "model/forms/pressure_ratio.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/test_util.h"
#include "model/forms/form_eval.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Eval;
using mvemcal::testing::Near;

TEST(PressureRatio, CriticalRatioOfAir) {
  // (2/2.4)^(1.4/0.4) = 0.83333^3.5 = 0.528282 (the 0.528 of section 4.2.1.3).
  EXPECT_TRUE(Near(CriticalPressureRatio(1.4), 0.5283, 1e-4));
  EXPECT_TRUE(Near(CriticalPressureRatio(1.4), 0.528281787717, 1e-11));
}

TEST(PressureRatio, HendricksCriticalRatioFromP1P2) {
  // p_c = (0.4404 / 2.3143)^(1 / 1.8739) = 0.19030^0.53365 = 0.41254 (thesis: 0.4125).
  EXPECT_TRUE(Near(HendricksPressure::CriticalRatio(0.4404, 2.3143), 0.4125, 1e-3));
}

// Each form just below and above its switch point (or across [0, 1] where it has none).
TEST(PressureRatio, ContinuousAtSwitchPoints) {
  const double eps = 1e-9;
  const double pc = CriticalPressureRatio(1.4);
  EXPECT_TRUE(
      Near(Eval<IsentropicPressure>({pc - eps}), Eval<IsentropicPressure>({pc + eps}), 1e-7));
  EXPECT_TRUE(Near(Eval<IsentropicPressure>({pc + eps}), 1.0, 1e-7));
  EXPECT_TRUE(
      Near(Eval<CrossleyCookPressure>({0.5 - eps}), Eval<CrossleyCookPressure>({0.5 + eps}), 1e-7));
  const double hc = HendricksPressure::CriticalRatio(0.4404, 2.3143);
  EXPECT_TRUE(Near(Eval<HendricksPressure>({hc - eps}), Eval<HendricksPressure>({hc + eps}), 1e-7));
  // Flow reversal at pr = 1 for every form: both sides tend to 0.
  EXPECT_NEAR(Eval<IsentropicPressure>({1.0 + 1e-12}), 0.0, 1e-5);
  EXPECT_NEAR(Eval<ChoHedrickPressure>({1.0 + 1e-12}), 0.0, 1e-9);
}

TEST(PressureRatio, ZeroAtEqualPressures) {
  EXPECT_EQ(Eval<IsentropicPressure>({1.0}), 0.0);
  EXPECT_EQ(Eval<CrossleyCookPressure>({1.0}), 0.0);
  EXPECT_NEAR(Eval<HendricksPressure>({1.0}), 0.0, 1e-15);
  EXPECT_NEAR(Eval<ChoHedrickPressure>({1.0}), 0.0, 1e-15);
}

TEST(PressureRatio, ValuesByHand) {
  // Crossley-Cook at 0.7: 2 sqrt(0.7 - 0.49) = 2 sqrt(0.21) = 0.916515.
  EXPECT_TRUE(Near(Eval<CrossleyCookPressure>({0.7}), 0.9165151389911679, 1e-12));
  // Isentropic at 0.7: sqrt(2/0.4 * 1.2^6) * 0.7^(1/1.4) * sqrt(1 - 0.7^(0.4/1.4))
  //   = 3.4560 * 0.77494 * 0.34807 = 0.932215.
  EXPECT_TRUE(Near(Eval<IsentropicPressure>({0.7}), 0.9322154361985936, 1e-12));
  // Hendricks at 0.7: sqrt(0.7^0.4404 - 0.7^2.3143) / p_n, p_n = 0.740440: 0.871705.
  EXPECT_TRUE(Near(Eval<HendricksPressure>({0.7}), 0.8717051871854973, 1e-12));
  // Cho-Hedrick (corrected) at 0.7: 1 - exp(9 * -0.3) = 1 - 0.067206 = 0.932794.
  EXPECT_TRUE(Near(Eval<ChoHedrickPressure>({0.7}), 0.9327944872602503, 1e-12));
  // Choked: exactly 1.
  EXPECT_EQ(Eval<IsentropicPressure>({0.3}), 1.0);
  EXPECT_EQ(Eval<CrossleyCookPressure>({0.3}), 1.0);
  EXPECT_EQ(Eval<HendricksPressure>({0.3}), 1.0);
}

TEST(PressureRatio, AnyGamma) {
  Constants c;
  c.gamma = 1.3;
  // Choked below (2/2.3)^(1.3/0.3) = 0.545757, continuous there.
  const double pc = CriticalPressureRatio(1.3);
  EXPECT_TRUE(Near(pc, std::pow(2.0 / 2.3, 1.3 / 0.3), 1e-15));
  EXPECT_TRUE(Near(Eval<IsentropicPressure>({pc + 1e-9}, {}, c), 1.0, 1e-7));
  EXPECT_EQ(Eval<IsentropicPressure>({1.0}, {}, c), 0.0);
}

TEST(PressureRatio, FlowReversalBySignNotNaN) {
  for (double pr : {1.0001, 1.1, 1.5, 2.0, 5.0}) {
    for (double f : {Eval<IsentropicPressure>({pr}), Eval<CrossleyCookPressure>({pr}),
                     Eval<HendricksPressure>({pr}), Eval<ChoHedrickPressure>({pr})}) {
      EXPECT_TRUE(std::isfinite(f)) << pr;
      EXPECT_LT(f, 0.0) << pr;
    }
    // Reverse flow is forward flow seen from the manifold: f(pr) = -pr f(1/pr).
    EXPECT_TRUE(Near(Eval<CrossleyCookPressure>({pr}), -pr * Eval<CrossleyCookPressure>({1.0 / pr}),
                     1e-14));
  }
}

TEST(OrificeFlow, ChokedFlowMatchesTextbookCoefficient) {
  // Choked air flow (gamma 1.4, R 287): m = 0.040418 * CdA * P0 / sqrt(T0)
  // [sqrt(1.4/287) * (2/2.4)^3 = 0.0698430 * 0.578704 = 0.0404184].
  const double m = OrificeMassFlow(1e-3, 1e5, 300.0, 0.3e5, 1.4, 287.0);
  EXPECT_TRUE(Near(m, 0.0404184 * 1e-3 * 1e5 / std::sqrt(300.0), 1e-5));
}

TEST(OrificeFlow, MatchesTheModelicaListing) {
  // ThrottleMassFlow, appendix B, transcribed: unchoked
  //   CdA P0 (pr)^(1/g) sqrt(2) sqrt(g/(g-1) (1 - pr^((g-1)/g))) / sqrt(R T0),
  // choked CdA P0 sqrt(g) (2/(g+1))^((g+1)/(2g-2)) / sqrt(R T0).
  const double g = 1.4, R = 287.0, T0 = 300.0, P0 = 1e5, cda = 0.08 * 2.7e-3;
  for (double pr : {0.2, 0.5, 0.6, 0.8, 0.95, 0.999}) {
    const double modelica =
        (std::pow(2.0 / (g + 1.0), g / (g - 1.0)) < pr)
            ? cda * P0 * std::pow(pr, 1.0 / g) * std::sqrt(2.0) *
                  std::sqrt(g / (g - 1.0) * (1.0 - std::pow(pr, (g - 1.0) / g))) / std::sqrt(R * T0)
            : cda * P0 * std::sqrt(g) * std::pow(2.0 / (g + 1.0), (g + 1.0) / (2.0 * g - 2.0)) /
                  std::sqrt(R * T0);
    EXPECT_TRUE(Near(OrificeMassFlow(cda, P0, T0, pr * P0, g, R), modelica, 1e-12)) << pr;
  }
  EXPECT_LT(OrificeMassFlow(cda, P0, T0, 1.2 * P0, g, R), 0.0);
}

}  // namespace
}  // namespace mvemcal
