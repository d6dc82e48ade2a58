// The FMU's variables of a parameter set (FmuLayoutOf), shared by the runtime and the model
// description.
#include <fmt/format.h>

#include <map>
#include <utility>

#include "export/fmu/fmu_model.h"
#include "model/common/error.h"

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

}  // namespace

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

}  // namespace mvemcal
