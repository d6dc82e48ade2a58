#include "data/scenario/scenario_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "data/dynolog/dyno_log.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"
#include "model/forms/form.h"
#include "model/units/units.h"
#include "model/common/read_file.h"

namespace mvemcal {

namespace {

// A scenario's duration and its output samples (end_time / output_interval): beyond these it
// is a typo (1e9 s, 1e-300 s), not a test-cell run, and would allocate without bound.
constexpr double kMaxScenarioDuration = 1e5;
constexpr double kMaxScenarioSamples = 1e7;

double Quantity(const nlohmann::json& j, Dimension dim, const std::string& key,
                const std::string& path) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    try {
      return ParseQuantity(j.get<std::string>(), dim, key);
    } catch (const InputError& e) {
      throw InputError(path, 0, 0, fmt::format("\"{}\": {}", key, e.what()));
    }
  }
  throw InputError(path, 0, 0, fmt::format("\"{}\": expected a number or a quantity string", key));
}

// Every key of `j` one a scenario knows.
void CheckKeys(const nlohmann::json& j, const std::string& path) {
  static const char* kKeys[] = {
      "name",           "end_time",     "output_interval",    "initial_speed", "speed",
      "load_steps",     "lambda",       "spark_advance",      "controller",    "speed_trace",
      "throttle_trace", "cases",        "relative_tolerance", "egr_flow",      "egr_temperature",
      "stepper",        "initial_state", "throttle_inlet_pressure", "throttle_inlet_temperature",
      "exhaust_pressure"};
  for (const auto& [key, value] : j.items()) {
    if (std::find(std::begin(kKeys), std::end(kKeys), key) == std::end(kKeys)) {
      throw InputError(path, 0, 0, fmt::format("unknown key \"{}\" in the scenario", key));
    }
  }
}

// The name, the start (steady or ambient), the duration, the output interval and the initial
// speed.
void ApplyStart(const nlohmann::json& j, const std::string& path, Scenario* s) {
  if (j.contains("name")) s->name = j["name"].get<std::string>();
  if (j.contains("initial_state")) {
    const nlohmann::json& v = j["initial_state"];
    if (!v.is_string() || (v != "steady" && v != "ambient")) {
      throw InputError(path, 0, 0, "\"initial_state\": expected \"steady\" or \"ambient\"");
    }
    s->start_steady = v == "steady";
  }
  if (j.contains("end_time"))
    s->end_time = Quantity(j["end_time"], Dimension::kTime, "end_time", path);
  if (j.contains("output_interval")) {
    s->output_interval = Quantity(j["output_interval"], Dimension::kTime, "output_interval", path);
  }
  if (j.contains("initial_speed")) {
    s->initial_speed =
        Quantity(j["initial_speed"], Dimension::kAngularSpeed, "initial_speed", path);
  }
}

// The speed changes (sorted by time) and the load steps.
void ApplySpeedAndLoad(const nlohmann::json& j, const std::string& path, Scenario* s) {
  if (j.contains("speed")) {
    s->speed.clear();
    for (const auto& e : j["speed"]) {
      SpeedChange c;
      c.at = Quantity(e.value("at", nlohmann::json(0.0)), Dimension::kTime, "speed.at", path);
      c.ramp = Quantity(e.value("ramp", nlohmann::json(0.0)), Dimension::kTime, "speed.ramp", path);
      if (!e.contains("to")) throw InputError(path, 0, 0, "\"speed\": every change needs \"to\"");
      c.to = Quantity(e["to"], Dimension::kAngularSpeed, "speed.to", path);
      s->speed.push_back(c);
    }
    std::sort(s->speed.begin(), s->speed.end(),
              [](const SpeedChange& a, const SpeedChange& b) { return a.at < b.at; });
  }
  if (j.contains("load_steps")) {
    s->load_steps.clear();
    for (const auto& e : j["load_steps"]) {
      LoadStep l;
      l.at = Quantity(e.value("at", nlohmann::json(0.0)), Dimension::kTime, "load_steps.at", path);
      if (!e.contains("power")) throw InputError(path, 0, 0, "\"load_steps\": needs \"power\"");
      l.power = Quantity(e["power"], Dimension::kPower, "load_steps.power", path);
      s->load_steps.push_back(l);
    }
  }
}

// The engine's inputs: lambda, spark advance, EGR, the throttle inlet and the exhaust.
void ApplyInputs(const nlohmann::json& j, const std::string& path, Scenario* s) {
  if (j.contains("lambda"))
    s->lambda = Quantity(j["lambda"], Dimension::kDimensionless, "lambda", path);
  if (j.contains("spark_advance")) {
    s->spark_mbt = j["spark_advance"] == "mbt";
    s->spark_advance =
        s->spark_mbt ? NAN : Quantity(j["spark_advance"], Dimension::kAngle, "spark_advance", path);
  }
  if (j.contains("egr_flow")) {
    s->egr_flow = Quantity(j["egr_flow"], Dimension::kMassFlow, "egr_flow", path);
  }
  if (j.contains("egr_temperature")) {
    s->egr_temperature =
        Quantity(j["egr_temperature"], Dimension::kTemperature, "egr_temperature", path);
  }
  if (j.contains("throttle_inlet_pressure")) {
    s->inlet_pressure = Quantity(j["throttle_inlet_pressure"], Dimension::kPressure,
                                 "throttle_inlet_pressure", path);
  }
  if (j.contains("throttle_inlet_temperature")) {
    s->inlet_temperature = Quantity(j["throttle_inlet_temperature"], Dimension::kTemperature,
                                    "throttle_inlet_temperature", path);
  }
  if (j.contains("exhaust_pressure")) {
    s->exhaust_pressure =
        Quantity(j["exhaust_pressure"], Dimension::kPressure, "exhaust_pressure", path);
  }
}

// The solver: its relative tolerance and its stepper.
void ApplySolver(const nlohmann::json& j, const std::string& path, Scenario* s) {
  if (j.contains("relative_tolerance")) {
    if (!j["relative_tolerance"].is_number()) {
      throw InputError(path, 0, 0, "\"relative_tolerance\": expected a number");
    }
    s->relative_tolerance = j["relative_tolerance"].get<double>();
    if (!(s->relative_tolerance > 0.0 && s->relative_tolerance < 0.1)) {
      throw InputError(path, 0, 0, "\"relative_tolerance\": expected a number in (0, 0.1)");
    }
  }
  if (j.contains("stepper")) {
    const std::string name = j["stepper"].is_string() ? j["stepper"].get<std::string>() : "";
    if (name == StepperName(Stepper::kRosenbrock4)) {
      s->stepper = Stepper::kRosenbrock4;
    } else if (name == StepperName(Stepper::kDormandPrince5)) {
      s->stepper = Stepper::kDormandPrince5;
    } else {
      throw InputError(path, 0, 0, "\"stepper\": expected \"rosenbrock4\" or \"dopri5\"");
    }
  }
}

// The PID speed controller's gains and time constants.
void ApplyController(const nlohmann::json& j, const std::string& path, Scenario* s) {
  if (j.contains("controller")) {
    const nlohmann::json& c = j["controller"];
    s->has_controller = true;
    if (c.contains("kp")) s->controller.kp = c["kp"].get<double>();
    if (c.contains("ki")) s->controller.ki = c["ki"].get<double>();
    if (c.contains("kd")) s->controller.kd = c["kd"].get<double>();
    if (c.contains("derivative_filter")) {
      s->controller.derivative_filter =
          Quantity(c["derivative_filter"], Dimension::kTime, "controller.derivative_filter", path);
    }
    if (c.contains("tracking")) {
      s->controller.tracking =
          Quantity(c["tracking"], Dimension::kTime, "controller.tracking", path);
    }
  }
}

// A measured speed or throttle trace (a log next to the scenario file), which also ends the
// scenario at its last sample.
void ApplyTraces(const nlohmann::json& j, const std::string& path, Scenario* s) {
  for (const char* key : {"speed_trace", "throttle_trace"}) {
    if (!j.contains(key)) continue;
    const std::filesystem::path file =
        std::filesystem::path(path).parent_path() / j[key].get<std::string>();
    ReadOptions read;
    const std::string quantity =
        std::string(key) == "speed_trace" ? "engine_speed" : "throttle_angle";
    read.required = {"time", quantity};
    read.use = std::string("the scenario's ") + key;
    const DynoLog log = ReadDynoLog(file.string(), read);
    const Column& t = log.at("time");
    const Column& v = log.at(quantity);
    s->trace_time.assign(t.begin(), t.end());
    (quantity == "engine_speed" ? s->trace_speed : s->trace_throttle).assign(v.begin(), v.end());
    if (!s->trace_time.empty()) s->end_time = std::min(s->end_time, s->trace_time.back());
  }
}

// A positive duration and output interval, physical ranges, and a bound on the work and
// memory a scenario asks for.
void CheckRanges(const std::string& path, const Scenario* s) {
  if (!(s->end_time > 0)) throw InputError(path, 0, 0, "\"end_time\" must be positive");
  if (!(s->output_interval > 0))
    throw InputError(path, 0, 0, "\"output_interval\" must be positive");
  auto check = [&](bool ok, const char* key, const std::string& expected) {
    if (!ok) throw InputError(path, 0, 0, fmt::format("\"{}\": expected {}", key, expected));
  };
  check(s->end_time <= kMaxScenarioDuration, "end_time",
        fmt::format("at most {:g} s (the limit)", kMaxScenarioDuration));
  check(s->end_time / s->output_interval <= kMaxScenarioSamples, "output_interval",
        fmt::format("at most {:g} samples over end_time (the limit): a longer interval",
                    kMaxScenarioSamples));
  check(s->lambda >= 0.5 && s->lambda <= 2.0, "lambda", "0.5 to 2 (a spark-ignition engine)");
  check(std::isnan(s->spark_advance) ||
            (s->spark_advance >= -30.0 * kPi / 180.0 && s->spark_advance <= 70.0 * kPi / 180.0),
        "spark_advance", "\"mbt\" or -30 to 70 deg");
  check(s->egr_flow >= 0.0, "egr_flow", "a flow of at least 0");
  check(std::isnan(s->egr_temperature) || s->egr_temperature > 0.0, "egr_temperature",
        "an absolute temperature above 0 K");
  for (const auto& [key, value] : {std::pair<const char*, double>{"throttle_inlet_pressure",
                                                                  s->inlet_pressure},
                                   {"exhaust_pressure", s->exhaust_pressure}}) {
    check(std::isnan(value) || (value >= 1e3 && value <= 1e6), key, "1 kPa to 1 MPa");
  }
  check(std::isnan(s->inlet_temperature) ||
            (s->inlet_temperature >= 180.0 && s->inlet_temperature <= 1600.0),
        "throttle_inlet_temperature", "180 to 1600 K");
}

void Apply(const nlohmann::json& j, const std::string& path, Scenario* s) {
  CheckKeys(j, path);
  ApplyStart(j, path, s);
  ApplySpeedAndLoad(j, path, s);
  ApplyInputs(j, path, s);
  ApplySolver(j, path, s);
  ApplyController(j, path, s);
  ApplyTraces(j, path, s);
  CheckRanges(path, s);
}

}  // namespace

std::vector<Scenario> LoadScenarios(const std::string& path) {
  const std::string text = ReadInputFile(path, "scenario", kMaxJsonFileBytes);
  const nlohmann::json j = ParseJsonText(text, path);
  if (!j.is_object()) throw InputError(path, 1, 1, "expected a scenario object");
  Scenario base;
  std::vector<Scenario> out;
  try {
    Apply(j, path, &base);
    if (!j.contains("cases")) return {base};
    if (!j["cases"].is_array()) throw InputError(path, 0, 0, "\"cases\": expected an array");
    for (const auto& c : j["cases"]) {
      if (!c.is_object()) throw InputError(path, 0, 0, "\"cases\": every case is an object");
      Scenario s = base;
      Apply(c, path, &s);
      out.push_back(s);
    }
  } catch (const nlohmann::json::exception& e) {  // a value of the wrong JSON type
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    throw InputError(path, 0, 0, "a value of the wrong JSON type: " + what);
  }
  if (out.empty()) throw InputError(path, 0, 0, "\"cases\" is empty");
  return out;
}

}  // namespace mvemcal
