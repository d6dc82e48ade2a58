// The map grid's pressure step chosen by cross-validation, on synthetic VE points of known
// truth (std::mt19937 seeds 51-53, 0.3 % air-flow noise): 11 speeds 1000-6000 rpm x Pm
// 20-100 kPa every 2 kPa.

#include "fitters/slots/map_spacing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "data/synth/reference_engine.h"
#include "model/common/error.h"

namespace mvemcal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRpm = 2.0 * kPi / 60.0;
using Truth = std::function<double(double rpm, double kpa)>;

OperatingPoint At(const EngineSpec& e, double rpm, double kpa, double eta) {
  const double tm = 305.0;
  OperatingPoint p;
  p.mean = {{"engine_speed", rpm * kRpm},
            {"manifold_pressure", kpa * 1e3},
            {"manifold_temperature", tm},
            {"air_mass_flow",
             eta * e.DisplacedVolume() * rpm * kpa * 1e3 / (120.0 * e.gas_constant * tm)}};
  return p;
}

std::vector<OperatingPoint> Points(const EngineSpec& e, const Truth& truth, uint64_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.003);
  std::vector<OperatingPoint> out;
  for (double rpm = 1000; rpm <= 6000; rpm += 500) {
    for (double kpa = 20; kpa <= 100; kpa += 2) {
      out.push_back(At(e, rpm, kpa, truth(rpm, kpa) * (1.0 + noise(rng))));
    }
  }
  return out;
}

// RMS relative error of a ve.map fit on `grid` against the truth, between the data's points
// (every 1 kPa, at the logged speeds).
double TruthError(const EngineSpec& e, const Truth& truth, const std::vector<OperatingPoint>& data,
                  const MapGrid& grid) {
  SlotFitRequest r;
  r.slot = "ve";
  r.form = "ve.map";
  r.map_grid = grid;
  std::vector<double> values;
  for (const ParameterEstimate& p : FitSlot(data, e, r).params) values.push_back(p.value);
  std::vector<OperatingPoint> between;
  std::vector<double> eta;
  for (double rpm = 1000; rpm <= 6000; rpm += 500) {
    for (double kpa = 21; kpa <= 99; kpa += 2) {
      eta.push_back(truth(rpm, kpa));
      between.push_back(At(e, rpm, kpa, eta.back()));
    }
  }
  const std::vector<double> predicted = PredictSlot(between, e, r, values);
  double sum = 0.0;
  for (size_t i = 0; i < eta.size(); ++i) sum += std::pow(predicted[i] / eta[i] - 1.0, 2);
  return std::sqrt(sum / static_cast<double>(eta.size()));
}

SlotFitRequest VeMap() {
  SlotFitRequest r;
  r.slot = "ve";
  r.form = "ve.map";
  return r;
}

// A VE that bends smoothly (quadratic in both): the default step (8 nodes, 11.4 kPa) holds
// it, and a finer grid is not chosen.
TEST(MapSpacing, KeepsTheDefaultStepForASmoothMap) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const Truth smooth = [](double rpm, double kpa) {
    const double n = rpm / 6000.0, p = kpa / 100.0;
    return 0.60 + 0.25 * p - 0.08 * p * p + 0.20 * n - 0.15 * n * n;
  };
  for (uint64_t seed : {51u, 52u}) {
    const MapSpacingChoice c = ChooseMapGrid(Points(e, smooth, seed), e, VeMap());
    ASSERT_EQ(c.scores.size(), 2u) << c.Describe();
    EXPECT_EQ(c.grid.pressure.size(), MapGridOf(Points(e, smooth, seed)).pressure.size())
        << c.Describe();
  }
}

// A VE with a ripple along Pm (a tuned intake's resonance, 0.04 in amplitude, 24 kPa long):
// two nodes a period cannot follow it, four can. The half step is chosen, and its fit is
// nearer the truth between the points than the default's.
TEST(MapSpacing, ChoosesAFinerStepWhereTheMapHasStructure) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const Truth ripple = [](double rpm, double kpa) {
    return 0.80 + 0.02 * rpm / 6000.0 + 0.04 * std::sin(2.0 * kPi * kpa / 24.0);
  };
  for (uint64_t seed : {51u, 53u}) {
    const std::vector<OperatingPoint> data = Points(e, ripple, seed);
    const MapSpacingChoice c = ChooseMapGrid(data, e, VeMap());
    ASSERT_EQ(c.scores.size(), 2u) << c.Describe();
    EXPECT_GT(c.grid.pressure.size(), MapGridOf(data).pressure.size()) << c.Describe();
    const double chosen = TruthError(e, ripple, data, c.grid);
    const double coarse = TruthError(e, ripple, data, MapGridOf(data));
    std::printf("seed %u: %zu nodes, truth error %.3f %% (default grid: %.3f %%)\n",
                static_cast<unsigned>(seed), c.grid.pressure.size(), 100 * chosen, 100 * coarse);
    EXPECT_LT(chosen, 0.5 * coarse);
  }
}

// engine.json's map_grid step is used as given; the fit says nothing of a choice.
TEST(MapSpacing, EngineJsonsStepIsKeptAndFitSlotNotesAChoice) {
  EngineSpec e = synth::ReferenceEngineSpec();
  const Truth flat = [](double, double) { return 0.85; };
  const std::vector<OperatingPoint> data = Points(e, flat, 51);
  const FitResult chosen = FitSlot(data, e, VeMap());
  ASSERT_FALSE(chosen.notes.empty());
  EXPECT_NE(chosen.notes.front().find("chosen by cross-validation of ve.map"), std::string::npos);
  e.map_grid.pressure_step = 20e3;
  const MapSpacingChoice c = ChooseMapGrid(data, e, VeMap());
  EXPECT_TRUE(c.scores.empty());
  ASSERT_EQ(c.grid.pressure.size(), 5u);  // 20, 40, ..., 100 kPa
  EXPECT_NEAR(c.grid.pressure[1] - c.grid.pressure[0], 20e3, 1e-6);
  EXPECT_TRUE(FitSlot(data, e, VeMap()).notes.empty());
  // A step too fine for the data's range (100 Pa over about 80 kPa: over 61 nodes) is the
  // data's outcome, not an exception: the fit is not fitted and says why.
  e.map_grid.pressure_step = 100.0;
  const FitResult fine = FitSlot(data, e, VeMap());
  EXPECT_EQ(fine.termination, FitTermination::kNotFitted);
  EXPECT_NE(fine.message.find("at most 61 per axis"), std::string::npos) << fine.message;
  EXPECT_THROW(fine.ThrowIfNotFitted(), InputError);
}

}  // namespace
}  // namespace mvemcal
