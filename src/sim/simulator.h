#pragma once
// Runs the MVEM over a scenario with one of Boost.Odeint's adaptive steppers and its dense
// output: Rosenbrock 4(3) (the default) with the exact Jacobian of the templated model under
// the Jet, or Dormand-Prince 5(4). The loop is stiff where it sits still: the manifold's
// filling mode is -15 1/s at 3000 rpm and -65 1/s at 5000 rpm, so Dormand-Prince is held to
// steps of ~0.2 and ~0.05 s by stability in the steady phases whatever the tolerance, while
// Rosenbrock's steps grow to the phase's length; in the transients both follow the accuracy. The
// scenario's discontinuities (speed steps, ramp ends, load steps) split the run into segments: each
// segment's inputs follow one smooth law, extended past its end, so no step straddles a jump and
// the step size never collapses; the stepper restarts at each boundary from the dense-output state
// there. The states are scaled (Pm in kPa) so one tolerance fits all of them.

#include <string>
#include <string_view>
#include <vector>

#include "model/scenario/scenario.h"
#include "sim/mvem.h"
#include "sim/rosenbrock.h"

namespace mvemcal {

struct TraceSample {
  double time = 0.0;
  MvemInputs inputs;
  SimState state{};
  MvemSignals<double> signals{};
};

// A trace quantity (SI) by its dyno-log name, the one place tables, CSVs and figures read
// one: manifold_pressure, engine_speed, throttle_angle, air_mass_flow (the throttle's),
// brake_torque, load_power, eta_v, eta_i, brake_power. std::invalid_argument otherwise.
using TraceGetter = double (*)(const TraceSample&);
TraceGetter TraceValueOf(std::string_view quantity);

// How a run ended. A stepper that cannot go on (no step meets the tolerance, or the state is
// no longer finite) is the parameter set's or the scenario's doing: an expected outcome, not
// an exception. The trace then ends at the last state reached and the status says where and
// why; where the run had to reach its end, the caller at the user's boundary turns the
// message into an InputError (the command line's exit 2).
struct SimStatus {
  bool stalled = false;
  double time = 0.0;    // where the stepper stopped [s]
  std::string message;  // the scenario, the time, the stepper and the state there
  bool ok() const { return !stalled; }
};

struct Trace {
  std::string name;
  std::vector<TraceSample> samples;  // at the output times (and every segment end)
  SimState final_state{};
  Stepper stepper = Stepper::kRosenbrock4;
  size_t steps = 0;
  size_t rhs_evaluations = 0;
  size_t jacobian_evaluations = 0;  // Rosenbrock only
  SimStatus status{};               // reached the end, or where the stepper stalled
  // The sample nearest to t (the last one at or before it).
  const TraceSample& At(double t) const;
};

struct SimulationOptions {
  bool record = true;  // samples every output_interval; otherwise only segment ends
  double initial_step = 1e-3;
};

// The scenario on the model, to its end or to where the stepper stalled (Trace::status). A
// scenario the set cannot run (no load model to balance the speed) is an InputError.
Trace Simulate(const Mvem& model, const Scenario& scenario, const SimulationOptions& options = {});
// The status' message as an InputError where the run stalled.
void ThrowIfStalled(const Trace& trace);

// The inputs of the scenario at t in the segment starting at segment_start.
MvemInputs ScenarioInputs(const Mvem& model, const Scenario& scenario, double t,
                          double segment_start);

// The model as the Rosenbrock stepper integrates it (Simulate, and the FMU's co-simulation
// step): the state divided by kStateScale (Pm in kPa, the film in mg or mg/s), so that one
// tolerance fits all of them.
inline constexpr SimState kStateScale = {1e3, 1.0, 1.0, 1.0, 1.0, 1e-6};
using MvemStepper = Rosenbrock4Dense<kStates>;
// dz/dt of the scaled state z at inputs u.
void ScaledDerivatives(const Mvem& model, const MvemInputs& u, const MvemStepper::Vector& z,
                       MvemStepper::Vector& dz);
// d(dz/dt)/dz at inputs u, from one evaluation of the model under the Jet (exact). A column
// that is not finite (the isentropic f has an infinite slope at Pm = P0, where the default
// scenario starts) is replaced by a central difference; returns the number of evaluations of
// ScaledDerivatives that took.
int ScaledJacobian(const Mvem& model, const MvemInputs& u, const MvemStepper::Vector& z,
                   MvemStepper::Matrix& jac);

// Every state and signal over time, one row per sample, `case` naming the scenario case.
std::string TraceCsv(const std::vector<Trace>& traces);

}  // namespace mvemcal
