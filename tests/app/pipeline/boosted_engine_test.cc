// The turbocharged campaign (datasets/boosted-engine, `generate-dataset --engine boosted
// --seed 20261217`: inlet pressure logged, a map to 240 kPa, injection time, the throttle as
// a position in % without its geometry, throttle transients on a speed-controlled dyno),
// fitted by `run` and held to its truth engine (src/data/synth, BoostedTruth):
// - steady states across the map, into boost, from the truth's own upstream state;
// - the manifold volume (2 L) from the transients with their varying inlet;
// - the transients replayed with the dyno's speed and the logged throttle and boost;
// - issue 13's accuracy goal: 5-fold CV relative air-flow error at most 2 % median and 5 %
//   at the 95th percentile, for the throttle and for the VE;
// - the two planted +8 % flow outliers (data rows 40 and 101) flagged.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "app/pipeline/pipeline.h"
#include "data/dynolog/dataset.h"
#include "data/scenario/replay.h"
#include "data/synth/reference_engine.h"
#include "fitters/core/folds.h"
#include "fitters/select/candidates.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/pressure_cut.h"
#include "fitters/slots/throttle_fit.h"
#include "model/forms/form_parts.h"
#include "model/params/parameter_set.h"
#include "sim/mvem.h"
#include "sim/steady_state.h"
#include "validation/validation.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;
const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/boosted-engine";
constexpr double kRpm = 3.14159265358979323846 / 30.0;

const ParameterSet& Fitted() {
  static const ParameterSet set = [] {
    const fs::path out = fs::path(::testing::TempDir()) / "boosted_engine_report";
    fs::remove_all(out);
    RunOptions o;
    o.dataset = kDataset;
    o.out = out.string();
    o.figures = false;
    RunPipeline(o);
    return LoadParameterSet((out / "parameters.json").string());
  }();
  return set;
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::floor(q * static_cast<double>(v.size() - 1)))];
}

// One process fits the campaign once (about 15 s): the truth, the replay and the outliers
// here, the cross-validation below.
TEST(BoostedEngine, TheFittedModelReproducesItsTruthEngine) {
  const synth::TruthModel truth = synth::BoostedTruth();
  const EngineSpec& e = truth.engine;
  const Mvem model = Mvem::FromParameterSet(Fitted());
  double worst_pm = 0, worst_flow = 0, worst_torque = 0, highest_pm = 0;
  for (double rpm : {1500.0, 2500.0, 3500.0, 4500.0, 5500.0}) {
    for (double u : {0.1, 0.3, 0.5, 0.7, 1.0}) {
      const double w = rpm * kRpm;
      const double angle =
          e.throttle.closed_angle + u * (e.throttle.open_angle - e.throttle.closed_angle);
      const double pm = truth.SteadyManifoldPressure(angle, w);
      const double flow = truth.EngineFlow(w, pm);
      const double torque = truth.BrakePower(w, pm, 1.0, truth.MbtAdvance(w, pm), true) / w;
      MvemInputs in;
      in.ambient_pressure = e.ambient_pressure;
      in.ambient_temperature = e.ambient_temperature;
      in.throttle_inlet_pressure = truth.InletPressure(angle, w);
      in.throttle_inlet_temperature = truth.InletTemperature(angle, w);
      in.exhaust_pressure = truth.ExhaustPressure(w, pm);
      // engine.json has no throttle geometry: the position is the angle of a 0-90 deg travel.
      const SteadyPoint s = SteadyStateAtAngle(model, w, u * 90.0 * kRpm * 30.0 / 180.0, in);
      ASSERT_TRUE(s.ok) << rpm << " rpm, " << u << ": " << s.why;
      const std::string where = std::to_string(rpm) + " rpm, position " + std::to_string(u);
      worst_pm = std::max(worst_pm, std::abs(s.manifold_pressure / pm - 1));
      worst_flow = std::max(worst_flow, std::abs(s.signals.engine_flow / flow - 1));
      if (torque > 20.0) {
        worst_torque = std::max(worst_torque, std::abs(s.signals.brake_torque / torque - 1));
      }
      EXPECT_NEAR(s.manifold_pressure / pm, 1.0, 0.02) << where;
      EXPECT_NEAR(s.signals.engine_flow / flow, 1.0, 0.02) << where;
      if (torque > 20.0) {  // (near zero torque a relative error means nothing)
        EXPECT_NEAR(s.signals.brake_torque / torque, 1.0, 0.03) << where;
      }
      highest_pm = std::max(highest_pm, pm);
    }
  }
  EXPECT_GT(highest_pm, 230e3);  // boosted points were compared
  std::printf("largest errors against the truth: Pm %.2f %%, flow %.2f %%, torque %.2f %%\n",
              100 * worst_pm, 100 * worst_flow, 100 * worst_torque);
  // The manifold volume from the boosted throttle transients: the truth's 2 L.
  EXPECT_NEAR(Fitted().at("manifold").value("manifold_volume"), 2e-3, 0.1e-3);

  // The transients replayed with the dyno's speed and the logged throttle and boost.
  const Dataset d = LoadDataset(kDataset);
  const DynoLog* run = nullptr;
  for (const DynoLog& log : d.logs) {
    if (fs::path(log.path).filename() == "transients.csv") run = &log;
  }
  ASSERT_NE(run, nullptr);
  const ReplayResult r =
      ReplayRun(Mvem::FromParameterSet(Fitted()), *run, ReplayMode::kDyno, "transients");
  // Inputs (speed, throttle) are not results; the flow carries the meter's 0.25 s lag on
  // every throttle step, which the model does not have.
  ASSERT_EQ(r.errors.size(), 3u);
  for (const TransientError& err : r.errors) {
    const double limit = err.quantity == "throttle air mass flow" ? 15.0 : 1.0;
    EXPECT_LT(err.rms_pct, limit) << err.quantity;
  }

  // The planted outliers: data rows 40 and 101 are file lines 43 and 104. Row 40 lies at
  // Pm/P_in above the throttle fit's cut (near wide open under boost), so the VE fit alone
  // sees it.
  std::vector<std::string> flagged;
  for (const char* slot : {"throttle", "ve"}) {
    const nlohmann::json& f = Fitted().at(slot).fit["outliers"]["flagged"];
    EXPECT_LE(f.size(), 3u) << slot;
    for (const nlohmann::json& p : f) flagged.push_back(p["where"].get<std::string>());
  }
  for (const char* line : {"throttle_map.csv:43", "throttle_map.csv:104"}) {
    EXPECT_TRUE(std::any_of(flagged.begin(), flagged.end(), [&](const std::string& w) {
      return w.find(line) != std::string::npos;
    })) << line;
  }
}

TEST(BoostedEngine, CrossValidatedAirFlowMeetsTheAccuracyGoal) {
  const Dataset d = LoadDataset(kDataset);
  const std::vector<DynoLog> logs = d.LogsFor("throttle");
  const EngineSpec& e = d.engine;
  // The throttle, with the chosen form: held-out relative flow errors over 5 folds.
  const ThrottlePoints all = ThrottlePointsFromLogs(logs, e.ambient_pressure, e.ambient_temperature, {});
  ThrottleFitOptions o;
  const FormParts parts = FormParts::Parse(Fitted().at("throttle").form_id);
  o.g_form = parts.ids[0];
  o.f_form = parts.ids[1];
  // Fitted at the cut the fit chooses, scored at every held-out point up to Pm/P_in 0.98
  // whatever the cut (a lower cut is not let off the points it leaves out).
  const double cut = ChoosePressureRatioCut(all, e.FormConstants(), o).chosen;
  o.max_pressure_ratio = 1.0;
  std::vector<size_t> rows;
  for (size_t i = 0; i < all.size(); ++i) {
    if (all.pressure_ratio[i] <= 0.98) rows.push_back(i);
  }
  const ThrottlePoints points = SubsetOf(all, rows);
  const std::vector<int> fold = FoldAssignment(points.size(), 5, 1);
  std::vector<double> throttle_errors;
  for (int k = 0; k < 5; ++k) {
    std::vector<size_t> train, test;
    for (size_t i = 0; i < points.size(); ++i) {
      if (fold[i] == k) {
        test.push_back(i);
      } else if (points.pressure_ratio[i] <= cut) {
        train.push_back(i);
      }
    }
    const FitResult f = FitThrottle(SubsetOf(points, train), e.FormConstants(), o);
    std::vector<double> values;
    for (const ParameterEstimate& p : f.params) values.push_back(p.value);
    const ThrottlePoints held = SubsetOf(points, test);
    const std::vector<double> predicted = PredictThrottle(held, e.FormConstants(), o, values);
    for (size_t i = 0; i < held.size(); ++i) {
      throttle_errors.push_back(std::abs(predicted[i] / held.flow[i] - 1.0) * 100.0);
    }
  }
  EXPECT_LE(Quantile(throttle_errors, 0.5), 2.0);
  EXPECT_LE(Quantile(throttle_errors, 0.95), 5.0);
  // The VE map on the data's grid (to 240 kPa): the held-out flow is eta_v's error.
  const std::vector<OperatingPoint> map = SlotPointsFromLogs("ve", d.LogsFor("ve"));
  SlotFitRequest ve;
  ve.slot = "ve";
  ve.form = "ve.map";
  ve.map_grid = MapGridOf(map);
  EXPECT_GE(ve.map_grid.pressure.back(), 235e3);
  const std::vector<int> ve_fold = FoldAssignment(map.size(), 5, 1);
  std::vector<double> ve_errors;
  for (int k = 0; k < 5; ++k) {
    std::vector<OperatingPoint> train, test;
    for (size_t i = 0; i < map.size(); ++i) (ve_fold[i] == k ? test : train).push_back(map[i]);
    const FitResult f = FitSlot(train, e, ve);
    std::vector<double> values;
    for (const ParameterEstimate& p : f.params) values.push_back(p.value);
    const std::vector<double> eta = PredictSlot(test, e, ve, values);
    for (size_t i = 0; i < test.size(); ++i) {
      const OperatingPoint& p = test[i];
      const double measured = p.mean.at("air_mass_flow") * 120.0 * e.gas_constant *
                              p.mean.at("manifold_temperature") /
                              (e.DisplacedVolume() * p.mean.at("engine_speed") / kRpm *
                               p.mean.at("manifold_pressure"));
      ve_errors.push_back(std::abs(eta[i] / measured - 1.0) * 100.0);
    }
  }
  EXPECT_LE(Quantile(ve_errors, 0.5), 2.0);
  EXPECT_LE(Quantile(ve_errors, 0.95), 5.0);
  std::printf("Pm/P_in cut %.2f\n", cut);
  std::printf("CV relative flow error: throttle median %.2f / p95 %.2f %%, VE %.2f / %.2f %%\n",
              Quantile(throttle_errors, 0.5), Quantile(throttle_errors, 0.95),
              Quantile(ve_errors, 0.5), Quantile(ve_errors, 0.95));
}

}  // namespace
}  // namespace mvemcal
