#pragma once
// What the simulator is asked to do: speed-reference steps and ramps, dyno load steps, or a
// time series (a speed trace to follow, or a measured throttle trace in open loop), lambda
// and spark, the controller's gains, tolerances. The default is the seed's chapter 6: 2000
// rpm until 60 s, a step to each of 3000, 3500, 4000 and 5000 rpm, a 5 kW load step at 100 s, the
// end at 120 s (four cases).
//
// Scenario JSON (a bare number is SI; strings with units everywhere, as in engine.json):
//   { "name": "...", "end_time": "120 s", "output_interval": "0.05 s",
//     "initial_speed": "2000 rpm",
//     "speed": [{"at": "60 s", "ramp": "2 s", "to": "3000 rpm"}, ...],
//     "load_steps": [{"at": "100 s", "power": "5 kW"}],
//     "lambda": 1.0, "spark_advance": "mbt" | "25 deg" (absent: the logged spark map),
//     "egr_flow": "2 g/s", "egr_temperature": "400 K",
//     "throttle_inlet_pressure": "180 kPa", "throttle_inlet_temperature": "320 K",
//     "exhaust_pressure": "150 kPa"  (a boosted engine; absent: the ambient),
//     "controller": {"kp": 0.01, "ki": 0.02, "kd": 0.0005, "derivative_filter": "0.05 s",
//                    "tracking": "0.5 s"},
//     "speed_trace": "cycle.csv" | "throttle_trace": "measured.csv",
//     "stepper": "rosenbrock4" | "dopri5", "relative_tolerance": 1e-5,
//     "initial_state": "steady" | "ambient",
//     "cases": [{"name": "3000 rpm", "speed": [...]}, ...] }
// A case overrides any key of the scenario it sits in. Trace CSVs are dyno logs (time and
// engine_speed or throttle_angle columns, any unit). The file is read in the data layer
// (data/scenario/scenario_file.h); this is the value the simulator takes.

#include <cmath>
#include <string>
#include <vector>

#include "model/scenario/pid_gains.h"

namespace mvemcal {

struct SpeedChange {
  double at = 0.0;    // s
  double ramp = 0.0;  // s (0: a step)
  double to = 0.0;    // rad/s
};

struct LoadStep {
  double at = 0.0;     // s
  double power = 0.0;  // W, added from `at` on
};

// The integrator (sim/simulator.h): Rosenbrock 4(3) with the model's exact Jacobian (the
// default: the manifold mode makes the loop stiff at speed), or Dormand-Prince 5(4).
enum class Stepper { kRosenbrock4, kDormandPrince5 };
const char* StepperName(Stepper s);

struct Scenario {
  std::string name = "scenario";
  double end_time = 120.0;
  double output_interval = 0.05;  // s: the dense output grid of the traces
  double initial_speed = 2000.0 * 3.14159265358979323846 / 30.0;  // rad/s
  std::vector<SpeedChange> speed;
  std::vector<LoadStep> load_steps;
  double lambda = 1.0;
  // rad; NaN: the engine's logged spark map (the parameter set's "spark" slot), or the
  // model's MBT when it has none; "spark_advance": "mbt" sets spark_mbt.
  double spark_advance = NAN;
  bool spark_mbt = false;
  double egr_flow = 0.0;           // kg/s
  double egr_temperature = 400.0;  // K
  // The boost input: the throttle's upstream state and the exhaust back pressure, held
  // (Pa, K; NaN: the ambient), or on trace_time where the trace_ vectors are given (a
  // replayed boosted run's logged columns).
  double inlet_pressure = NAN, inlet_temperature = NAN, exhaust_pressure = NAN;
  std::vector<double> trace_inlet_pressure, trace_inlet_temperature, trace_exhaust_pressure;
  bool has_controller = false;
  PidGains controller;
  std::vector<double> trace_time, trace_speed, trace_throttle;  // SI
  // The dyno holds the speed at the speed reference (a speed-controlled dyno run): the
  // torque balance does not move it, and the load does not matter.
  bool speed_held = false;
  // W on trace_time: the dyno's absorbed power, measured; it replaces the load slot's model
  // (a replayed run, data/scenario/replay.h), and load_steps still add to it. Empty: the
  // load model.
  std::vector<double> trace_load;
  // Start from the steady state of the first phase ("initial_state": "steady", the
  // default), or from ambient pressure with the throttle closed ("ambient").
  bool start_steady = true;
  Stepper stepper = Stepper::kRosenbrock4;
  double relative_tolerance = 1e-4;  // and the absolute one, on the scaled states
  // The times the scenario's inputs change law (steps, ramp ends, load steps), sorted.
  std::vector<double> Breakpoints() const;
  // The phases whose steady ends the validation tables read: [start, end) pairs.
  std::vector<std::pair<double, double>> Phases() const;
  // Inputs at t, by the law of the segment that starts at `segment_start` (so a step that
  // looks past the segment's end sees no discontinuity).
  double SpeedReference(double t, double segment_start) const;
  double LoadStepPower(double t, double segment_start) const;
  double ThrottleTrace(double t) const;  // NaN when closed loop
  double LoadTrace(double t) const;      // NaN when the load slot's model applies
  // The boost input at t (NaN: the ambient).
  double InletPressure(double t) const;
  double InletTemperature(double t) const;
  double ExhaustPressure(double t) const;
};

std::vector<Scenario> DefaultScenarios();

}  // namespace mvemcal
