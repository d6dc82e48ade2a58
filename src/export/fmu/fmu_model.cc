// The FMU's runtime (FmuModel), which the FMI 2.0 shared library carries: its variables' values,
// the state and the stepper.
#include "export/fmu/fmu_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <utility>

#include "model/common/error.h"
#include "model/forms/form.h"
#include "sim/steady_state.h"

namespace mvemcal {
namespace {

using Causality = FmuVariable::Causality;
using Variability = FmuVariable::Variability;

}  // namespace

FmuModel::FmuModel(ParameterSet set) : set_(std::move(set)), layout_(FmuLayoutOf(set_)) {
  model_ = Mvem::FromParameterSet(set_);
  for (const FmuVariable& v : layout_.reals) reals_.push_back(v.has_start ? v.start : 0.0);
  x_ = model_.InitialState(reals_[fmu_vr::kSpeedSetpoint], Inputs());
}

MvemInputs FmuModel::Inputs() const {
  MvemInputs u;
  u.speed_reference = reals_[fmu_vr::kSpeedSetpoint];
  u.load_step = reals_[fmu_vr::kLoadStep];
  u.lambda = reals_[fmu_vr::kLambda];
  u.throttle_override = speed_control_ ? NAN : reals_[fmu_vr::kThrottleAngle];
  u.ambient_pressure = reals_[fmu_vr::kAmbientPressure];
  u.ambient_temperature = reals_[fmu_vr::kAmbientTemperature];
  u.throttle_inlet_pressure =
      inlet_set_ ? reals_[fmu_vr::kInletPressure] : reals_[fmu_vr::kAmbientPressure];
  return u;
}

const MvemSignals<double>& FmuModel::Signals() {
  Settle();
  if (!signals_valid_) {
    model_.CalcTimeDerivatives(x_.data(), Inputs(), dx_.data(), &signals_);
    signals_valid_ = true;
  }
  return signals_;
}

void FmuModel::SetTime(double t) {
  if (!std::isfinite(t)) throw FmuError(fmt::format("time {} is not a finite number", t));
  time_ = t;
  signals_valid_ = false;
}

double FmuModel::GetReal(unsigned vr) {
  if (vr >= layout_.reals.size()) {
    throw FmuError(fmt::format("no Real variable has value reference {}", vr));
  }
  const FmuVariable& v = layout_.reals[vr];
  if (vr == fmu_vr::kInletPressure) return Inputs().throttle_inlet_pressure;
  if (v.causality == Causality::kInput || v.causality == Causality::kParameter) {
    return reals_[vr];
  }
  const MvemSignals<double>& s = Signals();
  if (v.state >= 0) return x_[static_cast<size_t>(layout_.states[static_cast<size_t>(v.state)])];
  if (v.derivative_of >= 0) {
    const int state = layout_.reals[static_cast<size_t>(v.derivative_of)].state;
    return dx_[static_cast<size_t>(layout_.states[static_cast<size_t>(state)])];
  }
  switch (vr) {
    case fmu_vr::kAirMassFlow:
      return s.throttle_flow;
    case fmu_vr::kBrakeTorque:
      return s.brake_torque;
    case fmu_vr::kBrakePower:
      return s.brake_power;
    case fmu_vr::kThrottlePosition:
      return s.throttle_angle;
    default:
      break;
  }
  if (v.name == "lambda_actual") return s.lambda;
  throw FmuError(fmt::format("variable {} has no value", v.name));  // unreachable by layout
}

void FmuModel::SetReal(unsigned vr, double value, bool initialising, bool parameters) {
  if (vr >= layout_.reals.size()) {
    throw FmuError(fmt::format("no Real variable has value reference {}", vr));
  }
  const FmuVariable& v = layout_.reals[vr];
  if (v.causality != Causality::kInput && v.causality != Causality::kParameter) {
    throw FmuError(fmt::format("{} is {}: only inputs and parameters can be set", v.name,
                               CausalityName(v.causality)));
  }
  if (v.causality == Causality::kParameter && !parameters) {
    throw FmuError(fmt::format(
        "{} is a parameter: in continuous-time mode only inputs can be set (enter event mode)",
        v.name));
  }
  if (v.variability == Variability::kFixed && !initialising) {
    throw FmuError(fmt::format(
        "{} is a fixed parameter: it can be set only before initialisation ends", v.name));
  }
  if (!std::isfinite(value)) {
    throw FmuError(fmt::format("{}: expected a finite number, got {}", v.name, value));
  }
  const bool positive = vr == fmu_vr::kAmbientPressure || vr == fmu_vr::kAmbientTemperature ||
                        vr == fmu_vr::kInletPressure || vr == fmu_vr::kLambda;
  if (positive && !(value > 0.0)) {
    throw FmuError(fmt::format("{}: expected a value > 0, got {}", v.name, value));
  }
  if (vr == fmu_vr::kSpeedSetpoint && value < 0.0) {
    throw FmuError(fmt::format("speed_setpoint: expected a speed >= 0, got {}", value));
  }
  if (vr == fmu_vr::kInletPressure && !inlet_set_) {
    inlet_set_ = true;  // the effective inlet is now this value, not the ambient
    signals_valid_ = false;
    stepper_valid_ = false;
    if (initialising_) start_stale_ = true;
  }
  if (reals_[vr] == value) return;
  if (!v.slot.empty()) {
    // The model of the new value, or the old one kept and the value refused.
    double& slot_value = set_.slots.at(v.slot).values[v.index];
    const double old = slot_value;
    slot_value = value;
    try {
      Mvem rebuilt = Mvem::FromParameterSet(set_);
      model_ = std::move(rebuilt);
    } catch (const InputError& e) {
      slot_value = old;
      throw FmuError(fmt::format("{} = {:g}: {}", v.name, value, e.what()));
    }
    stepper_valid_ = false;
  }
  reals_[vr] = value;
  signals_valid_ = false;
  if (initialising_) start_stale_ = true;
}

bool FmuModel::GetBoolean(unsigned vr) const {
  if (vr != fmu_vr::kSpeedControl) {
    throw FmuError(fmt::format("no Boolean variable has value reference {}", vr));
  }
  return speed_control_;
}

void FmuModel::SetBoolean(unsigned vr, bool value, bool initialising) {
  if (vr != fmu_vr::kSpeedControl) {
    throw FmuError(fmt::format("no Boolean variable has value reference {}", vr));
  }
  if (!initialising && value != speed_control_) {
    throw FmuError(
        "speed_control is a fixed parameter: it can be set only before initialisation ends");
  }
  speed_control_ = value;
  signals_valid_ = false;
  if (initialising_) start_stale_ = true;
}

void FmuModel::BeginInitialisation() {
  initialising_ = true;
  start_stale_ = true;
}

std::string FmuModel::EndInitialisation() {
  Settle();
  initialising_ = false;
  return start_warning_;
}

void FmuModel::Settle() {
  if (!initialising_ || !start_stale_) return;
  start_stale_ = false;
  const MvemInputs u = Inputs();
  const double speed = reals_[fmu_vr::kSpeedSetpoint];
  x_ = model_.InitialState(speed, u);
  const SteadyPoint p = speed_control_ ? SteadyStateAtLoad(model_, speed, u)
                                       : SteadyStateAtAngle(model_, speed, u.throttle_override, u);
  stepper_valid_ = false;
  signals_valid_ = false;
  start_warning_.clear();
  if (!p.ok) {
    start_warning_ =
        fmt::format("no steady state at {:g} rpm ({}): starting from the ambient pressure",
                    speed * kRadPerSecToRpm, p.why);
    return;
  }
  x_ = model_.InitialState(speed, u, p.manifold_pressure, p.angle);
}

void FmuModel::DoStep(double t, double h) {
  if (!(h > 0.0) || !std::isfinite(h)) {
    throw FmuError(fmt::format("communication step size {} is not a number > 0", h));
  }
  if (!(std::abs(t - time_) <= 1e-9 * (1.0 + std::abs(time_)))) {
    throw FmuError(
        fmt::format("the step starts at t = {:.17g} s, but the FMU is at t = {:.17g} s", t, time_));
  }
  const MvemInputs u = Inputs();
  auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  const bool inputs_held = same(u.speed_reference, stepper_inputs_.speed_reference) &&
                           same(u.load_step, stepper_inputs_.load_step) &&
                           same(u.lambda, stepper_inputs_.lambda) &&
                           same(u.throttle_override, stepper_inputs_.throttle_override) &&
                           same(u.ambient_pressure, stepper_inputs_.ambient_pressure) &&
                           same(u.ambient_temperature, stepper_inputs_.ambient_temperature) &&
                           same(u.throttle_inlet_pressure, stepper_inputs_.throttle_inlet_pressure);
  MvemStepper::Vector z;
  if (!stepper_valid_ || !inputs_held) {
    // A new law for the inputs: the stepper restarts here, as `simulate` does at a
    // scenario's breakpoint.
    for (int i = 0; i < kStates; ++i)
      z[i] = x_[static_cast<size_t>(i)] / kStateScale[static_cast<size_t>(i)];
    stepper_ = MvemStepper(tolerance_, tolerance_);
    stepper_.initialize(z, time_, 1e-3);
    stepper_inputs_ = u;
    stepper_valid_ = true;
  }
  const Mvem& model = model_;
  auto rhs = [&model, &u](const MvemStepper::Vector& zz, MvemStepper::Vector& dz, double) {
    ScaledDerivatives(model, u, zz, dz);
  };
  auto jacobian = [&model, &u](const MvemStepper::Vector& zz, MvemStepper::Matrix& j, double,
                               MvemStepper::Vector& dfdt) {
    ScaledJacobian(model, u, zz, j);
    dfdt.setZero();
  };
  auto system = std::make_pair(rhs, jacobian);
  const double end = t + h;
  if (stepper_.current_time() == time_ && end - 1e-12 <= time_) {
    time_ = end;  // a step too short to take: the state holds, the stepper restarts there
    stepper_valid_ = false;
    return;
  }
  while (stepper_.current_time() < end - 1e-12) {
    try {
      stepper_.do_step(system);
    } catch (const StepSizeCollapsed&) {
      stepper_valid_ = false;
      throw FmuStepFailed(fmt::format(
          "no step of the Rosenbrock stepper meets the tolerance at t = {:g} s: the inputs or "
          "parameters take the model where it is not smooth or not finite",
          stepper_.current_time()));
    }
    const auto& s = stepper_.current_state();
    if (!std::all_of(s.data(), s.data() + kStates, [](double v) { return std::isfinite(v); })) {
      stepper_valid_ = false;
      throw FmuStepFailed(
          fmt::format("the state is no longer finite after t = {:g} s", stepper_.previous_time()));
    }
  }
  stepper_.calc_state(end, z);
  if (!std::all_of(z.data(), z.data() + kStates, [](double v) { return std::isfinite(v); })) {
    stepper_valid_ = false;
    throw FmuStepFailed(fmt::format("the state is not finite at t = {:g} s", end));
  }
  for (int i = 0; i < kStates; ++i) {
    x_[static_cast<size_t>(i)] = z[i] * kStateScale[static_cast<size_t>(i)];
  }
  time_ = end;
  signals_valid_ = false;
}

void FmuModel::GetStates(double* x) {
  Settle();
  for (size_t i = 0; i < layout_.states.size(); ++i) {
    x[i] = x_[static_cast<size_t>(layout_.states[i])];
  }
}

void FmuModel::SetStates(const double* x) {
  for (size_t i = 0; i < layout_.states.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw FmuError(fmt::format("state {}: expected a finite number, got {}", i, x[i]));
    }
  }
  for (size_t i = 0; i < layout_.states.size(); ++i) {
    x_[static_cast<size_t>(layout_.states[i])] = x[i];
  }
  stepper_valid_ = false;
  signals_valid_ = false;
}

void FmuModel::GetDerivatives(double* dx) {
  Signals();
  for (size_t i = 0; i < layout_.states.size(); ++i) {
    dx[i] = dx_[static_cast<size_t>(layout_.states[i])];
  }
}

void FmuModel::GetNominals(double* nominal) const {
  for (size_t i = 0; i < layout_.states.size(); ++i) {
    switch (layout_.states[i]) {
      case kPm:
        nominal[i] = 1e5;
        break;
      case kSpeed:
        nominal[i] = 300.0;
        break;
      case kFilter:
        nominal[i] = 3000.0;
        break;
      case kFilm:
        nominal[i] = 1e-6;
        break;
      default:
        nominal[i] = 1.0;
    }
  }
}

}  // namespace mvemcal
