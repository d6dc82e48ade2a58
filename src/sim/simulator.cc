#include "sim/simulator.h"

#include "model/common/csv_field.h"
#include "model/common/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <memory>

#include "sim/rosenbrock.h"
#include "sim/steady_state.h"

namespace mvemcal {

TraceGetter TraceValueOf(std::string_view quantity) {
  struct Entry {
    std::string_view quantity;
    TraceGetter get;
  };
  static constexpr Entry kEntries[] = {
      {"manifold_pressure", [](const TraceSample& x) { return x.state[kPm]; }},
      {"engine_speed", [](const TraceSample& x) { return x.state[kSpeed]; }},
      {"throttle_angle", [](const TraceSample& x) { return x.signals.throttle_angle; }},
      {"air_mass_flow", [](const TraceSample& x) { return x.signals.throttle_flow; }},
      {"brake_torque", [](const TraceSample& x) { return x.signals.brake_torque; }},
      {"load_power", [](const TraceSample& x) { return x.signals.load_power; }},
      {"eta_v", [](const TraceSample& x) { return x.signals.eta_v; }},
      {"eta_i", [](const TraceSample& x) { return x.signals.eta_i; }},
      {"brake_power", [](const TraceSample& x) { return x.signals.brake_power; }}};
  for (const Entry& e : kEntries) {
    if (e.quantity == quantity) return e.get;
  }
  throw std::invalid_argument("TraceValueOf: no trace quantity '" + std::string(quantity) + "'");
}
namespace {

namespace odeint = boost::numeric::odeint;

}  // namespace

const TraceSample& Trace::At(double t) const {
  const auto it = std::upper_bound(samples.begin(), samples.end(), t + 1e-9,
                                   [](double v, const TraceSample& s) { return v < s.time; });
  return it == samples.begin() ? samples.front() : *(it - 1);
}

MvemInputs ScenarioInputs(const Mvem& model, const Scenario& scenario, double t,
                          double segment_start) {
  MvemInputs u;
  u.speed_reference = scenario.SpeedReference(t, segment_start);
  u.load_step = scenario.LoadStepPower(t, segment_start);
  u.lambda = scenario.lambda;
  u.spark_advance = scenario.spark_advance;
  u.spark_mbt = scenario.spark_mbt;
  u.throttle_override = scenario.ThrottleTrace(t);
  if (scenario.speed_held) u.speed_override = u.speed_reference;
  u.load_override = scenario.LoadTrace(t);
  u.ambient_pressure = model.engine().ambient_pressure;
  u.ambient_temperature = model.engine().ambient_temperature;
  u.egr_flow = scenario.egr_flow;
  u.egr_temperature = scenario.egr_temperature;
  u.throttle_inlet_pressure = scenario.InletPressure(t);
  u.throttle_inlet_temperature = scenario.InletTemperature(t);
  u.exhaust_pressure = scenario.ExhaustPressure(t);
  return u;
}

void ScaledDerivatives(const Mvem& model, const MvemInputs& u, const MvemStepper::Vector& z,
                       MvemStepper::Vector& dz) {
  SimState x, dx;
  for (size_t i = 0; i < kStates; ++i) x[i] = z[static_cast<int>(i)] * kStateScale[i];
  model.CalcTimeDerivatives(x.data(), u, dx.data(), static_cast<MvemSignals<double>*>(nullptr));
  for (size_t i = 0; i < kStates; ++i) dz[static_cast<int>(i)] = dx[i] / kStateScale[i];
}

int ScaledJacobian(const Mvem& model, const MvemInputs& u, const MvemStepper::Vector& z,
                   MvemStepper::Matrix& jac) {
  FitJet x[kStates], dx[kStates];
  for (int i = 0; i < kStates; ++i) {
    x[i] = FitJet(z[i] * kStateScale[static_cast<size_t>(i)]);
    x[i].v[i] = kStateScale[static_cast<size_t>(i)];
  }
  model.CalcTimeDerivatives(x, u, dx, static_cast<MvemSignals<FitJet>*>(nullptr));
  for (int i = 0; i < kStates; ++i) {
    for (int j = 0; j < kStates; ++j) jac(i, j) = dx[i].v[j] / kStateScale[static_cast<size_t>(i)];
  }
  int evaluations = 0;
  for (int j = 0; j < kStates; ++j) {
    bool finite = true;
    for (int i = 0; i < kStates; ++i) finite = finite && std::isfinite(jac(i, j));
    if (finite) continue;
    const double h = 1e-7 * (1.0 + std::abs(z[j]));
    MvemStepper::Vector zp = z, zm = z, fp, fm;
    zp[j] += h;
    zm[j] -= h;
    ScaledDerivatives(model, u, zp, fp);
    ScaledDerivatives(model, u, zm, fm);
    evaluations += 2;
    for (int i = 0; i < kStates; ++i) jac(i, j) = (fp[i] - fm[i]) / (2.0 * h);
  }
  return evaluations;
}

namespace {

using RosenbrockStepper = MvemStepper;
using RosenbrockVector = RosenbrockStepper::Vector;
using RosenbrockMatrix = RosenbrockStepper::Matrix;

// The integration of one scenario: the scaled right-hand side, its Jacobian, the samples.
class Run {
 public:
  Run(const Mvem& model, const Scenario& scenario, const SimulationOptions& options, Trace* trace)
      : model_(model), scenario_(scenario), options_(options), trace_(trace) {}

  void Rhs(const RosenbrockVector& z, RosenbrockVector& dz, double t) {
    ++trace_->rhs_evaluations;
    ScaledDerivatives(model_, ScenarioInputs(model_, scenario_, t, segment_start_), z, dz);
  }
  // dopri5's state is a SimState.
  void Rhs(const SimState& z, SimState& dz, double t) {
    RosenbrockVector zz = Eigen::Map<const RosenbrockVector>(z.data()), dd;
    Rhs(zz, dd, t);
    Eigen::Map<RosenbrockVector>(dz.data()) = dd;
  }

  // d(dz/dt)/dz (ScaledJacobian) and d(dz/dt)/dt.
  void Jacobian(const RosenbrockVector& z, RosenbrockMatrix& jac, double t,
                RosenbrockVector& dfdt) {
    ++trace_->jacobian_evaluations;
    const MvemInputs u = ScenarioInputs(model_, scenario_, t, segment_start_);
    trace_->rhs_evaluations += static_cast<size_t>(ScaledJacobian(model_, u, z, jac));
    // The inputs' time dependence (ramps, traces); none in most segments.
    const double h = 1e-6 * (1.0 + std::abs(t));
    const MvemInputs u1 = ScenarioInputs(model_, scenario_, t + h, segment_start_);
    auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
    const bool constant = u1.speed_reference == u.speed_reference && u1.load_step == u.load_step &&
                          same(u1.throttle_override, u.throttle_override) &&
                          same(u1.load_override, u.load_override) &&
                          same(u1.speed_override, u.speed_override) &&
                          same(u1.throttle_inlet_pressure, u.throttle_inlet_pressure) &&
                          same(u1.throttle_inlet_temperature, u.throttle_inlet_temperature) &&
                          same(u1.exhaust_pressure, u.exhaust_pressure);
    if (constant) {
      for (int i = 0; i < kStates; ++i) dfdt[i] = 0.0;
      return;
    }
    RosenbrockVector f0, f1;
    Rhs(z, f0, t);
    Rhs(z, f1, t + h);
    for (int i = 0; i < kStates; ++i) dfdt[i] = (f1[i] - f0[i]) / h;
  }

  template <typename State>
  void Record(const State& z, double t) {
    TraceSample s;
    s.time = t;
    for (int i = 0; i < kStates; ++i) s.state[i] = z[i] * kStateScale[static_cast<size_t>(i)];
    s.inputs = ScenarioInputs(model_, scenario_, t, segment_start_);
    SimState dx;
    model_.CalcTimeDerivatives(s.state.data(), s.inputs, dx.data(), &s.signals);
    std::vector<TraceSample>& samples = trace_->samples;
    if (!samples.empty() && std::abs(samples.back().time - t) < 1e-12) {
      samples.back() = s;
    } else {
      samples.push_back(s);
    }
  }

  // A stepper that cannot go on: the trace's status, with the place (z scaled).
  template <typename State>
  void Stall(double t, const State& z) {
    SimState x;
    for (int i = 0; i < kStates; ++i) x[i] = z[i] * kStateScale[static_cast<size_t>(i)];
    trace_->status.stalled = true;
    trace_->status.time = t;
    trace_->status.message = fmt::format(
        "scenario '{}': the simulation stopped at t = {:g} s, where no step of the {} stepper "
        "meets the tolerance (engine speed {:g} rpm, manifold pressure {:g} kPa, manifold "
        "temperature {:g} K): the parameter set or the scenario take the model where it is not "
        "smooth or not finite",
        scenario_.name, t, StepperName(scenario_.stepper), x[kSpeed] * kRadPerSecToRpm,
        x[kPm] * 1e-3, x[kTm]);
  }

  // Segment by segment from z (scaled) at 0 to the end; z holds the end state, or the last
  // one reached where the stepper stalled (the trace's status).
  template <typename DenseStepper, typename System, typename State>
  void Integrate(DenseStepper& stepper, System& system, State& z) {
    std::vector<double> bounds = {0.0};
    for (double b : scenario_.Breakpoints()) bounds.push_back(b);
    bounds.push_back(scenario_.end_time);
    Record(z, 0.0);
    size_t next_output = 1;
    State zi = z;
    for (size_t k = 0; k + 1 < bounds.size(); ++k) {
      const double a = bounds[k], b = bounds[k + 1];
      if (b <= a) continue;
      segment_start_ = a;
      stepper.initialize(z, a, std::min(options_.initial_step, b - a));
      while (true) {
        // Outputs inside the current step, by dense interpolation.
        while (options_.record) {
          const double t_out = static_cast<double>(next_output) * scenario_.output_interval;
          if (t_out > b + 1e-12 || t_out > stepper.current_time() + 1e-12) break;
          stepper.calc_state(t_out, zi);
          Record(zi, t_out);
          ++next_output;
        }
        if (stepper.current_time() >= b - 1e-12) break;
        // The steppers signal a step size that cannot meet the tolerance by exceptions of
        // their own, caught here, at the call that throws them.
        bool collapsed = false;
        try {
          stepper.do_step(system);
        } catch (const StepSizeCollapsed&) {
          collapsed = true;
        } catch (const odeint::step_adjustment_error&) {
          collapsed = true;
        }
        if (collapsed) {
          z = stepper.current_state();
          Stall(stepper.current_time(), z);
          return;
        }
        // dopri5 accepts a step whose error estimate is NaN (NaN > 1 is false), so a state
        // that is no longer finite is caught here, and the last finite one is reported.
        const auto& x = stepper.current_state();
        if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); })) {
          z = stepper.previous_state();
          Stall(stepper.previous_time(), z);
          return;
        }
        ++trace_->steps;
      }
      stepper.calc_state(b, zi);
      z = zi;
      Record(z, b);  // every segment end, also when not recording the output times
    }
  }

 private:
  const Mvem& model_;
  const Scenario& scenario_;
  const SimulationOptions& options_;
  Trace* trace_;
  double segment_start_ = 0.0;
};

}  // namespace

Trace Simulate(const Mvem& base_model, const Scenario& scenario, const SimulationOptions& options) {
  if (base_model.load().empty() && scenario.trace_load.empty() && !scenario.speed_held) {
    throw InputError(fmt::format(
        "scenario '{}': the parameter set has no load slot (no log fed it), so the speed has "
        "nothing to balance against: fit a load curve, or replay a run with its measured load "
        "or on a speed-controlled dyno",
        scenario.name));
  }
  // A scenario with its own gains runs on a copy of the model.
  std::unique_ptr<Mvem> tuned;
  if (scenario.has_controller) {
    tuned = std::make_unique<Mvem>(base_model);
    PidGains g = scenario.controller;
    g.closed_angle_deg = base_model.controller().gains().closed_angle_deg;
    g.open_angle_deg = base_model.controller().gains().open_angle_deg;
    tuned->controller() = PidController(g);
  }
  const Mvem& model = tuned ? *tuned : base_model;
  Trace trace;
  trace.name = scenario.name;
  trace.stepper = scenario.stepper;
  Run run(model, scenario, options, &trace);
  // The start: the steady state of the first phase (at the load, or at the trace's first
  // throttle angle), unless the scenario asks for the ambient start or there is none.
  const MvemInputs u0 = ScenarioInputs(model, scenario, 0.0, 0.0);
  SimState x0 = model.InitialState(scenario.initial_speed, u0);
  if (scenario.start_steady) {
    const SteadyPoint p =
        std::isnan(u0.throttle_override)
            ? SteadyStateAtLoad(model, scenario.initial_speed, u0)
            : SteadyStateAtAngle(model, scenario.initial_speed, u0.throttle_override, u0);
    if (p.ok) x0 = model.InitialState(scenario.initial_speed, u0, p.manifold_pressure, p.angle);
  }
  const double tol = scenario.relative_tolerance;
  if (scenario.stepper == Stepper::kRosenbrock4) {
    RosenbrockVector z;
    for (int i = 0; i < kStates; ++i) z[i] = x0[i] / kStateScale[static_cast<size_t>(i)];
    RosenbrockStepper stepper(tol, tol);
    auto rhs = [&run](const RosenbrockVector& zz, RosenbrockVector& dz, double t) {
      run.Rhs(zz, dz, t);
    };
    auto jacobian = [&run](const RosenbrockVector& zz, RosenbrockMatrix& j, double t,
                           RosenbrockVector& dfdt) { run.Jacobian(zz, j, t, dfdt); };
    auto system = std::make_pair(rhs, jacobian);
    run.Integrate(stepper, system, z);
    for (int i = 0; i < kStates; ++i)
      trace.final_state[i] = z[i] * kStateScale[static_cast<size_t>(i)];
  } else {
    SimState z;
    for (int i = 0; i < kStates; ++i) z[i] = x0[i] / kStateScale[static_cast<size_t>(i)];
    auto stepper = odeint::make_dense_output(tol, tol, odeint::runge_kutta_dopri5<SimState>());
    auto rhs = [&run](const SimState& zz, SimState& dz, double t) { run.Rhs(zz, dz, t); };
    run.Integrate(stepper, rhs, z);  // odeint takes the system by value
    for (int i = 0; i < kStates; ++i)
      trace.final_state[i] = z[i] * kStateScale[static_cast<size_t>(i)];
  }
  return trace;
}

void ThrowIfStalled(const Trace& trace) {
  if (trace.status.stalled) throw InputError(trace.status.message);
}

std::string TraceCsv(const std::vector<Trace>& traces) {
  std::string out =
      "case,time[s],speed_reference[rpm],engine_speed[rpm],manifold_pressure[kPa],"
      "manifold_temperature[K],throttle_angle[deg],controller_output[deg],pid_integral[deg],"
      "throttle_air_flow[kg/s],engine_air_flow[kg/s],eta_v[-],eta_i[-],spark_advance[deg],"
      "lambda[-],fuel_mass_flow[kg/s],fuel_power[kW],indicated_power[kW],friction_power[kW],"
      "pumping_power[kW],loss_power[kW],brake_power[kW],load_power[kW],net_power[kW],"
      "brake_torque[N*m],lambda_actual[-],injected_fuel_flow[kg/s],fuel_film_state[-],"
      "wall_fraction[-],egr_flow[kg/s]\n";
  for (const Trace& tr : traces) {
    for (const TraceSample& s : tr.samples) {
      const MvemSignals<double>& g = s.signals;
      out += fmt::format(
          "{},{:.6g},{:.6g},{:.7g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
          "{:.5g},{:.4g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:."
          "6g},{:.6g},{:.6g},{:.4g},{:.6g}\n",
          CsvField(tr.name), s.time, s.inputs.speed_reference * kRadPerSecToRpm,
          s.state[kSpeed] * kRadPerSecToRpm, s.state[kPm] * 1e-3, s.state[kTm],
          g.throttle_angle * kRadToDeg, g.controller_output, s.state[kIntegral], g.throttle_flow,
          g.engine_flow, g.eta_v, g.eta_i, g.spark_advance * kRadToDeg, s.inputs.lambda,
          g.fuel_flow, g.fuel_power * 1e-3, g.indicated_power * 1e-3, g.friction_power * 1e-3,
          g.pumping_power * 1e-3, g.loss_power * 1e-3, g.brake_power * 1e-3, g.load_power * 1e-3,
          g.net_power * 1e-3, g.brake_torque, g.lambda, g.injected_fuel_flow, s.state[kFilm],
          g.wall_fraction, s.inputs.egr_flow);
    }
  }
  return out;
}

}  // namespace mvemcal
