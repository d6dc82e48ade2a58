#include "sim/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <memory>

namespace mvemcal {
namespace {

namespace odeint = boost::numeric::odeint;

// Integration variables: the state divided by these.
// Pm in kPa; the film's state in mg or mg/s.
constexpr SimState kScale = {1e3, 1.0, 1.0, 1.0, 1.0, 1e-6};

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
  u.throttle_override = scenario.ThrottleTrace(t);
  u.ambient_pressure = model.engine().ambient_pressure;
  u.ambient_temperature = model.engine().ambient_temperature;
  u.egr_flow = scenario.egr_flow;
  u.egr_temperature = scenario.egr_temperature;
  return u;
}

Trace Simulate(const Mvem& base_model, const Scenario& scenario, const SimulationOptions& options) {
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
  std::vector<double> bounds = {0.0};
  for (double b : scenario.Breakpoints()) bounds.push_back(b);
  bounds.push_back(scenario.end_time);

  const MvemInputs u0 = ScenarioInputs(model, scenario, 0.0, 0.0);
  SimState x = model.InitialState(scenario.initial_speed, u0);
  SimState z;
  for (int i = 0; i < kStates; ++i) z[i] = x[i] / kScale[i];

  double segment_start = 0.0;
  size_t rhs = 0;
  auto system = [&](const SimState& zz, SimState& dz, double t) {
    ++rhs;
    SimState xx;
    for (int i = 0; i < kStates; ++i) xx[i] = zz[i] * kScale[i];
    const MvemInputs u = ScenarioInputs(model, scenario, t, segment_start);
    SimState dx;
    model.CalcTimeDerivatives(xx.data(), u, dx.data(), static_cast<MvemSignals<double>*>(nullptr));
    for (int i = 0; i < kStates; ++i) dz[i] = dx[i] / kScale[i];
  };
  auto record = [&](const SimState& zz, double t) {
    TraceSample s;
    s.time = t;
    for (int i = 0; i < kStates; ++i) s.state[i] = zz[i] * kScale[i];
    s.inputs = ScenarioInputs(model, scenario, t, segment_start);
    SimState dx;
    model.CalcTimeDerivatives(s.state.data(), s.inputs, dx.data(), &s.signals);
    if (!trace.samples.empty() && std::abs(trace.samples.back().time - t) < 1e-12) {
      trace.samples.back() = s;
    } else {
      trace.samples.push_back(s);
    }
  };
  const double rtol = scenario.relative_tolerance;
  auto stepper = odeint::make_dense_output(rtol, rtol, odeint::runge_kutta_dopri5<SimState>());
  record(z, 0.0);
  size_t next_output = 1;
  for (size_t k = 0; k + 1 < bounds.size(); ++k) {
    const double a = bounds[k], b = bounds[k + 1];
    if (b <= a) continue;
    segment_start = a;
    stepper.initialize(z, a, std::min(options.initial_step, b - a));
    while (true) {
      // Outputs inside the current step, by dense interpolation.
      while (options.record) {
        const double t_out = static_cast<double>(next_output) * scenario.output_interval;
        if (t_out > b + 1e-12 || t_out > stepper.current_time() + 1e-12) break;
        SimState zi;
        stepper.calc_state(t_out, zi);
        record(zi, t_out);
        ++next_output;
      }
      if (stepper.current_time() >= b - 1e-12) break;
      stepper.do_step(system);
      ++trace.steps;
    }
    SimState zb;
    stepper.calc_state(b, zb);
    z = zb;
    record(z, b);  // every segment end, also when not recording the output times
  }
  for (int i = 0; i < kStates; ++i) trace.final_state[i] = z[i] * kScale[i];
  trace.rhs_evaluations = rhs;
  return trace;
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
          tr.name, s.time, s.inputs.speed_reference * kRadPerSecToRpm,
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
