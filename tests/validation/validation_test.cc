// Validation: eq 6.5 against the thesis' own table 6.1; the table-6.1 rows against the
// traces they are read from; the closure solver against the integrator (an open-loop run at
// the measured angle and a held speed settles at the root-found manifold pressure); the
// delta-method +/- against a Monte Carlo run with many samples (seed 7); the lookup-table
// model against the measurements it is built from.

#include "validation/validation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "data/dynolog/steady_state.h"
#include "fitters/select/candidates.h"
#include "common/bundled_fit.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "fitters/tables/lookup_model.h"
#include "model/common/error.h"
#include "sim/steady_state.h"

namespace mvemcal {
namespace {

// `fit all` of the bundled engine, with the throttle of the run's choice (g.poly3 *
// f.hendricks, first by CV and physically plausible; fit all's lowest-AICc g.cos3 is not
// monotone, and a g that is not monotone has two steady throttle angles for one flow).
struct Bundled {
  Dataset dataset = testing::BundledDataset();
  ParameterSet params = [this] {
    ParameterSet set = testing::BundledFitAll();
    const EngineSpec& e = dataset.engine;
    ThrottleFitOptions o;
    o.g_form = "g.poly3";
    o.f_form = "f.hendricks";
    // At 0.98, not the cut chosen for this form (0.95): there the widest fitted angle is 45
    // deg, M_thr is g's extrapolation to its 90 deg normalisation, and M_thr * g is so
    // nonlinear in the coefficients that the delta method's throttle angle deviation is 40 %
    // below the Monte Carlo's. These tests are of the propagation, on a near-linear fit.
    o.max_pressure_ratio = 0.98;
    set.slots["throttle"] = ToSlotParameters(
        FitThrottle(ThrottlePointsFromLogs({dataset.LogsFor("throttle").front()},
                                           e.ambient_pressure, e.ambient_temperature, {}),
                    e.FormConstants(), o));
    return set;
  }();
};

const Bundled& Get() {
  static const Bundled b;
  return b;
}

TEST(Validation, ErrorPercentReproducesTheThesisTable61) {
  // Table 6.1 of the thesis: simulation, experimental, error %.
  const double rows[][3] = {{0.006, 0.011, -83.33}, {0.0388, 0.0391, -0.77}, {0.0421, 0.0401, 4.75},
                            {0.07, 0.064, 8.57},    {0.794, 0.814, -2.52},   {0.44, 0.437, 0.68},
                            {2.532, 3.611, -42.61}, {29.34, 27.69, 5.62},    {13.13, 20.02, -52.48},
                            {62.71, 58.37, 6.92}};
  for (const auto& r : rows) EXPECT_NEAR(ErrorPercent(r[0], r[1]), r[2], 0.006) << r[0];
}

TEST(Validation, Table61RowsAreReadFromTheTracesAtPhaseEnds) {
  const Bundled& b = Get();
  ValidationOptions o;
  o.scenarios = {DefaultScenarios()[0]};
  o.uncertainty = false;
  const ValidationResult v = Validate(b.params, LookupTableParameters(testing::BundledCampaign()),
                                      testing::BundledCampaign(), o);
  // 7 quantities x 3 phases (2000 rpm, 3000 rpm, 3000 rpm + load).
  ASSERT_EQ(v.table61.size(), 21u);
  // The bundled dataset has the measured run of this case: experimental is its median over
  // the last 5 s of each phase, the lookup-table model a second reference.
  ASSERT_NE(v.measured[0], nullptr);
  const DynoLog& run = *v.measured[0];
  for (const Table61Row& r : v.table61) {
    EXPECT_EQ(r.experimental_source, "measured run");
    if (r.quantity == "thermal efficiency") {
      EXPECT_TRUE(std::isnan(r.experimental));  // not measured on a dyno
      continue;
    }
    EXPECT_DOUBLE_EQ(r.error_pct, (r.simulation - r.experimental) / r.simulation * 100.0);
    if (r.quantity == "manifold pressure") {
      EXPECT_NEAR(r.simulation, v.simulation[0].At(r.time).state[kPm] * 1e-3, 1e-12);
      EXPECT_NEAR(r.lookup_model, v.experimental[0].At(r.time).state[kPm] * 1e-3, 1e-12);
      std::vector<double> window;
      for (size_t i = 0; i < run.rows(); ++i) {
        const double t = run.at("time")[i];
        if (t >= r.time - 5.0 && t <= r.time) window.push_back(run.at("manifold_pressure")[i]);
      }
      ASSERT_EQ(window.size() % 2, 1u);  // 10 Hz: 51 samples, one middle
      std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
      EXPECT_NEAR(r.experimental, window[window.size() / 2] * 1e-3, 1e-12);
    }
    if (r.quantity == "throttle angle" && r.phase == "3000 rpm") {
      EXPECT_EQ(r.time, 100.0);
    }
  }
  // The phase ends are steady: the fitted model's rows equal its algebraic steady state.
  const Mvem m = Mvem::FromParameterSet(b.params);
  const MvemInputs u = ScenarioInputs(m, o.scenarios[0], 100.0, 60.0);
  const std::vector<double> steady = SteadyQuantities(m, u.speed_reference, u);
  for (const Table61Row& r : v.table61) {
    if (r.phase != "3000 rpm") continue;
    const size_t q =
        static_cast<size_t>(std::find_if(Table61Quantities().begin(), Table61Quantities().end(),
                                         [&](const auto& p) { return p.first == r.quantity; }) -
                            Table61Quantities().begin());
    EXPECT_NEAR(r.simulation, steady[q], 1e-4 * std::abs(steady[q])) << r.quantity;
  }
}

TEST(Validation, ClosureSolverAgreesWithTheIntegrator) {
  const Bundled& b = Get();
  Mvem m = Mvem::FromParameterSet(b.params);
  m.set_inertia(1e15);  // the speed is held
  for (double rpm : {1500.0, 3500.0, 5500.0}) {
    const double speed = rpm / kRadPerSecToRpm, angle = 25.0 * kDegToRad;
    Scenario s;
    s.initial_speed = speed;
    s.end_time = 20.0;
    s.output_interval = 1.0;
    s.trace_time = {0.0, 100.0};
    s.trace_throttle = {angle, angle};
    const Trace t = Simulate(m, s);
    const MvemInputs u = ScenarioInputs(m, s, 20.0, 0.0);
    const SteadyPoint p = SteadyStateAtAngle(m, speed, angle, u);
    ASSERT_TRUE(p.ok) << p.why;
    EXPECT_NEAR(t.samples.back().state[kPm], p.manifold_pressure, 1e-6 * p.manifold_pressure)
        << rpm;
    EXPECT_NEAR(p.signals.throttle_flow, p.signals.engine_flow, 1e-9 * p.signals.engine_flow);
  }
}

// The steady states the exact delta method is checked at: the three kinds of solve.
std::vector<SteadyQuery> CheckQueries(const Mvem& m) {
  MvemInputs u;
  u.ambient_pressure = m.engine().ambient_pressure;
  u.ambient_temperature = m.engine().ambient_temperature;
  std::vector<SteadyQuery> out;
  SteadyQuery q;
  q.inputs = u;
  q.speed = 3000.0 / kRadPerSecToRpm;
  out.push_back(q);  // at the load, the spark map's spark
  q.inputs.spark_advance = 25.0 * kDegToRad;
  q.speed = 4200.0 / kRadPerSecToRpm;
  out.push_back(q);
  q.kind = SteadyQuery::Kind::kAtAngle;
  q.angle = 20.0 * kDegToRad;
  q.speed = 2500.0 / kRadPerSecToRpm;
  out.push_back(q);
  q.kind = SteadyQuery::Kind::kAtBrakePower;
  q.brake_power = 15e3;
  q.inputs.spark_advance = NAN;
  q.inputs.spark_mbt = true;  // the MBT of the fitted eta_i: its parameters through the vertex
  out.push_back(q);
  return out;
}

TEST(Validation, ExactDeltaMethodMatchesCentralDifferences) {
  // The Jets through the parameters and the implicit function theorem through the solve
  // against central differences of whole re-solves (an independent numerical derivative).
  const Bundled& b = Get();
  const std::vector<SteadyQuery> queries = CheckQueries(Mvem::FromParameterSet(b.params));
  std::vector<double> values;
  const DeltaMethodResult exact =
      SteadyDeltaMethod(b.params, queries, Table61QuantitiesJet, &values);
  const DeltaMethodResult numeric = DeltaMethod(b.params, [&](const Mvem& m) {
    std::vector<double> out;
    for (const SteadyQuery& q : queries) {
      const SteadyPoint p = SolveSteady(m, q);
      const std::vector<double> v = SteadyQuantities(m, p.speed, q.inputs);
      if (q.kind == SteadyQuery::Kind::kAtLoad) {
        out.insert(out.end(), v.begin(), v.end());
        continue;
      }
      // Other solves: the table-6.1 quantities of that point (SteadyQuantities solves at
      // the load), from its own signals.
      EXPECT_TRUE(p.ok) << p.why;
      out.insert(out.end(), {p.signals.throttle_flow, p.signals.eta_v, p.signals.eta_i,
                             p.signals.brake_power * 1e-3, p.manifold_pressure * 1e-3,
                             p.signals.throttle_angle * kRadToDeg, p.signals.brake_torque});
    }
    return out;
  });
  ASSERT_EQ(exact.std.size(), numeric.std.size());
  size_t compared = 0;
  for (size_t i = 0; i < exact.std.size(); ++i) {
    EXPECT_TRUE(std::isfinite(values[i])) << i;
    EXPECT_EQ(exact.undetermined[i], numeric.undetermined[i]) << i;
    if (std::isnan(numeric.std[i])) continue;
    ++compared;
    // (Where the value is given, the brake power carrying a demand, central differences
    // leave a rounding noise of 1e-13 of it.)
    EXPECT_NEAR(exact.std[i], numeric.std[i], 1e-4 * numeric.std[i] + 1e-12 * std::abs(values[i]))
        << Table61Quantities()[i % 7].first << " of query " << i / 7;
  }
  EXPECT_GE(compared, 20u);
}

TEST(Validation, DeltaMethodMatchesMonteCarlo) {
  const Bundled& b = Get();
  auto f = [](const Mvem& m) {
    MvemInputs u;
    u.ambient_pressure = m.engine().ambient_pressure;
    u.ambient_temperature = m.engine().ambient_temperature;
    // A given spark: the spark map's uncertainty reaches eta_i only at second order where
    // the map runs the engine at its efficiency vertex (first derivative zero), which the
    // delta method cannot see and the Monte Carlo does (8.2e-5 against 1.1e-4 there).
    u.spark_advance = 25.0 * kDegToRad;
    return SteadyQuantities(m, 3000.0 / kRadPerSecToRpm, u);
  };
  SteadyQuery query;
  query.speed = 3000.0 / kRadPerSecToRpm;
  query.inputs.ambient_pressure = b.params.engine.ambient_pressure;
  query.inputs.ambient_temperature = b.params.engine.ambient_temperature;
  query.inputs.spark_advance = 25.0 * kDegToRad;
  const std::vector<double> delta = SteadyDeltaMethod(b.params, {query}, Table61QuantitiesJet).std;
  const std::vector<double> mc = MonteCarloStd(b.params, f, 2000, 7);
  ASSERT_EQ(delta.size(), mc.size());
  size_t compared = 0;
  for (size_t q = 0; q < delta.size(); ++q) {
    // Values that depend on the rank-deficient thermal parameters have no delta-method
    // standard deviation (NaN; the Monte Carlo, drawing from the same covariance, leaves them
    // out silently): compared where it is determined.
    if (std::isnan(delta[q])) continue;
    ++compared;
    // 2000 samples: the sample standard deviation is within ~3 % (1 sigma) of the truth;
    // allow 15 % for that and the mild nonlinearity.
    EXPECT_NEAR(delta[q], mc[q], 0.15 * mc[q] + 1e-12) << Table61Quantities()[q].first;
    EXPECT_GT(mc[q], 0.0) << Table61Quantities()[q].first;
  }
  EXPECT_GE(compared, 2u);
}

TEST(Validation, PlusMinusIsNotDeterminedWhereAValueDependsOnRankDeficientParameters) {
  // The printed 22-parameter Hendricks eta_i carries one overall scale in four places (h1,
  // h4, the lambda branches, h13), so its fit is rank deficient on any data: the fit says so
  // and leaves parameters without a standard error. A steady value that moves with them
  // (eta_i, and the air flow and Pm that carry the load) has no +/-: NaN and the parameters
  // named by slot, never a number that leaves them out. Net brake power at a loaded steady
  // state equals the dyno load, whatever eta_i: its +/- is determined (by the load fit).
  const Bundled& b = Get();
  std::vector<DynoLog> logs = b.dataset.LogsFor("thermal");
  for (const DynoLog& m : b.dataset.LogsFor("friction")) logs.push_back(m);
  SlotFitRequest request;
  request.slot = "thermal";
  request.form = "eta_i.hendricks";
  nlohmann::json set = ParameterSetToJson(b.params);
  set["slots"]["thermal"] =
      ToJson(FitSlot(SlotPointsFromLogs("thermal", logs), b.dataset.engine, request));
  const ParameterSet params = ParseParameterSet(set, "the full Hendricks thermal fit");
  ASSERT_FALSE(params.at("thermal").undetermined.empty());
  SteadyQuery query;
  query.speed = 3000.0 / kRadPerSecToRpm;
  query.inputs.ambient_pressure = params.engine.ambient_pressure;
  query.inputs.ambient_temperature = params.engine.ambient_temperature;
  const DeltaMethodResult r = SteadyDeltaMethod(params, {query}, Table61QuantitiesJet);
  const auto& q = Table61Quantities();
  ASSERT_EQ(r.std.size(), q.size());
  for (size_t i = 0; i < q.size(); ++i) {
    if (q[i].first == "thermal efficiency" || q[i].first == "throttle air mass flow" ||
        q[i].first == "manifold pressure") {
      EXPECT_TRUE(std::isnan(r.std[i])) << q[i].first;
      EXPECT_NE(r.undetermined[i].find("thermal: "), std::string::npos) << q[i].first;
    }
    if (q[i].first == "net (brake) power") {
      EXPECT_TRUE(std::isfinite(r.std[i]) && r.std[i] > 0.0) << r.undetermined[i];
      EXPECT_TRUE(r.undetermined[i].empty()) << r.undetermined[i];
    }
  }
}

TEST(Validation, LookupTablesReproduceTheMeasurements) {
  const Bundled& b = Get();
  const Mvem table = Mvem::FromParameterSet(LookupTableParameters(testing::BundledCampaign()));
  const EngineSpec& e = b.dataset.engine;
  const ThrottlePoints tp = ThrottlePointsFromLogs({b.dataset.LogsFor("throttle").front()},
                                                   e.ambient_pressure, e.ambient_temperature, {});
  std::vector<double> err;
  MvemInputs u;
  u.ambient_pressure = e.ambient_pressure;
  u.ambient_temperature = e.ambient_temperature;
  for (size_t i = 0; i < tp.size(); ++i) {
    if (tp.pressure_ratio[i] > 0.95) continue;  // the table's steep edge at Pm = P0
    const double m = table.ThrottleFlow(tp.angle[i], tp.pressure_ratio[i] * e.ambient_pressure, u);
    err.push_back(std::abs(m * tp.ambient_factor[i] - tp.flow[i]) / tp.flow[i]);
  }
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 0.03);  // median within 3 %
}

// The lookup-table model is a parameter set like a fitted one: written to JSON and read back
// it gives the same model (the steady state at the chapter-6 operating point to 1e-12), and a
// table whose axes do not match its cells is refused with the slot named.
TEST(Validation, LookupTableParameterSetRoundTripsThroughJson) {
  const Bundled& b = Get();
  const ParameterSet set = LookupTableParameters(testing::BundledCampaign());
  for (const char* slot : {"throttle", "ve", "thermal", "losses", "load"}) {
    EXPECT_EQ(set.at(slot).form_id, "table") << slot;
  }
  const ParameterSet back = ParseParameterSet(ParameterSetToJson(set), "tables.json");
  // A reference, not an estimate: nothing undetermined, no covariance, before and after.
  for (const ParameterSet* s : {&set, &back}) {
    EXPECT_TRUE(s->at("ve").undetermined.empty());
    EXPECT_EQ(s->at("ve").covariance.rows(), static_cast<Eigen::Index>(s->at("ve").values.size()));
    EXPECT_EQ(s->at("ve").covariance.norm(), 0.0);
  }
  SteadyQuery q;
  q.kind = SteadyQuery::Kind::kAtAngle;
  q.speed = 3000.0 / kRadPerSecToRpm;
  q.angle = 20.0 * kDegToRad;
  q.inputs.ambient_pressure = b.dataset.engine.ambient_pressure;
  q.inputs.ambient_temperature = b.dataset.engine.ambient_temperature;
  const SteadyPoint a = SolveSteady(Mvem::FromParameterSet(set), q);
  const SteadyPoint c = SolveSteady(Mvem::FromParameterSet(back), q);
  ASSERT_TRUE(a.ok && c.ok);
  EXPECT_NEAR(c.manifold_pressure, a.manifold_pressure, 1e-12 * a.manifold_pressure);
  EXPECT_NEAR(c.signals.brake_torque, a.signals.brake_torque,
              1e-12 * std::abs(a.signals.brake_torque));

  nlohmann::json j = ParameterSetToJson(set);
  j["slots"]["ve"]["table"]["y_nodes"].erase(0);
  try {
    ParseParameterSet(j, "tables.json");
    ADD_FAILURE() << "a table with a missing node was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("slots.ve: the table has"), std::string::npos) << e.what();
  }
  j = ParameterSetToJson(set);
  std::swap(j["slots"]["load"]["table"]["x_nodes"][0], j["slots"]["load"]["table"]["x_nodes"][1]);
  EXPECT_THROW(ParseParameterSet(j, "tables.json"), InputError);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// Load-driven closure inverts the angle-driven steady state: at the brake power the model
// delivers at an angle (below the flat top of the throttle, where the angle is determined),
// the load-driven solve returns that angle, Pm and flow.
TEST(Validation, LoadDrivenSteadyStateInvertsTheAngleDrivenOne) {
  const Bundled& b = Get();
  const Mvem m = Mvem::FromParameterSet(b.params);
  MvemInputs u;
  u.ambient_pressure = m.engine().ambient_pressure;
  u.ambient_temperature = m.engine().ambient_temperature;
  for (double rpm : {1500.0, 3000.0, 4500.0}) {
    for (double deg : {12.0, 20.0, 30.0}) {
      const double w = rpm / kRadPerSecToRpm;
      const SteadyPoint a = SteadyStateAtAngle(m, w, deg * kDegToRad, u);
      ASSERT_TRUE(a.ok) << a.why;
      const SteadyPoint l = SteadyStateAtBrakePower(m, w, a.signals.brake_power, u);
      ASSERT_TRUE(l.ok) << l.why;
      EXPECT_NEAR(l.angle * kRadToDeg, deg, 1e-6 * deg) << rpm;
      EXPECT_NEAR(l.manifold_pressure, a.manifold_pressure, 1e-6 * a.manifold_pressure) << rpm;
      EXPECT_NEAR(l.signals.engine_flow, a.signals.engine_flow, 1e-6 * a.signals.engine_flow);
    }
  }
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

ClosurePoint PointAt(double rpm, double pressure_ratio) {
  ClosurePoint c;
  c.speed_rpm = rpm;
  c.pressure_ratio = c.throttle_pressure_ratio = pressure_ratio;
  return c;
}

TEST(Validation, ClosureRegionsFollowTheData) {
  // A boosted engine logged at 1500-5400 rpm up to Pm/P0 = 2: the bands are thirds of that
  // range (1500-2800-4100-5400), and the points above ambient are their own region.
  std::vector<ClosurePoint> boosted = {PointAt(1500, 0.3), PointAt(2000, 1.6), PointAt(3000, 0.9),
                                       PointAt(4000, 2.0), PointAt(5400, 0.5), PointAt(5400, 1.3)};
  const std::vector<std::string> regions = AssignRegions(&boosted);
  EXPECT_EQ(regions,
            (std::vector<std::string>{
                "low speed (1500-2800 rpm), part load", "low speed (1500-2800 rpm), boost",
                "mid speed (2800-4100 rpm), high load", "mid speed (2800-4100 rpm), boost",
                "high speed (4100-5400 rpm), part load", "high speed (4100-5400 rpm), boost"}));
  EXPECT_EQ(boosted[3].region, "mid speed (2800-4100 rpm), boost");
  // A naturally aspirated engine's wide-open point just above ambient is high load, not boost.
  std::vector<ClosurePoint> na = {PointAt(800, 1.02), PointAt(6500, 0.2)};
  AssignRegions(&na);
  EXPECT_EQ(na[0].region, "low speed (800-2700 rpm), high load");
  EXPECT_EQ(na[1].region, "high speed (4600-6500 rpm), part load");
}

// A ve map on 1000-3000 rpm x 20-100 kPa: of four points two lie outside it (800 rpm, and
// 110 kPa), two inside or on its edge; the note gives the count and the range in rpm and kPa.
TEST(Validation, PointsOutsideAMapGridAreCounted) {
  ParameterSet set;
  SlotParameters ve;
  ve.slot = "ve";
  ve.form_id = "ve.map";
  ve.grid.speed = {1000 / kRadPerSecToRpm, 2000 / kRadPerSecToRpm, 3000 / kRadPerSecToRpm};
  ve.grid.pressure = {20e3, 60e3, 100e3};
  set.slots["ve"] = ve;
  std::vector<ClosurePoint> points = {PointAt(800, 0.5), PointAt(2000, 1.1), PointAt(2000, 0.5),
                                      PointAt(3000, 1.0)};
  for (ClosurePoint& c : points) c.measured_pm = c.pressure_ratio * 100.0;  // kPa
  const std::vector<std::string> notes = OutsideGridNotes(set, points, "fitted model");
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("2 of 4 closure points lie outside the ve slot's grid "
                          "(engine_speed 1000-3000 rpm x manifold_pressure 20-100 kPa)"),
            std::string::npos)
      << notes[0];
  points.erase(points.begin(), points.begin() + 2);
  EXPECT_TRUE(OutsideGridNotes(set, points, "fitted model").empty());
}

}  // namespace
}  // namespace mvemcal
