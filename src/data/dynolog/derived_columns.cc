#include "data/dynolog/derived_columns.h"

#include <fmt/format.h>

#include <algorithm>
#include <utility>

#include "model/common/error.h"

namespace mvemcal::dynolog {

void AddDerivedColumns(const EngineSpec* engine, DynoLog* log) {
  const size_t n = log->rows();
  if (engine != nullptr && engine->injector.given() && !log->has("fuel_mass_flow") &&
      log->has("injection_time") && log->has("engine_speed")) {
    const InjectorSpec& inj = engine->injector;
    const Column& t_inj = log->values["injection_time"];
    const Column& w = log->values["engine_speed"];
    Column fuel(n);
    for (size_t i = 0; i < n; ++i) {
      const double cycles_per_second = w[i] / (4.0 * 3.14159265358979323846);
      fuel[i] = engine->cylinders * inj.pulses_per_cycle * std::max(t_inj[i] - inj.dead_time, 0.0) *
                inj.static_flow * cycles_per_second;
    }
    log->values["fuel_mass_flow"] = std::move(fuel);
    log->columns.push_back({"fuel_mass_flow", "", "from injection_time", 0, false, true});
  }
  if (log->has("throttle_position")) {
    const double closed = engine->throttle.closed_angle;
    const double open = engine->throttle.open_angle;
    Column angle(n);
    const Column& pos = log->values["throttle_position"];
    for (size_t i = 0; i < n; ++i) {
      angle[i] = closed + std::clamp(pos[i], 0.0, 1.0) * (open - closed);
    }
    log->values["throttle_angle"] = std::move(angle);
    log->columns.push_back({"throttle_angle", "", "from throttle_position", 0, false, true});
  }
  if (engine == nullptr) return;
  const std::pair<const char*, double> defaults[] = {
      {"ambient_pressure", engine->ambient_pressure},
      {"ambient_temperature", engine->ambient_temperature},
      {"manifold_temperature", engine->manifold_temperature},
  };
  for (const auto& [q, v] : defaults) {
    if (log->has(q)) continue;
    log->values[q] = Column(n, v);
    log->columns.push_back({q, "", "SI", 0, true, false});
  }
}

void FinishLog(const std::string& path, int header_line, const ReadOptions& options,
               DynoLog* log_out) {
  DynoLog& log = *log_out;
  if (log.rows() == 0) {
    throw InputError(path, header_line, 0,
                     log.dropped_rows > 0
                         ? fmt::format("no valid data rows: all {} rows had NaN, inf, empty "
                                       "or implausible cells",
                                       log.dropped_rows)
                         : std::string("a header but no data rows"));
  }
  if (log.rows() < options.min_rows) {
    throw InputError(path, 0, 0,
                     fmt::format("only {} data rows: {} needs at least {}", log.rows(), options.use,
                                 options.min_rows));
  }
  AddDerivedColumns(options.engine, &log);
}

}  // namespace mvemcal::dynolog
