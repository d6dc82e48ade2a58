// The throttle fit's pressure-ratio cut chosen by cross-validation, on synthetic throttle
// points of known truth (normalised cos^3 g x Crossley-Cook f, fitted as that form, so that
// nothing but the noise decides): std::mt19937 seeds 41-46, 1 % relative flow noise,
// with and without a pressure sensor's noise on the logged Pm/P0.

#include "fitters/slots/pressure_cut.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "model/forms/registry.h"

namespace mvemcal {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
const std::vector<double> kTruthG = {1.0, -1.3, 0.4, -0.1};
constexpr double kTruthM = 0.128;

// n points, angles 7-90 deg, true Pm/P0 uniform on [0.1, 0.995]; the logged Pm/P0 carries
// `pressure_noise` (one standard deviation, in Pm/P0: 0.003 is 300 Pa at 100 kPa).
ThrottlePoints Synthetic(uint64_t seed, size_t n, double pressure_noise) {
  const Constants c;
  const FormInfo* g = FindForm("g.cos3");
  const FormInfo* f = FindForm("f.crossley_cook");
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> pr(0.1, 0.995);
  std::uniform_real_distribution<double> angle_deg(7.0, 90.0);
  ThrottlePoints points;
  for (size_t k = 0; k < n; ++k) {
    const double angle = angle_deg(rng) * kDeg;
    const double r = pr(rng);
    const double m = kTruthM * g->Evaluate1(c, kTruthG, {angle}) * f->Evaluate1(c, {}, {r});
    points.angle.push_back(angle);
    points.pressure_ratio.push_back(std::min(r + pressure_noise * n01(rng), 0.9995));
    points.ambient_factor.push_back(1.0);
    points.flow.push_back(m * (1.0 + 0.01 * n01(rng)));
  }
  return points;
}

// Exact pressures: points near Pm = P0 are as good as any, and no cut is needed, so the
// largest candidate is kept (three seeds).
TEST(PressureRatioCut, KeepsEveryPointWhenThePressuresAreExact) {
  for (uint64_t seed : {41u, 45u, 46u}) {
    const PressureRatioCut cut = ChoosePressureRatioCut(Synthetic(seed, 400, 0.0), Constants{}, {});
    ASSERT_EQ(cut.scores.size(), 6u);
    EXPECT_EQ(cut.chosen, 0.99) << cut.Describe();
    EXPECT_GT(cut.scored, 100u);
  }
}

// The RMS relative error of a fit's flow against the truth's, over angles 7-90 deg and Pm/P0
// 0.1-0.95 (a grid, so no point of the fit is reused).
double TruthError(const ThrottlePoints& data, double cut) {
  const Constants c;
  ThrottleFitOptions o;
  o.max_pressure_ratio = cut;
  std::vector<double> values;
  for (const ParameterEstimate& p : FitThrottle(data, c, o).params) values.push_back(p.value);
  ThrottlePoints grid;
  for (double deg = 7.0; deg <= 90.0; deg += 1.0) {
    for (double r = 0.1; r <= 0.95; r += 0.05) {
      grid.angle.push_back(deg * kDeg);
      grid.pressure_ratio.push_back(r);
      grid.ambient_factor.push_back(1.0);
      grid.flow.push_back(kTruthM * FindForm("g.cos3")->Evaluate1(c, kTruthG, {deg * kDeg}) *
                          FindForm("f.crossley_cook")->Evaluate1(c, {}, {r}));
    }
  }
  const std::vector<double> predicted = PredictThrottle(grid, c, o, values);
  double sum = 0.0;
  for (size_t i = 0; i < grid.size(); ++i) {
    sum += std::pow(predicted[i] / grid.flow[i] - 1.0, 2);
  }
  return std::sqrt(sum / static_cast<double>(grid.size()));
}

// 1 kPa of pressure noise (a coarse sensor, or pulsation): near Pm = P0 it is tens of percent
// of the flow, and those points spoil a fit of relative flow errors. The cut drops them, and
// its fit is nearer the truth than the fit of every point to 0.99. Three seeds, each on its
// own.
TEST(PressureRatioCut, DropsThePointsWherePressureNoiseDominates) {
  for (uint64_t seed : {42u, 45u, 46u}) {
    const ThrottlePoints data = Synthetic(seed, 400, 0.01);
    const PressureRatioCut cut = ChoosePressureRatioCut(data, Constants{}, {});
    ASSERT_EQ(cut.scores.size(), 6u);
    EXPECT_LE(cut.chosen, 0.95) << cut.Describe();
    const double chosen = TruthError(data, cut.chosen), widest = TruthError(data, 0.99);
    std::printf("seed %u: cut %g, truth error %.2f %% (at 0.99: %.2f %%)\n",
                static_cast<unsigned>(seed), cut.chosen, 100 * chosen, 100 * widest);
    EXPECT_LT(chosen, widest) << cut.Describe();
  }
}

// The fit's default chooses the cut, fits the points at or below it, and says so.
TEST(PressureRatioCut, IsTheThrottleFitsDefaultAndANoteOfIt) {
  const ThrottlePoints points = Synthetic(42, 400, 0.01);
  const PressureRatioCut cut = ChoosePressureRatioCut(points, Constants{}, {});
  ASSERT_LT(cut.chosen, 0.99);
  const FitResult fit = FitThrottle(points, Constants{}, {});
  const auto kept = std::count_if(points.pressure_ratio.begin(), points.pressure_ratio.end(),
                                  [&](double r) { return r <= cut.chosen; });
  EXPECT_EQ(fit.stats.n, static_cast<size_t>(kept));
  ASSERT_FALSE(fit.notes.empty());
  EXPECT_NE(fit.notes.front().find("chosen by 5-fold cross-validation"), std::string::npos)
      << fit.notes.front();
  // A given cut is taken as it is, without a note.
  ThrottleFitOptions fixed;
  fixed.max_pressure_ratio = 0.5;
  EXPECT_TRUE(FitThrottle(points, Constants{}, fixed).notes.empty());
}

// Too few points to score: the documented fallback, and the note says why.
TEST(PressureRatioCut, FallsBackWithTooFewPoints) {
  const PressureRatioCut cut = ChoosePressureRatioCut(Synthetic(43, 8, 0.0), Constants{}, {});
  EXPECT_TRUE(cut.scores.empty());
  EXPECT_EQ(cut.chosen, 0.98);
  EXPECT_NE(cut.Describe().find("too few points"), std::string::npos) << cut.Describe();
}

// A sweep is subsampled for the choice: about max_points of 20,000 points, never more.
TEST(PressureRatioCut, SubsamplesLargeSweeps) {
  const ThrottlePoints points = Synthetic(44, 20000, 0.003);
  const PressureRatioCut cut = ChoosePressureRatioCut(points, Constants{}, {});
  size_t fitted = 0;
  for (const CutScore& s : cut.scores) fitted = std::max(fitted, s.fitted);
  EXPECT_LE(fitted, CutChoiceOptions{}.max_points);
  EXPECT_GE(fitted, CutChoiceOptions{}.max_points * 9 / 10);
}

}  // namespace
}  // namespace mvemcal
