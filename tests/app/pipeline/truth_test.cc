// The fitted model against the engine it was fitted to. On a synthetic campaign the truth
// engine is known (src/data/synth: its own code, richer than every candidate form), so the
// parameter set that `mvemcal run` fits, simulated through the thesis' chapter-6 scenarios,
// must reproduce the truth engine at the end of every table-6.1 phase: the truth solved at
// the same speed setpoint and dyno load (p6 n^3, +5 kW in the load-step phase), lambda 1 and
// the truth's spark schedule (MBT: the campaign's logs run there). Within 2 % in throttle air
// flow, manifold pressure, eta_v, eta_i, brake torque and throttle angle, and its friction and
// pumping each within 5 % of the truth's (the split, not only the sum); for the bundled
// engine and for a second engine of other geometry and other truth coefficients, generated
// here (seed recorded), so that nothing is tuned to one dataset. And each campaign's
// drive-cycle run, replayed on the fitted model, is reproduced throughout.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "app/pipeline/pipeline.h"
#include "common/bundled_report.h"
#include "data/dynolog/dataset.h"
#include "data/synth/reference_engine.h"
#include "model/params/parameter_set.h"
#include "sim/mvem.h"
#include "sim/simulator.h"
#include "validation/validation.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;


// Runs the pipeline on `dataset`, without figures, into a directory of its own.
fs::path RunWithoutFigures(const std::string& dataset) {
  const fs::path out =
      fs::path(::testing::TempDir()) / ("truth_" + fs::path(dataset).filename().string());
  fs::remove_all(out);
  RunOptions o;
  o.dataset = dataset;
  o.out = out.string();
  o.figures = false;
  RunPipeline(o);
  return out;
}

// The report `out` of `run --no-figures` on `dataset`: every default scenario's phase ends
// against the truth.
void ExpectFittedModelReproducesTruth(const std::string& dataset, const fs::path& out,
                                      const synth::TruthModel& truth) {
  // Without figures no figure is drawn, the comparisons' neither.
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    EXPECT_NE(entry.path().extension(), ".svg") << entry.path();
    EXPECT_NE(entry.path().extension(), ".png") << entry.path();
  }
  const Mvem model = Mvem::FromParameterSet(LoadParameterSet((out / "parameters.json").string()));
  int compared = 0;
  std::map<std::string, double> worst;  // the largest |fitted / truth - 1| of each, printed
  for (const Scenario& s : DefaultScenarios()) {
    const Trace trace = Simulate(model, s);
    for (const auto& [begin, end] : s.Phases()) {
      const double w = s.SpeedReference(end, begin);
      const double load = truth.RoadLoad(w) + s.LoadStepPower(end, begin);
      const synth::TruthModel::Steady t = truth.SteadyAtLoad(w, load);
      const TraceSample& x = trace.At(end);
      const std::string where = s.name + " at " + std::to_string(end) + " s";
      auto near = [&](const char* what, double fitted, double truth_value) {
        worst[what] = std::max(worst[what], std::abs(fitted / truth_value - 1.0));
        EXPECT_NEAR(fitted / truth_value, 1.0, 0.02)
            << what << ", " << where << ": fitted " << fitted << ", truth " << truth_value;
      };
      near("throttle air flow", x.signals.throttle_flow, t.flow);
      near("manifold pressure", x.state[kPm], t.manifold_pressure);
      near("eta_v", x.signals.eta_v, t.eta_v);
      near("eta_i", x.signals.eta_i, t.eta_i);
      near("brake torque", x.signals.brake_power / x.state[kSpeed], t.torque);
      near("throttle angle", x.signals.throttle_angle, t.angle);
      // The losses split as the engine's: friction and pumping each within 5 % (fitted from
      // the fired and the motoring points in one problem; the pumping at the model's own Pm).
      EXPECT_NEAR(x.signals.friction_power / truth.FrictionPower(w), 1.0, 0.05) << where;
      EXPECT_NEAR(x.signals.pumping_power / truth.PumpingPower(w, x.state[kPm]), 1.0, 0.05)
          << where;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 12);  // 3 phases x 4 cases (the common 2000 rpm phase in each)
  for (const auto& [what, e] : worst) {
    std::printf("%s: largest error against the truth %.2f %%\n", what.c_str(), 100.0 * e);
  }

  // The campaign's drive cycle, replayed from its logged setpoint and measured dyno load:
  // the fitted model's controller finds the throttle the truth engine needed, all the way
  // through (RMS in % of the measured mean; the flow includes the meter's 1 % noise and
  // outliers and its 0.25 s lag, which the model does not have).
  const Dataset d = LoadDataset(dataset);
  const DynoLog* cycle = nullptr;
  for (const DynoLog& log : d.logs) {
    if (fs::path(log.path).filename() == "drive_cycle.csv") cycle = &log;
  }
  ASSERT_NE(cycle, nullptr);
  const ReplayResult r = ReplayRun(model, *cycle, ReplayMode::kSpeed, "drive cycle");
  const std::map<std::string, double> limit_pct = {{"engine speed", 0.5},
                                                   {"throttle angle", 1.5},
                                                   {"manifold pressure", 2.5},
                                                   {"throttle air mass flow", 3.0},
                                                   {"brake torque", 2.0}};
  ASSERT_EQ(r.errors.size(), limit_pct.size());
  for (const TransientError& e : r.errors) {
    EXPECT_LT(e.rms_pct, limit_pct.at(e.quantity)) << e.quantity << " in " << dataset;
  }
}

TEST(FittedModelAgainstTruth, BundledEngineWithinTwoPercentAtEveryTable61PhaseEnd) {
  synth::TruthModel truth;
  truth.engine = synth::ReferenceEngineSpec();
  ExpectFittedModelReproducesTruth(
      std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine",
      testing::BundledReportWithoutFigures(), truth);
}

TEST(FittedModelAgainstTruth, SecondEngineOfOtherGeometryAndCoefficients) {
  // A 1.6 L engine: other bore, stroke, compression, manifold, throttle bore, and truth
  // coefficients away from the bundled ones. Generator: synth::WriteCampaign, seed 20261216.
  synth::TruthModel truth;
  EngineSpec& e = truth.engine;
  e = synth::ReferenceEngineSpec();
  e.name = "second-engine";
  e.bore = 0.079;
  e.stroke = 0.0815;
  e.compression_ratio = 10.5;
  e.manifold_volume = 0.003;
  e.inertia = 0.15;
  e.throttle.bore = 0.056;
  truth.ve_peak = 0.95;
  truth.ve_peak_krpm = 4.4;
  truth.ve_ripple_krpm = 1.9;
  truth.eta_max = 0.38;
  truth.fmep0_bar = 0.45;
  truth.fmep1_bar = 0.09;
  truth.backpressure_pa = 6e3;
  truth.manifold_temperature = 310.0;
  truth.inertia = 0.15;
  truth.p6 = 0.30;
  e.manifold_temperature = truth.manifold_temperature;
  const fs::path dir = fs::path(::testing::TempDir()) / "second-engine";
  fs::remove_all(dir);
  synth::WriteCampaign(dir.string(), 20261216, truth);
  ExpectFittedModelReproducesTruth(dir.string(), RunWithoutFigures(dir.string()), truth);
}

}  // namespace
}  // namespace mvemcal
