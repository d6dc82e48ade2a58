#include "data/dynolog/campaign.h"

#include <fmt/format.h>

#include "model/common/error.h"

namespace mvemcal {

namespace {

// What tells two logs apart: the file, its rows and its quantities.
std::string KeyOf(const DynoLog& log) {
  std::string key = log.path + "\n" + std::to_string(log.rows());
  for (const auto& column : log.values) key += "\n" + column.first;
  return key;
}

}  // namespace

Campaign::Campaign(Dataset dataset, const SteadyStateOptions& steady)
    : dataset_(std::move(dataset)), steady_(steady) {
  if (std::string why; !steady_.IsValid(&why)) throw InputError("steady-state options: " + why);
  for (const DynoLog& log : dataset_.logs) Of(log);
}

const Campaign::Steady& Campaign::Of(const DynoLog& log) const {
  const std::lock_guard<std::mutex> lock(*mutex_);
  const std::string key = KeyOf(log);
  if (const auto it = by_log_.find(key); it != by_log_.end()) return it->second;
  Steady s;
  if (log.is_time_series()) {
    s.windows = FindSteadyWindows(log, steady_);
    s.points = AverageWindows(log, s.windows);
  } else {
    s.points = OperatingPoints(log, steady_);
  }
  return by_log_.emplace(key, std::move(s)).first->second;
}

const std::vector<SteadyWindow>& Campaign::WindowsOf(const DynoLog& log) const {
  return Of(log).windows;
}

const std::vector<OperatingPoint>& Campaign::PointsOf(const DynoLog& log) const {
  return Of(log).points;
}

std::vector<OperatingPoint> Campaign::PointsOf(const std::vector<DynoLog>& logs,
                                               LogKind kind) const {
  std::vector<OperatingPoint> out;
  for (const DynoLog& log : logs) {
    const bool motoring = IsMotoring(log);
    if ((kind == LogKind::kMotoring && !motoring) || (kind == LogKind::kFired && motoring)) {
      continue;
    }
    const std::vector<OperatingPoint>& points = PointsOf(log);
    out.insert(out.end(), points.begin(), points.end());
  }
  return out;
}

Campaign BuildCampaign(Dataset dataset, const SteadyStateOptions& steady) {
  return Campaign(std::move(dataset), steady);
}

Campaign CampaignOfLogs(const std::vector<DynoLog>& logs, const EngineSpec& engine,
                        const SteadyStateOptions& steady) {
  Dataset d;
  d.engine = engine;
  d.logs = logs;
  return Campaign(std::move(d), steady);
}

}  // namespace mvemcal
