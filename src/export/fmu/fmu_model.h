#pragma once
// The fitted MVEM as an FMI 2.0 model (export/fmu/fmi2_api.cc wraps it in the C API;
// export/fmu/fmu_archive.h packs it): which variables it shows, and the model behind them,
// which is the simulator's own (sim/mvem.h, the same forms and code `simulate` runs).
//
// Variables (value references in their order; SI, with display units kPa, rpm, deg, kW):
// - inputs: throttle_angle [rad] (open loop), speed_setpoint [rad/s] (the PID's reference
//   in closed loop), load_step [W] (added to the load slot's dyno load), ambient_pressure
//   [Pa], ambient_temperature [K], inlet_pressure [Pa] (upstream of the throttle: boost;
//   it follows ambient_pressure until it is set), lambda [-] (the injectors' target);
// - outputs: manifold_pressure [Pa] and engine_speed [rad/s] (both states), air_mass_flow
//   [kg/s] (the throttle's), brake_torque [N.m], brake_power [W], throttle_position [rad]
//   (the PID's or the input's), and lambda_actual where the set has a fuel film;
// - local states pid_integral [deg] and pid_filter [rpm], fuel_film (with a fuel_film slot),
//   and der(x) for every state;
// - parameters: speed_control (Boolean, fixed: true for the PID on speed_setpoint, false for
//   throttle_angle), then every value of every slot, "<slot>.<name>", tunable, in the unit
//   its fit reports.
// The start is the steady state at the inputs when initialisation ends (at the speed
// setpoint, at the load or at the throttle angle), as `simulate` starts its scenarios.

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/params/parameter_set.h"
#include "sim/mvem.h"
#include "sim/simulator.h"

namespace mvemcal {

struct FmuVariable {
  enum class Causality { kParameter, kInput, kOutput, kLocal };
  enum class Variability { kFixed, kTunable, kContinuous };
  std::string name, description;
  std::string unit;  // "" none
  bool boolean = false;
  Causality causality = Causality::kLocal;
  Variability variability = Variability::kContinuous;
  bool has_start = false;  // inputs and parameters (initial="exact")
  double start = 0.0;
  int state = -1;          // a state: its index among the FMU's continuous states
  int derivative_of = -1;  // a derivative: the state's index in the variables
  std::string slot;        // a slot parameter: its slot and index in the slot's values
  size_t index = 0;
};

struct FmuLayout {
  std::vector<FmuVariable> reals, booleans;  // value reference = index in each
  std::vector<int> states;  // the model's state (kPm, ...) of each FMU continuous state
};

// The variables of the FMU of a set.
FmuLayout FmuLayoutOf(const ParameterSet& set);

// The XML's name of a causality ("input"); the model's messages name it too. The model
// description (modelDescription.xml) is export/fmu/fmu_description.h.
const char* CausalityName(FmuVariable::Causality c);

// A call the model cannot take (a NaN input, a value reference that does not exist, a step
// that does not go on): the message for the importer's logger.
class FmuError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// A co-simulation step the stepper could not finish (the state stays at the step's start).
class FmuStepFailed : public FmuError {
 public:
  using FmuError::FmuError;
};

// One instance's model: the variables' values, the state, and the stepper.
class FmuModel {
 public:
  explicit FmuModel(ParameterSet set);

  const FmuLayout& layout() const { return layout_; }
  size_t state_count() const { return layout_.states.size(); }

  void SetTolerance(double relative_tolerance) { tolerance_ = relative_tolerance; }
  void SetTime(double t);
  double time() const { return time_; }

  double GetReal(unsigned vr);
  // An input or parameter; a tunable parameter's new value rebuilds the model, and one the
  // form refuses is an FmuError with the old value kept. `parameters` false: inputs only
  // (Model Exchange's continuous-time mode); fixed ones only while `initialising`.
  void SetReal(unsigned vr, double value, bool initialising, bool parameters = true);
  bool GetBoolean(unsigned vr) const;
  void SetBoolean(unsigned vr, bool value, bool initialising);

  // Initialisation mode: the state is the steady state at the inputs and parameters as they
  // are set, recomputed when they change, so what is read there is what the run starts
  // from. EndInitialisation returns "" or why the model started from the ambient instead
  // (no steady state at those inputs): a warning.
  void BeginInitialisation();
  std::string EndInitialisation();

  // Co-Simulation: from t to t + h with the inputs held, by the simulator's Rosenbrock 4(3)
  // with dense output; the step history is kept while the inputs and parameters do not
  // change, so a run of steps takes the steps `simulate` takes.
  void DoStep(double t, double h);

  // Model Exchange.
  void GetStates(double* x);
  void SetStates(const double* x);
  void GetDerivatives(double* dx);
  void GetNominals(double* nominal) const;

 private:
  MvemInputs Inputs() const;
  const MvemSignals<double>& Signals();
  // In initialisation mode: the steady start at the current inputs, when they changed.
  void Settle();

  ParameterSet set_;
  FmuLayout layout_;
  Mvem model_;
  std::vector<double> reals_;  // inputs and parameters by value reference
  bool inlet_set_ = false;     // inlet_pressure follows ambient_pressure until it is set
  bool speed_control_ = true;
  bool initialising_ = false, start_stale_ = false;
  std::string start_warning_;
  SimState x_{};
  double time_ = 0.0;
  double tolerance_ = 1e-4;
  // The signals and derivatives at (time_, x_, inputs), computed on demand.
  bool signals_valid_ = false;
  MvemSignals<double> signals_{};
  SimState dx_{};
  // The stepper and the inputs its history was taken with.
  MvemStepper stepper_{1e-4, 1e-4};
  bool stepper_valid_ = false;
  MvemInputs stepper_inputs_;
};

// The variable indices of the inputs and outputs every FMU has (their value references).
namespace fmu_vr {
inline constexpr unsigned kThrottleAngle = 0, kSpeedSetpoint = 1, kLoadStep = 2,
                          kAmbientPressure = 3, kAmbientTemperature = 4, kInletPressure = 5,
                          kLambda = 6, kManifoldPressure = 7, kEngineSpeed = 8, kAirMassFlow = 9,
                          kBrakeTorque = 10, kBrakePower = 11, kThrottlePosition = 12;
inline constexpr unsigned kSpeedControl = 0;  // Boolean
}  // namespace fmu_vr

}  // namespace mvemcal
