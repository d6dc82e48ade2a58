#include "export/fmu/fmu_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <utility>

#include "model/common/error.h"
#include "model/forms/form.h"
#include "sim/steady_state.h"

namespace mvemcal {
namespace {

using Causality = FmuVariable::Causality;
using Variability = FmuVariable::Variability;

FmuVariable Input(std::string name, std::string unit, double start, std::string description) {
  FmuVariable v;
  v.name = std::move(name);
  v.unit = std::move(unit);
  v.causality = Causality::kInput;
  v.variability = Variability::kContinuous;
  v.has_start = true;
  v.start = start;
  v.description = std::move(description);
  return v;
}

FmuVariable Calculated(std::string name, std::string unit, Causality causality,
                       std::string description) {
  FmuVariable v;
  v.name = std::move(name);
  v.unit = std::move(unit);
  v.causality = causality;
  v.variability = Variability::kContinuous;
  v.description = std::move(description);
  return v;
}

// A fit's unit for the XML: "-" and "" are none.
std::string UnitOf(const SlotParameters& p, size_t i) {
  const nlohmann::json* fitted = p.fit.contains("parameters") && p.fit["parameters"].is_array()
                                     ? &p.fit["parameters"]
                                     : nullptr;
  if (fitted == nullptr || i >= fitted->size() || !(*fitted)[i].is_object() ||
      (*fitted)[i].value("name", "") != p.names[i]) {
    return "";
  }
  const nlohmann::json& u = (*fitted)[i]["unit"];
  const std::string unit = u.is_string() ? u.get<std::string>() : "";
  return unit == "-" ? "" : unit;
}

// The units the XML defines with their SI base and display units.
struct UnitDefinition {
  const char* name;
  int kg, m, s, K, rad;
  double factor;
  std::vector<std::pair<const char*, double>> display;  // name, factor (offset 0)
};
const std::vector<UnitDefinition>& KnownUnits() {
  static const std::vector<UnitDefinition> units = {
      {"Pa", 1, -1, -2, 0, 0, 1.0, {{"kPa", 1e-3}, {"bar", 1e-5}}},
      {"Pa/s", 1, -1, -3, 0, 0, 1.0, {{"kPa/s", 1e-3}}},
      {"rad/s", 0, 0, -1, 0, 1, 1.0, {{"rpm", 30.0 / kPi}}},
      {"rad/s2", 0, 0, -2, 0, 1, 1.0, {{"rpm/s", 30.0 / kPi}}},
      {"rad", 0, 0, 0, 0, 1, 1.0, {{"deg", 180.0 / kPi}}},
      {"deg", 0, 0, 0, 0, 1, kPi / 180.0, {}},
      {"deg/s", 0, 0, -1, 0, 1, kPi / 180.0, {}},
      {"rpm", 0, 0, -1, 0, 1, kPi / 30.0, {}},
      {"rpm/s", 0, 0, -2, 0, 1, kPi / 30.0, {}},
      {"W", 1, 2, -3, 0, 0, 1.0, {{"kW", 1e-3}}},
      {"K", 0, 0, 0, 1, 0, 1.0, {}},
      {"kg", 1, 0, 0, 0, 0, 1.0, {{"mg", 1e6}}},
      {"kg/s", 1, 0, -1, 0, 0, 1.0, {{"g/s", 1e3}}},
      {"kg/s2", 1, 0, -2, 0, 0, 1.0, {}},
      {"N.m", 1, 2, -2, 0, 0, 1.0, {}},
      {"m^3", 0, 3, 0, 0, 0, 1.0, {}},
      {"kg*m^2", 1, 2, 0, 0, 0, 1.0, {}},
  };
  return units;
}

const char* DisplayUnitOf(const std::string& unit) {
  if (unit == "Pa") return "kPa";
  if (unit == "rad/s") return "rpm";
  if (unit == "rad") return "deg";
  if (unit == "W") return "kW";
  return nullptr;
}

std::string Xml(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // Control characters have no place in XML 1.0 text.
        out += static_cast<unsigned char>(c) < 0x20 ? ' ' : c;
    }
  }
  return out;
}

const char* CausalityName(Causality c) {
  switch (c) {
    case Causality::kParameter:
      return "parameter";
    case Causality::kInput:
      return "input";
    case Causality::kOutput:
      return "output";
    case Causality::kLocal:
      return "local";
  }
  return "local";
}

const char* VariabilityName(Variability v) {
  switch (v) {
    case Variability::kFixed:
      return "fixed";
    case Variability::kTunable:
      return "tunable";
    case Variability::kContinuous:
      return "continuous";
  }
  return "continuous";
}

}  // namespace

FmuLayout FmuLayoutOf(const ParameterSet& set) {
  if (!set.has("load")) {
    throw InputError(set.source, 0, 0,
                     "the parameter set has no load slot (no log fed it), so the FMU's speed "
                     "would have nothing to balance against: fit a load curve first");
  }
  FmuLayout l;
  std::vector<FmuVariable>& r = l.reals;
  const EngineSpec& e = set.engine;
  r.push_back(Input("throttle_angle", "rad", 15.0 * kDegToRad,
                    "Throttle plate angle, when speed_control is false"));
  r.push_back(Input("speed_setpoint", "rad/s", 2000.0 / kRadPerSecToRpm,
                    "Speed the PID controller holds, when speed_control is true; the start's "
                    "speed in both modes"));
  r.push_back(Input("load_step", "W", 0.0, "Power added to the dyno's load curve"));
  r.push_back(Input("ambient_pressure", "Pa", e.ambient_pressure, "Ambient pressure"));
  r.push_back(Input("ambient_temperature", "K", e.ambient_temperature, "Ambient temperature"));
  r.push_back(Input("inlet_pressure", "Pa", e.ambient_pressure,
                    "Pressure upstream of the throttle (boost); follows ambient_pressure until "
                    "it is set (a naturally aspirated engine)"));
  r.push_back(Input("lambda", "", 1.0, "Air-fuel equivalence ratio the injectors meter for"));
  auto state = [&](FmuVariable v, int model_state) {
    v.state = static_cast<int>(l.states.size());
    l.states.push_back(model_state);
    r.push_back(std::move(v));
  };
  state(Calculated("manifold_pressure", "Pa", Causality::kOutput, "Intake manifold pressure"), kPm);
  state(Calculated("engine_speed", "rad/s", Causality::kOutput, "Crankshaft speed"), kSpeed);
  r.push_back(Calculated("air_mass_flow", "kg/s", Causality::kOutput,
                         "Air mass flow through the throttle"));
  r.push_back(Calculated("brake_torque", "N.m", Causality::kOutput, "Brake torque"));
  r.push_back(Calculated("brake_power", "W", Causality::kOutput, "Brake power"));
  r.push_back(Calculated("throttle_position", "rad", Causality::kOutput,
                         "Throttle angle the engine runs at (the PID's, or the input's)"));
  const bool film = set.has("fuel_film");
  if (film) {
    r.push_back(Calculated("lambda_actual", "", Causality::kOutput,
                           "Air-fuel equivalence ratio in the cylinders (after the fuel film)"));
  }
  state(Calculated("pid_integral", "deg", Causality::kLocal, "Speed controller's integral term"),
        kIntegral);
  state(Calculated("pid_filter", "rpm", Causality::kLocal, "Speed controller's derivative filter"),
        kFilter);
  if (film) {
    const bool mass = set.at("fuel_film").form_id.find("aquino") != std::string::npos;
    state(Calculated("fuel_film", mass ? "kg" : "kg/s", Causality::kLocal,
                     mass ? "Fuel film mass" : "Fuel film evaporation flow"),
          kFilm);
  }
  const size_t n = r.size();
  for (size_t i = 0; i < n; ++i) {
    if (r[i].state < 0) continue;
    static const std::map<std::string, std::string> kRate = {{"Pa", "Pa/s"},   {"rad/s", "rad/s2"},
                                                             {"deg", "deg/s"}, {"rpm", "rpm/s"},
                                                             {"kg", "kg/s"},   {"kg/s", "kg/s2"}};
    FmuVariable d = Calculated("der(" + r[i].name + ")", kRate.at(r[i].unit), Causality::kLocal,
                               "Time derivative of " + r[i].name);
    d.derivative_of = static_cast<int>(i);
    r.push_back(std::move(d));
  }
  for (const auto& [slot, p] : set.slots) {
    for (size_t i = 0; i < p.values.size() && i < p.names.size(); ++i) {
      FmuVariable v;
      v.name = slot + "." + p.names[i];
      v.unit = UnitOf(p, i);
      v.causality = Causality::kParameter;
      v.variability = Variability::kTunable;
      v.has_start = true;
      v.start = p.values[i];
      v.slot = slot;
      v.index = i;
      v.description = fmt::format("{} of the {} slot ({})", p.names[i], slot, p.form_id);
      r.push_back(std::move(v));
    }
  }
  FmuVariable control;
  control.name = "speed_control";
  control.boolean = true;
  control.causality = Causality::kParameter;
  control.variability = Variability::kFixed;
  control.has_start = true;
  control.start = 1.0;
  control.description =
      "true: the PID controller drives the throttle to hold speed_setpoint; false: the "
      "throttle follows throttle_angle";
  l.booleans.push_back(std::move(control));
  return l;
}

std::string FmuModelDescription(const ParameterSet& set, const FmuLayout& layout,
                                const std::string& model_identifier, const std::string& guid,
                                const std::string& generation_tool) {
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x += fmt::format(
      "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" "
      "generationTool=\"{}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
      Xml(model_identifier), Xml(guid),
      Xml("Mean value engine model of " + set.engine.name +
          " (throttle, manifold, crankshaft, PID speed controller, dyno load)"),
      Xml(generation_tool));
  const char* common =
      "canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" "
      "providesDirectionalDerivative=\"false\" canNotUseMemoryManagementFunctions=\"true\" "
      "canBeInstantiatedOnlyOncePerProcess=\"false\" needsExecutionTool=\"false\"";
  x += fmt::format(
      "  <ModelExchange modelIdentifier=\"{}\" completedIntegratorStepNotNeeded=\"true\" {}/>\n",
      Xml(model_identifier), common);
  x += fmt::format(
      "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" "
      "canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" {}/>\n",
      Xml(model_identifier), common);

  // The units the variables use: the known ones with their SI base, the others by name.
  std::set<std::string> used;
  for (const FmuVariable& v : layout.reals) {
    if (!v.unit.empty()) used.insert(v.unit);
  }
  x += "  <UnitDefinitions>\n";
  for (const std::string& u : used) {
    const auto& known = KnownUnits();
    const auto it = std::find_if(known.begin(), known.end(),
                                 [&](const UnitDefinition& d) { return u == d.name; });
    if (it == known.end()) {
      x += fmt::format("    <Unit name=\"{}\"/>\n", Xml(u));
      continue;
    }
    x += fmt::format("    <Unit name=\"{}\">\n      <BaseUnit", Xml(u));
    auto exponent = [&](const char* name, int e) {
      if (e != 0) x += fmt::format(" {}=\"{}\"", name, e);
    };
    exponent("kg", it->kg);
    exponent("m", it->m);
    exponent("s", it->s);
    exponent("K", it->K);
    exponent("rad", it->rad);
    if (it->factor != 1.0) x += fmt::format(" factor=\"{:.17g}\"", it->factor);
    x += "/>\n";
    for (const auto& [name, factor] : it->display) {
      x += fmt::format("      <DisplayUnit name=\"{}\" factor=\"{:.17g}\"/>\n", name, factor);
    }
    x += "    </Unit>\n";
  }
  x += "  </UnitDefinitions>\n";
  x += "  <DefaultExperiment startTime=\"0\" stopTime=\"120\" tolerance=\"0.0001\" "
       "stepSize=\"0.001\"/>\n";

  x += "  <ModelVariables>\n";
  size_t index = 0;
  auto variable = [&](const FmuVariable& v, size_t vr) {
    ++index;
    x += fmt::format(
        "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" "
        "description=\"{}\" causality=\"{}\" variability=\"{}\"",
        index, Xml(v.name), vr, Xml(v.description), CausalityName(v.causality),
        VariabilityName(v.variability));
    if (v.causality == Causality::kParameter) {
      x += " initial=\"exact\"";
    } else if (v.causality != Causality::kInput) {
      x += " initial=\"calculated\"";
    }
    x += ">\n      ";
    if (v.boolean) {
      x += fmt::format("<Boolean start=\"{}\"/>", v.start != 0.0 ? "true" : "false");
    } else {
      x += "<Real";
      if (!v.unit.empty()) x += fmt::format(" unit=\"{}\"", Xml(v.unit));
      if (const char* d = DisplayUnitOf(v.unit)) x += fmt::format(" displayUnit=\"{}\"", d);
      if (v.derivative_of >= 0) x += fmt::format(" derivative=\"{}\"", v.derivative_of + 1);
      if (v.has_start) x += fmt::format(" start=\"{:.17g}\"", v.start);
      x += "/>";
    }
    x += "\n    </ScalarVariable>\n";
  };
  for (size_t vr = 0; vr < layout.reals.size(); ++vr) variable(layout.reals[vr], vr);
  for (size_t vr = 0; vr < layout.booleans.size(); ++vr) variable(layout.booleans[vr], vr);
  x += "  </ModelVariables>\n";

  // Indices are 1-based positions in ModelVariables (the reals come first); no dependencies
  // are listed, which declares that every unknown may depend on every known.
  std::vector<size_t> outputs, derivatives, initial;
  for (size_t i = 0; i < layout.reals.size(); ++i) {
    const FmuVariable& v = layout.reals[i];
    if (v.causality == Causality::kOutput) outputs.push_back(i + 1);
    if (v.derivative_of >= 0) derivatives.push_back(i + 1);
    if (v.causality == Causality::kOutput || v.derivative_of >= 0 || v.state >= 0) {
      initial.push_back(i + 1);
    }
  }
  auto unknowns = [&](const char* element, const std::vector<size_t>& list) {
    x += fmt::format("    <{}>\n", element);
    for (size_t i : list) x += fmt::format("      <Unknown index=\"{}\"/>\n", i);
    x += fmt::format("    </{}>\n", element);
  };
  x += "  <ModelStructure>\n";
  unknowns("Outputs", outputs);
  unknowns("Derivatives", derivatives);
  unknowns("InitialUnknowns", initial);
  x += "  </ModelStructure>\n</fmiModelDescription>\n";
  return x;
}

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
