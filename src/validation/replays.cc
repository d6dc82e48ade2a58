// Replays: measured runs on the fitted model, and the transient errors of a simulation
// against a run.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "model/common/error.h"
#include "model/common/quantile.h"
#include "validation/validation.h"
#include "validation/validation_steps.h"

namespace mvemcal {

std::vector<TransientError> TransientErrors(const std::string& name, const DynoLog& run,
                                            const Trace& simulation, double time_offset) {
  struct Q {
    const char* quantity;
    const char* unit;
    const char* column;  // the log's, and the trace's (TraceValueOf)
    double scale;        // SI -> unit
  };
  static const Q qs[] = {{"manifold pressure", "kPa", "manifold_pressure", 1e-3},
                         {"engine speed", "rpm", "engine_speed", kRadPerSecToRpm},
                         {"throttle angle", "deg", "throttle_angle", kRadToDeg},
                         {"throttle air mass flow", "kg/s", "air_mass_flow", 1.0},
                         {"brake torque", "N*m", "brake_torque", 1.0}};
  std::vector<TransientError> out;
  if (simulation.samples.empty()) return out;
  const Column& t = run.at("time");
  const double end = simulation.samples.back().time;
  for (const Q& q : qs) {
    if (!run.has(q.column)) continue;
    const Column& v = run.at(q.column);
    const TraceGetter get = TraceValueOf(q.column);
    TransientError e{name, q.quantity, q.unit, 0, 0.0, 0.0, 0.0};
    double sum2 = 0.0, mean = 0.0;
    for (size_t i = 0; i < t.size(); ++i) {
      const double ts = t[i] - time_offset;
      if (ts < 1.0 || ts > end + 1e-9) continue;
      const double d = (get(simulation.At(ts)) - v[i]) * q.scale;
      sum2 += d * d;
      mean += v[i] * q.scale;
      e.max_abs = std::max(e.max_abs, std::abs(d));
      ++e.samples;
    }
    if (e.samples == 0) continue;
    e.rms = std::sqrt(sum2 / static_cast<double>(e.samples));
    e.rms_pct = 100.0 * e.rms / std::abs(mean / static_cast<double>(e.samples));
    out.push_back(e);
  }
  return out;
}

ReplayResult ReplayRun(const Mvem& fitted, const DynoLog& run, ReplayMode mode,
                       const std::string& name, const SimulationOptions& simulation) {
  return TryReplayRun(fitted, run, mode, name, simulation).OrThrow();
}

Expected<ReplayResult> TryReplayRun(const Mvem& fitted, const DynoLog& run, ReplayMode mode,
                                    const std::string& name,
                                    const SimulationOptions& simulation) {
  ReplayResult r;
  r.name = name;
  r.mode = mode;
  r.run = &run;
  Expected<Scenario> scenario = TryReplayScenario(run, mode, name);
  if (!scenario.ok()) return scenario.why();
  Scenario s = std::move(scenario).value();
  // Samples at the log's own rate (its median step), at most 20000 of them.
  const Column& t = run.at("time");
  std::vector<double> dt;
  for (size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  s.output_interval = std::max(Quantile(dt, 0.5), s.end_time / 20000.0);
  SimulationOptions o = simulation;
  o.record = true;
  r.simulation = Simulate(fitted, s, o);
  // A replay that stops short is no replay.
  if (r.simulation.status.stalled) return InputError(r.simulation.status.message);
  r.errors = TransientErrors(name, run, r.simulation, t.front());
  // An input of the replay is not a result: the throttle angle in open loop, the speed when
  // the measured speed itself is the setpoint.
  std::vector<std::string> inputs;
  if (mode != ReplayMode::kSpeed) inputs.push_back("throttle angle");
  if (mode == ReplayMode::kDyno || (mode == ReplayMode::kSpeed && !run.has("speed_setpoint"))) {
    inputs.push_back("engine speed");
  }
  r.errors.erase(std::remove_if(r.errors.begin(), r.errors.end(),
                                [&](const TransientError& e) {
                                  return std::find(inputs.begin(), inputs.end(), e.quantity) !=
                                         inputs.end();
                                }),
                 r.errors.end());
  return r;
}

namespace {

void Append(ReplayResult replay, ValidationResult* result) {
  result->replays.push_back(std::move(replay));
  const std::vector<TransientError>& e = result->replays.back().errors;
  result->transient.insert(result->transient.end(), e.begin(), e.end());
}

}  // namespace

void AddReplay(const Mvem& fitted, const DynoLog& run, ReplayMode mode, const std::string& name,
               const SimulationOptions& simulation, ValidationResult* result) {
  Append(ReplayRun(fitted, run, mode, name, simulation), result);
}

namespace validation {

void AddReplays(const Mvem& fitted, const Dataset& dataset, const ValidationOptions& options,
                ValidationResult* result) {
  const auto it = dataset.by_slot.find("validation");
  if (it == dataset.by_slot.end()) return;
  for (size_t i : it->second) {
    const DynoLog& log = dataset.logs[i];
    if (!ScenarioNameOf(log).empty()) continue;
    ReplayMode mode = ReplayMode::kSpeed;
    for (const std::string& m : log.metadata) {
      if (m.find("replay: throttle") != std::string::npos) mode = ReplayMode::kThrottle;
      if (m.find("replay: dyno") != std::string::npos) mode = ReplayMode::kDyno;
    }
    const std::string name = std::filesystem::path(log.path).stem().string();
    // A log the dataset lists but that cannot be replayed: said, and the others replayed.
    Expected<ReplayResult> replay = TryReplayRun(fitted, log, mode, name, options.simulation);
    if (!replay.ok()) {
      result->notes.push_back(fmt::format("{}: not replayed: {}", name, replay.why().what()));
      continue;
    }
    Append(std::move(replay).value(), result);
  }
}

}  // namespace validation

}  // namespace mvemcal
