// Model selection: on data generated from a known form with noise (Random = std::mt19937_64
// with the seed given per test, synth/reference_engine.h), that form ranks first by
// cross-validated RMSE and holds most of the Akaike weight, slot by slot; on the bundled
// engine (truth outside every family) the top of the ranking is stable across fold seeds and
// every candidate is listed; folds are deterministic; a failing candidate does not abort, a
// programming error does.

#include "fitters/select/compare.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "data/dynolog/dataset.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/steady_state.h"
#include "data/synth/reference_engine.h"
#include "fitters/core/folds.h"
#include "fitters/select/calibrate.h"
#include "fitters/select/candidates.h"
#include "model/common/error.h"
#include "model/forms/registry.h"

namespace mvemcal {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kRpm = 2.0 * 3.14159265358979323846 / 60.0;
const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

// Throttle points from M_thr * g(phi) * f(pr) with 1 % relative noise.
ThrottlePoints ThrottleData(const std::string& g_id, const std::vector<double>& g_params,
                            const std::string& f_id, const std::vector<double>& f_params,
                            uint64_t seed) {
  const Constants c = synth::ReferenceEngineSpec().FormConstants();
  const FormInfo& g = RequireForm(g_id, Slot::kThrottleAngle);
  const FormInfo& f = RequireForm(f_id, Slot::kPressure);
  const double g_open = g.Evaluate1(c, g_params, {c.open_angle});
  synth::Random rng(seed);
  ThrottlePoints points;
  for (int deg = 10; deg <= 88; deg += 3) {
    for (double pr = 0.1; pr <= 0.95; pr += 0.085) {
      const double phi = deg * kDeg;
      const double m = 0.12 * g.Evaluate1(c, g_params, {phi}) / g_open *
                       f.Evaluate1(c, f_params, {pr}) * (1.0 + 0.01 * rng.Normal());
      points.angle.push_back(phi);
      points.pressure_ratio.push_back(pr);
      points.ambient_factor.push_back(1.0);
      points.flow.push_back(m);
    }
  }
  return points;
}

TEST(FoldAssignment, DeterministicBalancedAndSeeded) {
  const std::vector<int> a = FoldAssignment(103, 5, 7);
  EXPECT_EQ(a, FoldAssignment(103, 5, 7));
  EXPECT_NE(a, FoldAssignment(103, 5, 8));
  std::vector<int> size(5, 0);
  for (int f : a) ++size[static_cast<size_t>(f)];
  for (int s : size) EXPECT_TRUE(s == 20 || s == 21) << s;
}

TEST(Compare, ThrottleTruthRanksFirst) {
  // g.hendricks_cos2 (4.14 shape with two free coefficients) x f.cho_hedrick, seed 11.
  const FormInfo& g = RequireForm("g.hendricks_cos2", Slot::kThrottleAngle);
  const FormInfo& f = RequireForm("f.cho_hedrick", Slot::kPressure);
  const ThrottlePoints points = ThrottleData(g.id, g.DefaultParams(), f.id, f.DefaultParams(), 11);
  const Constants c = synth::ReferenceEngineSpec().FormConstants();
  const ComparisonResult r =
      Compare(ThrottleComparison(points, c, {}, ThrottleFitOptions{}), CompareOptions{});
  ASSERT_FALSE(r.ranked.empty());
  EXPECT_EQ(r.ranked.front().id, "g.hendricks_cos2*f.cho_hedrick");
  double weight = 0.0;
  for (const CandidateScore& s : r.ranked) {
    if (s.id == "g.hendricks_cos2*f.cho_hedrick") weight = s.akaike_weight;
  }
  EXPECT_GT(weight, 0.5);
  // The truth's CV RMSE is the noise level (1 % relative).
  EXPECT_NEAR(r.ranked.front().cv_rmse, 0.01, 0.002);
}

TEST(Compare, PressureTruthRanksFirst) {
  // g.poly2 (literature) x f.hendricks with p1 = 0.6, p2 = 3.0, seed 12; the comparison's g
  // is the generating one.
  const FormInfo& g = RequireForm("g.poly2", Slot::kThrottleAngle);
  const ThrottlePoints points =
      ThrottleData(g.id, g.DefaultParams(), "f.hendricks", {0.6, 3.0}, 12);
  const Constants c = synth::ReferenceEngineSpec().FormConstants();
  CandidateSelection selection;
  selection.pressure_g_form = "g.poly2";
  const ComparisonResult r =
      Compare(PressureComparison(points, c, selection, ThrottleFitOptions{}), CompareOptions{});
  ASSERT_EQ(r.ranked.size() + r.failed.size(), FormsOf(Slot::kPressure).size());
  EXPECT_EQ(r.ranked.front().id, "f.hendricks");
  EXPECT_GT(r.ranked.front().akaike_weight, 0.5);
  // The isentropic standard scores zero against itself.
  for (const CandidateScore& s : r.ranked) {
    if (s.id == "f.isentropic") {
      EXPECT_LT(s.extras.at("isentropic_max"), 1e-12);
    }
  }
}

// Steady points of a fired map: speed-density air flow with eta_v from ve.hendricks_linear
// (0.80, 0.10, 0.02, -0.004), brake power from `thermal` (literature parameters) minus the
// literature losses, 0.5 % noise on flow and torque.
std::vector<OperatingPoint> MapPoints(const std::string& thermal, uint64_t seed) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const Constants c = e.FormConstants();
  const FormInfo& ve = RequireForm("ve.hendricks_linear", Slot::kVolumetricEfficiency);
  const FormInfo& eta = RequireForm(thermal, Slot::kThermalEfficiency);
  const FormInfo& fr = RequireForm("friction.hendricks", Slot::kFriction);
  const FormInfo& pu = RequireForm("pumping.hendricks", Slot::kPumping);
  synth::Random rng(seed);
  std::vector<OperatingPoint> points;
  for (int rpm = 1000; rpm <= 6000; rpm += 500) {
    for (int kpa = 30; kpa <= 100; kpa += 10) {
      const double n = rpm * kRpm, pm = kpa * 1e3, tm = 300.0;
      const double lambda = 0.9 + 0.2 * rng.Uniform();
      const double spark = (15.0 + 25.0 * rng.Uniform()) * kDeg;
      const double eta_v = ve.Evaluate1(c, {0.80, 0.10, 0.02, -0.004}, {n, pm});
      const double air = eta_v * e.DisplacedVolume() * rpm * pm / (120.0 * e.gas_constant * tm);
      const double fuel = air / (lambda * e.fuel.stoichiometric_afr);
      std::vector<double> x = {n, pm, lambda, spark};
      x.resize(eta.inputs.size());
      const double pb =
          eta.Evaluate1(c, eta.DefaultParams(), x) * e.fuel.lower_heating_value * fuel -
          fr.Evaluate1(c, fr.DefaultParams(), {n, pm}) -
          pu.Evaluate1(c, pu.DefaultParams(), {n, pm});
      OperatingPoint p;
      p.mean = {
          {"engine_speed", n},
          {"manifold_pressure", pm},
          {"manifold_temperature", tm},
          {"ambient_pressure", 100e3},
          {"ambient_temperature", 300.0},
          {"lambda", lambda},
          {"spark_advance", spark},
          {"air_mass_flow", air * (1.0 + 0.005 * rng.Normal())},
          {"fuel_mass_flow", fuel},
          {"brake_torque", pb / n * (1.0 + 0.005 * rng.Normal())},
          {"load_power", 0.5 * std::pow(rpm / 1000.0, 3) * 1e3 * (1.0 + 0.01 * rng.Normal())}};
      points.push_back(p);
    }
  }
  return points;
}

TEST(Compare, VeTruthRanksFirstAmongRegressionsAndMap) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const ComparisonResult r =
      Compare(SlotComparison("ve", MapPoints("eta_i.chang", 21), e, {}), CompareOptions{});
  ASSERT_EQ(r.ranked.size() + r.failed.size(), FormsOf(Slot::kVolumetricEfficiency).size());
  EXPECT_EQ(r.ranked.front().id, "ve.hendricks_linear");
  EXPECT_GT(r.ranked.front().akaike_weight, 0.5);
  // The map is in the ranking, smoothed (fewer effective parameters than its cells).
  bool map_seen = false;
  for (const CandidateScore& s : r.ranked) {
    if (s.id == "ve.map") {
      map_seen = true;
      EXPECT_LT(s.k, s.fit.params.size() / 2);
    }
  }
  EXPECT_TRUE(map_seen);
}

TEST(Compare, ThermalTruthRanksFirstWithKnownLosses) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  CandidateSelection selection;
  selection.pumping_form = "pumping.hendricks";  // the data's losses
  for (const char* id : {"friction.hendricks", "pumping.hendricks"}) {
    const FormInfo& f = *FindForm(id);
    for (const Parameter& p : f.params) selection.fixed_losses[p.name] = p.value;
  }
  const ComparisonResult r = Compare(
      SlotComparison("thermal", MapPoints("eta_i.chang", 22), e, selection), CompareOptions{});
  ASSERT_EQ(r.ranked.size() + r.failed.size(), FormsOf(Slot::kThermalEfficiency).size());
  EXPECT_EQ(r.ranked.front().id, "eta_i.chang-friction.hendricks-pumping.hendricks");
  EXPECT_GT(r.ranked.front().akaike_weight, 0.5);
}

TEST(Compare, LoadCvRmseIsTheNoise) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const ComparisonResult r =
      Compare(SlotComparison("load", MapPoints("eta_i.chang", 23), e, {}), CompareOptions{});
  ASSERT_EQ(r.ranked.size(), 1u);
  EXPECT_EQ(r.ranked.front().id, "load.cubic");
  EXPECT_NEAR(r.ranked.front().cv_rmse, 0.01, 0.002);  // relative, 1 % noise
}

TEST(Compare, FailingCandidateIsListedNotFatal) {
  ComparisonProblem p;
  p.slot = "test";
  for (int i = 0; i < 40; ++i) {
    p.observed.push_back(2.0 + 0.1 * (i % 3));
    p.axis_value.push_back(i);
  }
  Candidate good;
  good.id = "mean";
  good.fit = [&p](const std::vector<size_t>& rows, const FitResult*) {
    FitResult r;
    double m = 0.0;
    for (size_t i : rows) m += p.observed[i];
    r.params.push_back({});
    r.params[0].value = m / static_cast<double>(rows.size());
    r.termination = FitTermination::kConverged;
    r.stats.n = rows.size();
    r.stats.k = 1;
    r.stats.rss = 1.0;
    r.stats.aicc = 1.0;
    return r;
  };
  good.predict = [&p](const FitResult& f) {
    return std::vector<double>(p.observed.size(), f.params[0].value);
  };
  Candidate bad = good;
  bad.id = "broken";
  bad.fit = [](const std::vector<size_t>&, const FitResult*) {
    return NotFitted("too few rows for this form");  // a status, not an exception
  };
  p.candidates = {bad, good};
  const ComparisonResult r = Compare(p, CompareOptions{});
  ASSERT_EQ(r.ranked.size(), 1u);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0].id, "broken");
  EXPECT_EQ(r.failed[0].failure, "too few rows for this form");
  EXPECT_DOUBLE_EQ(r.ranked[0].akaike_weight, 1.0);

  // A programming error is not a candidate's failure: it leaves Compare (from whichever of
  // its threads met it) for the command line's internal error.
  Candidate wrong = good;
  wrong.id = "bug";
  wrong.predict = [](const FitResult&) -> std::vector<double> {
    throw std::logic_error("PredictSlot: 2 values for 3 parameters");
  };
  p.candidates = {good, wrong};
  EXPECT_THROW(Compare(p, CompareOptions{}), std::logic_error);
}

TEST(Compare, BundledThrottleTopIsStableAcrossFoldSeeds) {
  const EngineSpec e = LoadEngineSpec(kDataset + "/engine.json");
  ReadOptions read;
  read.engine = &e;
  const DynoLog log = ReadDynoLog(kDataset + "/throttle_sweep.csv", read);
  const ComparisonProblem problem = ProblemFromLogs("throttle", {log}, e, {}, ThrottleFitOptions{});
  const size_t candidates = FormsOf(Slot::kThrottleAngle).size() * FormsOf(Slot::kPressure).size() +
                            FormsOf(Slot::kDischarge).size() * FormsOf(Slot::kThrottleArea).size();
  ASSERT_EQ(problem.candidates.size(), candidates);
  std::set<std::string> tops;
  for (unsigned long seed : {1ul, 2ul, 3ul}) {
    CompareOptions o;
    o.seed = seed;
    const ComparisonResult r = Compare(problem, o);
    EXPECT_EQ(r.ranked.size() + r.failed.size(), candidates);
    tops.insert(r.ranked.front().id);
  }
  EXPECT_EQ(tops.size(), 1u) << *tops.begin();
}

TEST(Compare, FrictionAndPumpingFromMotoringRecoverTheNoise) {
  // Motoring (fuel cut) points from the literature friction and pumping forms, noise of
  // 50 W on the loss power, seed 24.
  const EngineSpec e = synth::ReferenceEngineSpec();
  const Constants c = e.FormConstants();
  const FormInfo& fr = RequireForm("friction.hendricks", Slot::kFriction);
  const FormInfo& pu = RequireForm("pumping.hendricks", Slot::kPumping);
  synth::Random rng(24);
  std::vector<OperatingPoint> points;
  for (int rpm = 1000; rpm <= 6000; rpm += 250) {
    for (int kpa = 25; kpa <= 95; kpa += 35) {
      const double n = rpm * kRpm, pm = kpa * 1e3;
      const double loss = fr.Evaluate1(c, fr.DefaultParams(), {n, pm}) +
                          pu.Evaluate1(c, pu.DefaultParams(), {n, pm});
      OperatingPoint p;
      p.mean = {{"engine_speed", n},
                {"manifold_pressure", pm},
                {"brake_torque", -(loss + 50.0 * rng.Normal()) / n}};
      points.push_back(p);
    }
  }
  // The data's forms: each compared with the other as its companion.
  CandidateSelection selection;
  selection.forms = {"friction.hendricks", "pumping.hendricks"};
  selection.pumping_form = "pumping.hendricks";
  for (const char* slot : {"friction", "pumping"}) {
    const ComparisonResult r =
        Compare(SlotComparison(slot, points, e, selection), CompareOptions{});
    ASSERT_EQ(r.ranked.size(), 1u) << slot;
    EXPECT_EQ(r.ranked.front().id, "friction.hendricks+pumping.hendricks");
    EXPECT_NEAR(r.ranked.front().cv_rmse, 50.0, 10.0) << slot;
  }
}

// The orchestrator on the bundled campaign: the throttle sweep's foreign-named twin holds the
// same points and is not counted twice (a held-out point's twin would sit in every training
// fold); the thermal problem holds the fired map and the motoring runs.
TEST(Calibrate, EveryPointOnceAndTheLossesInTheThermalProblem) {
  const Dataset d = LoadDataset(kDataset);
  ASSERT_EQ(d.LogsFor("throttle").size(), 2u);
  const Calibration cal = Calibrate(d, {});
  const DynoLog sweep = d.LogsFor("throttle").front();
  const size_t sweep_points =
      ProblemFromLogs("throttle", {sweep}, d.engine, {}, ThrottleFitOptions{}).observed.size();
  size_t motoring = 0, fired = 0;
  for (const DynoLog& log : d.logs) {
    const size_t n = OperatingPoints(log, {}).size();
    if (log.path.find("motoring") != std::string::npos) motoring += n;
    if (log.path.find("speed_load_map") != std::string::npos) fired += n;
  }
  for (const SlotChoice& c : cal.slots) {
    if (c.slot == "throttle") {
      EXPECT_EQ(c.result.n, sweep_points);
    }
    if (c.slot == "thermal") {
      EXPECT_EQ(c.result.n, fired + motoring);
    }
    EXPECT_NE(c.picked(), nullptr) << c.slot;
    EXPECT_TRUE(c.validated) << c.slot << ": " << c.why;
  }
  EXPECT_GT(motoring, 0u);
  EXPECT_EQ(cal.fits.count("losses"), 0u);  // the losses travel with the thermal fit
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// compare's folds run the fit `mvemcal fit throttle` runs, with its limits, whatever the fit
// on all rows needed (a fold of the bundled sweep's g.cos3 x f.hendricks needs more than the
// 50 iterations compare once capped the folds at): the fold fit of every candidate is the
// direct fit on the fold's rows, to the last digit.
TEST(Compare, FoldFitsAreTheFitOfFitThrottle) {
  const Dataset d = LoadDataset(kDataset);
  const Constants c = d.engine.FormConstants();
  const ThrottlePoints points = ThrottlePointsFromLogs(
      {d.LogsFor("throttle").front()}, d.engine.ambient_pressure, d.engine.ambient_temperature, {});
  CandidateSelection selection;
  selection.forms = {"g.cos3*f.hendricks", "g.poly3*f.hendricks", "g.cos3*f.crossley_cook"};
  const ComparisonProblem problem = ThrottleComparison(points, c, selection, {});
  ASSERT_EQ(problem.candidates.size(), 3u);
  // The comparison's rows: Pm/P0 <= 0.98 (a comparison's default cut).
  const double cut = 0.98;
  std::vector<size_t> kept;
  for (size_t i = 0; i < points.size(); ++i) {
    if (points.pressure_ratio[i] <= cut) kept.push_back(i);
  }
  const ThrottlePoints used = SubsetOf(points, kept);
  ASSERT_EQ(problem.observed.size(), used.size());
  const std::vector<int> fold = FoldAssignment(used.size(), 5, 1);
  int most_iterations = 0;
  for (const Candidate& cand : problem.candidates) {
    const FitResult all = cand.fit(
        [&] {
          std::vector<size_t> rows(used.size());
          for (size_t i = 0; i < rows.size(); ++i) rows[i] = i;
          return rows;
        }(),
        nullptr);
    FitResult quick = all;
    quick.iterations = 1;  // a warm start that needed one iteration
    for (int k = 0; k < 5; ++k) {
      std::vector<size_t> rows;
      for (size_t i = 0; i < used.size(); ++i) {
        if (fold[i] != k) rows.push_back(i);
      }
      const FitResult in_compare = cand.fit(rows, &quick);
      ThrottleFitOptions o;
      o.max_pressure_ratio = 1.0;  // the rows are cut already
      o.g_form = cand.id.substr(0, cand.id.find('*'));
      o.f_form = cand.id.substr(cand.id.find('*') + 1);
      const FitResult direct = FitThrottle(SubsetOf(used, rows), c, o);
      EXPECT_EQ(in_compare.stats.rss, direct.stats.rss) << cand.id << " fold " << k;
      EXPECT_EQ(in_compare.iterations, direct.iterations) << cand.id << " fold " << k;
      most_iterations = std::max(most_iterations, direct.iterations);
    }
  }
  EXPECT_GT(most_iterations, 50);  // the case the old cap cut short
}

}  // namespace
}  // namespace mvemcal
