#include "data/scenario/replay.h"

#include <fmt/format.h>

#include "model/common/error.h"

namespace mvemcal {

ReplayMode ParseReplayMode(const std::string& text) {
  if (text == "speed") return ReplayMode::kSpeed;
  if (text == "throttle") return ReplayMode::kThrottle;
  if (text == "dyno") return ReplayMode::kDyno;
  throw InputError(fmt::format("--replay: expected speed, throttle or dyno, got '{}'", text));
}

const char* ReplayModeName(ReplayMode mode) {
  return mode == ReplayMode::kSpeed ? "speed" : mode == ReplayMode::kThrottle ? "throttle" : "dyno";
}

std::vector<std::string> ReplayColumns(ReplayMode mode) {
  if (mode == ReplayMode::kSpeed) return {"time", "engine_speed", "load_power"};
  if (mode == ReplayMode::kDyno) return {"time", "throttle_angle", "engine_speed"};
  return {"time", "throttle_angle", "engine_speed", "load_power"};
}

Scenario ReplayScenario(const DynoLog& run, ReplayMode mode, const std::string& name) {
  return TryReplayScenario(run, mode, name).OrThrow();
}

Expected<Scenario> TryReplayScenario(const DynoLog& run, ReplayMode mode,
                                     const std::string& name) {
  for (const std::string& q : ReplayColumns(mode)) {
    if (!run.has(q)) {
      return InputError(run.path, 0, 0,
                        fmt::format("a {} replay needs the column '{}'", ReplayModeName(mode), q));
    }
  }
  const Column& t = run.at("time");
  if (t.size() < 2) return InputError(run.path, 0, 0, "a replay needs at least two samples");
  Scenario s;
  s.name = name;
  s.trace_time.reserve(t.size());
  for (double x : t) s.trace_time.push_back(x - t.front());
  s.end_time = s.trace_time.back();
  const Column& speed = run.at("engine_speed");
  s.initial_speed = speed.front();
  if (mode == ReplayMode::kSpeed) {
    const Column& ref = run.has("speed_setpoint") ? run.at("speed_setpoint") : speed;
    s.trace_speed.assign(ref.begin(), ref.end());
  } else {
    const Column& angle = run.at("throttle_angle");
    s.trace_throttle.assign(angle.begin(), angle.end());
  }
  if (mode == ReplayMode::kDyno) {
    s.trace_speed.assign(speed.begin(), speed.end());
    s.speed_held = true;
  }
  if (run.has("load_power")) {
    const Column& load = run.at("load_power");
    s.trace_load.assign(load.begin(), load.end());
  }
  // A boosted run's logged upstream state and back pressure drive the model as logged.
  const std::pair<const char*, std::vector<double>*> boost[] = {
      {"throttle_inlet_pressure", &s.trace_inlet_pressure},
      {"throttle_inlet_temperature", &s.trace_inlet_temperature},
      {"exhaust_pressure", &s.trace_exhaust_pressure}};
  for (const auto& [q, trace] : boost) {
    if (run.has(q)) trace->assign(run.at(q).begin(), run.at(q).end());
  }
  return s;
}

}  // namespace mvemcal
