// The simulator against exact solutions and the algebraic steady state: manifold filling with
// constant flows is a first-order exponential; on the bundled engine's fitted parameter set
// (mvemcal fit all) the end of a long constant-speed run equals the root-found steady state
// within 1e-6 and the flows balance there; the PID reaches every chapter-6 setpoint without
// sustained oscillation, the throttle pins at 90 degrees on the big steps and anti-windup
// keeps the overshoot small.

#include "sim/simulator.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>

#include "common/bundled_fit.h"
#include "common/test_util.h"
#include "data/scenario/scenario_file.h"
#include "data/synth/reference_engine.h"
#include "model/common/error.h"
#include "model/forms/maps.h"
#include "model/params/parameter_set.h"
#include "model/units/quantities.h"
#include "sim/steady_state.h"

namespace mvemcal {
namespace {

constexpr double kRpm = 3.14159265358979323846 / 30.0;

const Mvem& Bundled() {
  static const Mvem model = Mvem::FromParameterSet(testing::BundledFitAll());
  return model;
}

class BothSteppers : public ::testing::TestWithParam<Stepper> {};

TEST_P(BothSteppers, ManifoldFillingIsTheExactExponential) {
  // Constant throttle flow m0 (a flat table), constant eta_v and a speed held by an inertia
  // of 1e15 kg m^2: dPm/dt = R Tm / Vm (m0 - a Pm), a = eta_v Vd n / (120 R Tm).
  const EngineSpec e = synth::ReferenceEngineSpec();
  Mvem m = Mvem::FromEngine(e);
  const double m0 = 0.02, eta_v = 0.85;
  m.throttle().kind = ThrottleSubmodel::Kind::kTable;
  m.throttle().table =
      SlotFunction::Table2D("flat", SimSignal::kThrottleAngle, SimSignal::kPressureRatio,
                            {0.0, 2.0}, {0.0, 2.0}, {m0, m0, m0, m0});
  m.ve() = SlotFunction::Table1D("flat", SimSignal::kEngineSpeed, {0.0, 1e4}, {eta_v, eta_v});
  m.eta_i() = SlotFunction::Table1D("flat", SimSignal::kEngineSpeed, {0.0, 1e4}, {0.3, 0.3});
  m.friction() = SlotFunction::Table1D("zero", SimSignal::kEngineSpeed, {0.0, 1e4}, {0.0, 0.0});
  m.load() = SlotFunction::Table1D("zero", SimSignal::kEngineSpeed, {0.0, 1e4}, {0.0, 0.0});
  m.set_inertia(1e15);
  Scenario s;
  s.end_time = 1.0;
  s.output_interval = 0.01;
  s.relative_tolerance = 1e-8;
  s.stepper = GetParam();
  s.trace_time = {0.0, 10.0};
  s.trace_throttle = {0.5, 0.5};  // open loop
  s.start_steady = false;         // the filling from ambient pressure is the exact solution
  const Trace trace = Simulate(m, s);
  const double n = s.initial_speed;
  const double rt_v = e.gas_constant * e.manifold_temperature / e.manifold_volume;
  const double a =
      eta_v * e.DisplacedVolume() * (n / kRpm) / (120.0 * e.gas_constant * e.manifold_temperature);
  const double p_inf = m0 / a, tau = 1.0 / (rt_v * a), p0 = e.ambient_pressure;
  double worst = 0.0;
  for (const TraceSample& x : trace.samples) {
    const double exact = p_inf + (p0 - p_inf) * std::exp(-x.time / tau);
    worst = std::max(worst, std::abs(x.state[kPm] - exact) / exact);
  }
  // Either stepper at relative tolerance 1e-8: the global error stays below 1e-6.
  EXPECT_LT(worst, 1e-6) << "tau " << tau;
  EXPECT_GT(trace.samples.size(), 100u);
}

TEST_P(BothSteppers, EndStateEqualsTheAlgebraicSteadyState) {
  const Mvem& m = Bundled();
  Scenario s;
  s.end_time = 300.0;
  s.output_interval = 10.0;
  s.stepper = GetParam();
  // Rosenbrock at its default tolerance (1e-4); Dormand-Prince needs 1e-9: held at its
  // stability limit in a steady state, its step control leaves an error of the order of
  // the tolerance (3e-5 at 1e-4) where Rosenbrock's error vanishes with the derivatives.
  if (GetParam() == Stepper::kDormandPrince5) s.relative_tolerance = 1e-9;
  s.initial_speed = 2500.0 * kRpm;
  const Trace trace = Simulate(m, s);
  const MvemInputs u = ScenarioInputs(m, s, s.end_time, 0.0);
  const SteadyPoint steady = SteadyStateAtLoad(m, u.speed_reference, u);
  ASSERT_TRUE(steady.ok) << steady.why;
  const TraceSample& end = trace.samples.back();
  EXPECT_NEAR(end.state[kPm], steady.manifold_pressure, 1e-6 * steady.manifold_pressure);
  EXPECT_NEAR(end.state[kSpeed], u.speed_reference, 1e-6 * u.speed_reference);
  EXPECT_NEAR(end.signals.throttle_angle, steady.angle, 1e-6 * steady.angle);
  // Mass balance: what the throttle passes the engine takes.
  EXPECT_NEAR(end.signals.throttle_flow, end.signals.engine_flow, 1e-6 * end.signals.engine_flow);
  // And the closure solver from that angle finds the same manifold pressure.
  const SteadyPoint closure = SteadyStateAtAngle(m, u.speed_reference, steady.angle, u);
  ASSERT_TRUE(closure.ok) << closure.why;
  EXPECT_NEAR(closure.manifold_pressure, steady.manifold_pressure, 1e-9 * steady.manifold_pressure);
}

// The boost input: a scenario's held throttle inlet pressure of 130 kPa (the JSON key) drives
// the model to the algebraic steady state with that upstream pressure, at a smaller throttle
// angle than the ambient's for the same load; a traced one is interpolated.
// A case name holding a comma, quotes and a line break stays one field of the trace CSV
// (RFC 4180, read back by the RFC's grammar): every record has the header's columns.
TEST(Simulator, TraceCsvQuotesTheCaseName) {
  Scenario s;
  s.name = "case, \"one\"\nline two";
  s.end_time = 1.0;
  s.output_interval = 0.5;
  const std::vector<std::vector<std::string>> rows =
      mvemcal::testing::ParseCsvRfc4180(TraceCsv({Simulate(Bundled(), s)}));
  ASSERT_GE(rows.size(), 3u);
  for (size_t r = 1; r < rows.size(); ++r) {
    ASSERT_EQ(rows[r].size(), rows[0].size()) << r;
    EXPECT_EQ(rows[r][0], s.name);
  }
}

TEST(Simulator, ABoostInputDrivesTheUpstreamPressure) {
  const Mvem& m = Bundled();
  const std::string path = ::testing::TempDir() + "/boost_scenario.json";
  std::ofstream(path) << R"({"name": "boost", "end_time": "200 s", "output_interval": "10 s",
      "initial_speed": "2500 rpm", "throttle_inlet_pressure": "130 kPa",
      "throttle_inlet_temperature": "315 K", "exhaust_pressure": "120 kPa"})";
  const std::vector<Scenario> scenarios = LoadScenarios(path);
  ASSERT_EQ(scenarios.size(), 1u);
  const Scenario& s = scenarios[0];
  EXPECT_DOUBLE_EQ(s.InletPressure(50.0), 130e3);
  const Trace trace = Simulate(m, s);
  const MvemInputs u = ScenarioInputs(m, s, s.end_time, 0.0);
  EXPECT_DOUBLE_EQ(u.inlet_pressure(), 130e3);
  EXPECT_DOUBLE_EQ(u.inlet_temperature(), 315.0);
  EXPECT_DOUBLE_EQ(u.back_pressure(), 120e3);
  const SteadyPoint steady = SteadyStateAtLoad(m, u.speed_reference, u);
  ASSERT_TRUE(steady.ok) << steady.why;
  const TraceSample& end = trace.samples.back();
  EXPECT_NEAR(end.state[kPm], steady.manifold_pressure, 1e-6 * steady.manifold_pressure);
  EXPECT_NEAR(end.signals.throttle_angle, steady.angle, 1e-6 * steady.angle);
  Scenario ambient = s;
  ambient.inlet_pressure = ambient.inlet_temperature = ambient.exhaust_pressure = NAN;
  const Trace na = Simulate(m, ambient);
  EXPECT_LT(end.signals.throttle_angle, na.samples.back().signals.throttle_angle);
  Scenario traced = s;
  traced.trace_time = {0.0, 100.0};
  traced.trace_inlet_pressure = {100e3, 140e3};
  EXPECT_DOUBLE_EQ(traced.InletPressure(50.0), 120e3);
}

// A measured load trace (a replayed run) replaces the load slot's model: at 2500 rpm the
// trace steps from 8 to 14 kW at 40 s, and each phase settles where the brake power equals
// the trace's load, not the load model's (p6 n^3, about 6.6 kW here).
TEST(ParameterSet, EditedValuesAndTheMapGridRoundTrip) {
  // A value edited in the typed set is what the file says and what the simulator runs; the
  // map's grid (the data's, not the registry's) comes back with it.
  ParameterSet set = testing::BundledFitAll();
  const Mvem before = Mvem::FromParameterSet(set);
  ASSERT_FALSE(set.at("ve").grid.empty());
  EXPECT_NE(set.at("ve").grid.pressure, DefaultMapPressureNodes());
  set.slots["throttle"].values[0] *= 1.1;  // M_thr
  const ParameterSet back = ParseParameterSet(ParameterSetToJson(set), "round trip");
  EXPECT_EQ(back.at("throttle").values, set.at("throttle").values);
  EXPECT_EQ(back.at("ve").grid.speed, set.at("ve").grid.speed);
  EXPECT_EQ(back.at("ve").grid.pressure, set.at("ve").grid.pressure);
  EXPECT_EQ(back.at("ve").names, set.at("ve").names);
  const Mvem after = Mvem::FromParameterSet(back);
  MvemInputs u;
  u.ambient_pressure = 100e3;
  u.ambient_temperature = 298.0;
  const double angle = 20.0 * kDegToRad, pm = 50e3;
  EXPECT_NEAR(after.ThrottleFlow(angle, pm, u) / before.ThrottleFlow(angle, pm, u), 1.1, 1e-12);
  double signals[kSimSignals] = {};
  signals[static_cast<int>(SimSignal::kEngineSpeed)] = 3500.0 / kRadPerSecToRpm;
  signals[static_cast<int>(SimSignal::kManifoldPressure)] = 43e3;
  EXPECT_EQ(after.ve()(after.constants(), signals), before.ve()(before.constants(), signals));
}

// A partial set's model has what the set has and nothing else: the manifold fit's throttle
// and ve are the full model's, eta_i, the losses and the load are absent (no placeholder
// values). In the model's signals an absent one is NaN, and so is all that depends on it;
// evaluated on its own it aborts at the place (a broken invariant).
TEST(Mvem, APartialSetLeavesWhatItLacksAbsent) {
  const ParameterSet& full = testing::BundledFitAll();
  ParameterSet part;
  part.engine = full.engine;
  part.slots["throttle"] = full.at("throttle");
  part.slots["ve"] = full.at("ve");
  const Mvem partial = Mvem::FromPartialParameterSet(part);
  MvemInputs u;
  u.ambient_pressure = full.engine.ambient_pressure;
  u.ambient_temperature = full.engine.ambient_temperature;
  const double angle = 20.0 * kDegToRad, pm = 50e3;
  EXPECT_EQ(partial.ThrottleFlow(angle, pm, u), Bundled().ThrottleFlow(angle, pm, u));
  double signals[kSimSignals] = {};
  signals[static_cast<int>(SimSignal::kEngineSpeed)] = 3500.0 / kRadPerSecToRpm;
  signals[static_cast<int>(SimSignal::kManifoldPressure)] = 43e3;
  EXPECT_EQ(partial.ve()(partial.constants(), signals),
            Bundled().ve()(Bundled().constants(), signals));
  EXPECT_TRUE(partial.eta_i().empty());
  EXPECT_TRUE(partial.friction().empty());
  EXPECT_TRUE(partial.pumping().empty());
  EXPECT_TRUE(partial.load().empty());
  EXPECT_DEATH(partial.eta_i()(partial.constants(), signals), "evaluated before it was set");
  MvemInputs at = u;
  at.throttle_override = angle;
  const SimState x = partial.InitialState(3000.0 * kRpm, at, pm, angle);
  SimState dx{};
  MvemSignals<double> s;
  partial.CalcTimeDerivatives(x.data(), at, dx.data(), &s);
  EXPECT_EQ(s.throttle_flow, Bundled().ThrottleFlow(angle, pm, at));
  EXPECT_TRUE(std::isfinite(s.eta_v) && std::isfinite(s.engine_flow));
  EXPECT_TRUE(std::isfinite(dx[kPm]));  // the manifold: all the manifold fit integrates
  EXPECT_TRUE(std::isnan(s.eta_i));
  EXPECT_TRUE(std::isnan(s.friction_power));
  EXPECT_TRUE(std::isnan(s.brake_power));
  EXPECT_TRUE(std::isnan(dx[kSpeed]));
  // The full model needs what the simulator runs: the same set is refused, naming the slot.
  try {
    Mvem::FromParameterSet(part);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no \"thermal\" slot"), std::string::npos) << e.what();
  }
}

// The simulator's inputs are the quantity table's: each a canonical quantity, set from a value
// where one is given, and where none is, what the table says stands in for it (the ambient for
// the throttle inlet and the exhaust, lambda's neutral 1) is what the model runs.
TEST(Mvem, ItsInputsAreTheQuantityTablesWithItsStandIns) {
  for (const InputQuantity& q : kInputQuantities) {
    SCOPED_TRACE(q.quantity);
    const QuantityInfo* info = FindQuantity(q.quantity);
    ASSERT_NE(info, nullptr);
    const MvemInputs given = InputsFrom(101e3, 290.0, [&](const char* name) {
      return std::string(name) == q.quantity ? 0.5 : NAN;
    });
    EXPECT_EQ(given.*q.member, 0.5);
    const MvemInputs none = InputsFrom(101e3, 290.0, [](const char*) { return NAN; });
    const double absent = none.*q.member;
    if (info->stands_in != nullptr) {
      EXPECT_TRUE(std::isnan(absent));  // the accessor gives the stand-in
      const std::string by = info->stands_in;
      const double stood = by == "ambient_pressure" ? 101e3 : 290.0;
      const double run = q.member == &MvemInputs::throttle_inlet_pressure ? none.inlet_pressure()
                         : q.member == &MvemInputs::throttle_inlet_temperature
                             ? none.inlet_temperature()
                             : none.back_pressure();
      EXPECT_EQ(run, stood);
    } else if (!std::isnan(info->neutral)) {
      EXPECT_EQ(absent, info->neutral);
    }
  }
  const MvemInputs none = InputsFrom(101e3, 290.0, [](const char*) { return NAN; });
  EXPECT_EQ(none.ambient_pressure, 101e3);
  EXPECT_EQ(none.ambient_temperature, 290.0);
  EXPECT_TRUE(std::isnan(none.spark_advance));  // the spark map, else MBT
}

TEST(Simulator, LoadTraceReplacesTheLoadModel) {
  const Mvem& m = Bundled();
  Scenario s;
  s.end_time = 120.0;
  s.initial_speed = 2500.0 * kRpm;
  s.trace_time = {0.0, 40.0, 40.1, 120.0};
  s.trace_speed.assign(4, s.initial_speed);
  s.trace_load = {8e3, 8e3, 14e3, 14e3};
  const Trace trace = Simulate(m, s);
  const TraceSample& first = trace.At(39.0);
  const TraceSample& end = trace.samples.back();
  EXPECT_NEAR(first.signals.brake_power, 8e3, 1e-3 * 8e3);
  EXPECT_NEAR(end.signals.brake_power, 14e3, 1e-3 * 14e3);
  EXPECT_NEAR(end.state[kSpeed], s.initial_speed, 1e-3 * s.initial_speed);
  // The load model alone would carry less.
  Scenario plain = s;
  plain.trace_load.clear();
  EXPECT_LT(Simulate(m, plain).samples.back().signals.brake_power, 8e3);
}

INSTANTIATE_TEST_SUITE_P(Simulator, BothSteppers,
                         ::testing::Values(Stepper::kRosenbrock4, Stepper::kDormandPrince5),
                         [](const auto& p) { return std::string(StepperName(p.param)); });

// The default stepper and tolerance against Dormand-Prince at 1e-10 over every chapter-6
// case: the whole trajectory (not only the steady ends) within 5e-4, the steady ends within
// 1e-6; and without a fuel film lambda is the scenario's exactly (a recomputed ratio rounded
// across 1 flips Hendricks' piecewise eta_lambda).
TEST(Simulator, DefaultStepperFollowsATightReference) {
  const Mvem& m = Bundled();
  for (const Scenario& s : DefaultScenarios()) {
    EXPECT_EQ(s.stepper, Stepper::kRosenbrock4);
    Scenario tight = s;
    tight.stepper = Stepper::kDormandPrince5;
    tight.relative_tolerance = 1e-10;
    const Trace fast = Simulate(m, s);
    const Trace ref = Simulate(m, tight);
    ASSERT_EQ(fast.samples.size(), ref.samples.size()) << s.name;
    double worst_pm = 0.0, worst_speed = 0.0;
    for (size_t i = 0; i < ref.samples.size(); ++i) {
      const TraceSample& a = fast.samples[i];
      const TraceSample& b = ref.samples[i];
      ASSERT_DOUBLE_EQ(a.time, b.time);
      worst_pm = std::max(worst_pm, std::abs(a.state[kPm] - b.state[kPm]) / b.state[kPm]);
      worst_speed =
          std::max(worst_speed, std::abs(a.state[kSpeed] - b.state[kSpeed]) / b.state[kSpeed]);
      ASSERT_EQ(a.signals.lambda, s.lambda) << s.name << " t " << a.time;
    }
    EXPECT_LT(worst_pm, 5e-4) << s.name;
    EXPECT_LT(worst_speed, 5e-4) << s.name;
    for (int i : {kPm, kSpeed}) {
      EXPECT_NEAR(fast.final_state[i], ref.final_state[i], 1e-6 * ref.final_state[i]) << s.name;
    }
    // Stiffness: the Rosenbrock steps grow through the steady phases where Dormand-Prince is
    // held by stability.
    EXPECT_LT(3 * fast.steps, ref.steps) << s.name;
  }
}

TEST(Simulator, PidReachesEverySetpointAndSaturatesOnBigSteps) {
  const Mvem& m = Bundled();
  for (Scenario s : DefaultScenarios()) {
    s.output_interval = 0.01;  // the saturation after the step lasts a fraction of a second
    const Trace trace = Simulate(m, s);
    for (const auto& [begin, end] : s.Phases()) {
      const MvemInputs u = ScenarioInputs(m, s, end, begin);
      // Settled at the end of the phase, no sustained oscillation over its last 10 s.
      double lo = 1e300, hi = -1e300;
      for (const TraceSample& x : trace.samples) {
        if (x.time < end - 10.0 || x.time > end - 1e-9) continue;
        lo = std::min(lo, x.state[kSpeed]);
        hi = std::max(hi, x.state[kSpeed]);
      }
      EXPECT_NEAR(trace.At(end - 1e-6).state[kSpeed] / kRpm, u.speed_reference / kRpm, 1.0)
          << s.name << " phase ending " << end;
      EXPECT_LT((hi - lo) / kRpm, 2.0) << s.name << " phase ending " << end;
    }
    double max_speed = 0.0, max_integral = -1e300;
    bool pinned = false;
    for (const TraceSample& x : trace.samples) {
      if (x.time < 60.0 || x.time > 70.0) continue;
      max_speed = std::max(max_speed, x.state[kSpeed]);
      max_integral = std::max(max_integral, x.state[kIntegral]);
      if (x.signals.controller_output > 90.0) {
        pinned = true;
        EXPECT_DOUBLE_EQ(x.signals.throttle_angle, m.constants().open_angle);
      }
    }
    const double target = s.speed.front().to;
    if (target >= 5000.0 * kRpm) {
      EXPECT_TRUE(pinned) << s.name << ": never pinned open";
    }
    // Anti-windup: the integral term stays within the throttle's range and the overshoot
    // after leaving saturation is small.
    EXPECT_LT(max_integral, 90.0) << s.name;
    EXPECT_LT(max_speed, 1.05 * target) << s.name;
  }
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// The model templated on the scalar: its Jacobian under the fitters' Jet equals central
// differences of the double model (the steady-state and stiffness analyses rely on it).
TEST(Simulator, JetJacobianMatchesFiniteDifferences) {
  const Mvem& m = Bundled();
  Scenario s;
  const MvemInputs u = ScenarioInputs(m, s, 30.0, 0.0);
  SimState x = m.InitialState(2600.0 * kRpm, u);
  x[kPm] = 55e3;  // away from the kinks of the Hendricks MBT spark (min, cap)
  x[kIntegral] = 15.0;
  x[kFilter] = 2590.0;
  FitJet xj[kStates], dxj[kStates];
  for (int i = 0; i < kStates; ++i) xj[i] = FitJet(x[i], i);
  m.CalcTimeDerivatives(xj, u, dxj, static_cast<MvemSignals<FitJet>*>(nullptr));
  Eigen::Matrix<double, kStates, kStates> J;
  for (int j = 0; j < kStates; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[j]));
    SimState a = x, b = x, da, db;
    a[j] += h;
    b[j] -= h;
    m.CalcTimeDerivatives(a.data(), u, da.data(), static_cast<MvemSignals<double>*>(nullptr));
    m.CalcTimeDerivatives(b.data(), u, db.data(), static_cast<MvemSignals<double>*>(nullptr));
    for (int i = 0; i < kStates; ++i) {
      const double fd = (da[i] - db[i]) / (2.0 * h);
      J(i, j) = dxj[i].v[j];
      EXPECT_NEAR(dxj[i].v[j], fd, 1e-5 * std::max(1.0, std::abs(fd))) << i << "," << j;
    }
  }
  // Every mode is stable at this running point (the manifold's, about -9 1/s, is the fastest:
  // it bounds the explicit integrator's step).
  const Eigen::EigenSolver<Eigen::Matrix<double, kStates, kStates>> eig(J);
  for (Eigen::Index i = 0; i < kStates; ++i) EXPECT_LE(eig.eigenvalues()(i).real(), 1e-9);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// Fuel film (Aquino, literature parameters): on a throttle tip-in the cylinders run lean while
// the film fills, and at steady state the film is in equilibrium (mass = X tau m_fi) and the
// cylinders get what is injected (lambda back at its target).
TEST(Simulator, FuelFilmLeansOutOnTipInAndSettles) {
  Mvem m = Bundled();
  const FormInfo& aquino = RequireForm("fuel_film.aquino", Slot::kFuelFilm);
  m.set_fuel_film(aquino, aquino.DefaultParams());
  Scenario s;
  s.initial_speed = 3000.0 * kRpm;
  s.end_time = 60.0;
  s.output_interval = 0.01;
  s.trace_time = {0.0, 20.0, 20.001, 100.0};
  s.trace_throttle = {15.0 * kDegToRad, 15.0 * kDegToRad, 30.0 * kDegToRad, 30.0 * kDegToRad};
  Mvem held = m;
  held.set_inertia(1e15);
  const Trace t = Simulate(held, s);
  double max_lambda = 0.0;
  for (const TraceSample& x : t.samples) {
    if (x.time > 20.0 && x.time < 25.0) max_lambda = std::max(max_lambda, x.signals.lambda);
  }
  EXPECT_GT(max_lambda, 1.02);  // lean on the tip-in
  const TraceSample& end = t.samples.back();
  EXPECT_NEAR(end.signals.lambda, 1.0, 1e-5);
  EXPECT_NEAR(
      end.state[kFilm],
      end.signals.wall_fraction * end.signals.film_time_constant * end.signals.injected_fuel_flow,
      1e-5 * end.state[kFilm]);
}

// EGR: at steady state the manifold's inflows balance the engine's flow.
TEST(Simulator, EgrInflowBalancesAtSteadyState) {
  const Mvem& m = Bundled();
  Scenario s;
  s.initial_speed = 3000.0 * kRpm;
  s.end_time = 200.0;
  s.output_interval = 10.0;
  s.egr_flow = 0.002;
  s.relative_tolerance = 1e-9;
  const Trace t = Simulate(m, s);
  const TraceSample& end = t.samples.back();
  EXPECT_NEAR(end.signals.throttle_flow + 0.002, end.signals.engine_flow,
              1e-6 * end.signals.engine_flow);
  EXPECT_NEAR(end.signals.fresh_air_flow, end.signals.throttle_flow,
              1e-6 * end.signals.throttle_flow);
  EXPECT_NEAR(end.state[kSpeed], 3000.0 * kRpm, 1e-3);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// User forms in the parameter set: the committed set with its load and friction forms
// rewritten as expressions ("load_power = p6*n_krpm^3", the friction polynomial with signs
// and products that a naive split of "F+P" would cut) simulates as the registered forms do.
TEST(Simulator, UserExpressionFormsSimulateAsTheRegisteredOnes) {
  const std::string path =
      std::string(MVEMCAL_TEST_DATA_DIR) + "/../reports/reference-engine/parameters.json";
  const ParameterSet registered = LoadParameterSet(path);
  ParameterSet user = registered;
  ASSERT_EQ(user.slots.at("load").form_id, "load.cubic");
  // The simulator takes the thermal fit's own losses (fitted with eta_i in one problem).
  ASSERT_EQ(user.slots.at("thermal").form_id,
            "eta_i.hendricks_normalised-friction.hendricks-pumping.gas_exchange");
  user.slots.at("load").form_id = "expr{load_power = p6*n_krpm^3}";
  user.slots.at("thermal").form_id =
      "eta_i.hendricks_normalised-expr{friction_power = n_krpm*(f0 + n_krpm*(f1 - "
      "n_krpm*(-f2)))}-pumping.gas_exchange";
  const Mvem a = Mvem::FromParameterSet(registered);
  const Mvem b = Mvem::FromParameterSet(user);
  EXPECT_EQ(b.load().id(), "expr{load_power = p6*n_krpm^3}");
  const Scenario s = DefaultScenarios()[1];
  const Trace ta = Simulate(a, s);
  const Trace tb = Simulate(b, s);
  ASSERT_EQ(ta.samples.size(), tb.samples.size());
  for (size_t i = 0; i < ta.samples.size(); i += 50) {
    for (int k : {kPm, kSpeed}) {
      EXPECT_NEAR(tb.samples[i].state[k], ta.samples[i].state[k],
                  1e-9 * std::abs(ta.samples[i].state[k]))
          << "t " << ta.samples[i].time;
    }
  }
  // A broken expression in a parameter set names the file and the slot.
  ParameterSet bad = registered;
  bad.source = "bad.json";
  bad.slots.at("load").form_id = "expr{eta_v = p6*n}";
  try {
    Mvem::FromParameterSet(bad);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("slots.load"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
  }
}

// A load that is NaN above 3100 rpm (sqrt of a negative) stops every stepper there; that is
// the parameter set's doing, an expected outcome: the trace's status says so, naming the
// scenario, the time and the state it stopped at, and the trace ends there (at the command
// line, ThrowIfStalled makes it an InputError, exit 2).
TEST(Simulator, AModelThatIsNotFiniteStopsWithTheScenarioAndTheState) {
  const std::string path =
      std::string(MVEMCAL_TEST_DATA_DIR) + "/../reports/reference-engine/parameters.json";
  ParameterSet p = LoadParameterSet(path);
  p.slots.at("load").form_id = "expr{load_power = p6*n_krpm^3 + sqrt(3.1 - n_krpm)}";
  const Mvem m = Mvem::FromParameterSet(p);
  Scenario s = DefaultScenarios()[1];
  for (Stepper stepper : {Stepper::kRosenbrock4, Stepper::kDormandPrince5}) {
    s.stepper = stepper;
    const Trace trace = Simulate(m, s);
    ASSERT_TRUE(trace.status.stalled) << StepperName(stepper);
    EXPECT_FALSE(trace.status.ok());
    const std::string& message = trace.status.message;
    EXPECT_NE(message.find("scenario '" + s.name + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(StepperName(stepper)), std::string::npos) << message;
    // Stopped short of the end, and no sample after the stall.
    EXPECT_LT(trace.status.time, s.end_time);
    ASSERT_FALSE(trace.samples.empty());
    EXPECT_LE(trace.samples.back().time, trace.status.time + 1e-9);
    // The last finite state lies below 3100 rpm, where the load stops being finite (dopri5
    // may stop earlier, at 2000 rpm: a large step's trial stage overshoots into the NaN).
    const size_t at = message.find("engine speed ");
    ASSERT_NE(at, std::string::npos) << message;
    const double rpm = std::stod(message.substr(at + 13));
    EXPECT_GT(rpm, 1900.0) << message;
    EXPECT_LE(rpm, 3100.0) << message;
    EXPECT_NEAR(trace.final_state[kSpeed] * 30.0 / 3.14159265358979323846, rpm, 1e-3 * rpm);
    EXPECT_EQ(testing::ErrorOf<InputError>([&] { ThrowIfStalled(trace); }), message);
  }
  // A run that reaches its end says so.
  const Trace whole = Simulate(Mvem::FromParameterSet(LoadParameterSet(path)), s);
  EXPECT_TRUE(whole.status.ok()) << whole.status.message;
  EXPECT_NO_THROW(ThrowIfStalled(whole));
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// Boost: the throttle sees its inlet, not the ambient. The flow at inlet pressure 2 P0 and
// manifold pressure Pm is twice the flow at P0 and Pm / 2 (the same pressure ratio, twice the
// upstream density at the same temperature: the ambient factor of the form), and the steady
// state at wide-open throttle lies above the ambient pressure, below the inlet's.
TEST(Simulator, ThrottleInletPressureIsTheThrottlesUpstream) {
  const Mvem& m = Bundled();
  MvemInputs ambient;
  ambient.ambient_pressure = m.engine().ambient_pressure;
  ambient.ambient_temperature = m.engine().ambient_temperature;
  MvemInputs boosted = ambient;
  boosted.throttle_inlet_pressure = 2.0 * ambient.ambient_pressure;
  for (double angle_deg : {15.0, 30.0, 60.0}) {
    for (double pm : {60e3, 120e3, 180e3}) {
      const double a = angle_deg * 3.14159265358979323846 / 180.0;
      EXPECT_NEAR(m.ThrottleFlow(a, pm, boosted), 2.0 * m.ThrottleFlow(a, pm / 2.0, ambient), 1e-12)
          << angle_deg << " deg, " << pm;
    }
  }
  const SteadyPoint open = SteadyStateAtAngle(m, 3000.0 * kRpm, m.constants().open_angle, boosted);
  ASSERT_TRUE(open.ok) << open.why;
  EXPECT_GT(open.manifold_pressure, 1.2 * ambient.ambient_pressure);
  EXPECT_LT(open.manifold_pressure, boosted.throttle_inlet_pressure);
  EXPECT_NEAR(open.signals.throttle_flow, open.signals.engine_flow,
              1e-6 * open.signals.engine_flow);
}

}  // namespace
}  // namespace mvemcal
