#include "data/dynolog/campaign.h"

#include <fmt/format.h>

#include "model/common/demand.h"
#include "model/common/error.h"

namespace mvemcal {

Campaign::Campaign(Dataset dataset, const SteadyStateOptions& steady)
    : dataset_(std::move(dataset)), steady_(steady) {
  if (std::string why; !steady_.IsValid(&why)) throw InputError("steady-state options: " + why);
  for (const DynoLog& log : dataset_.logs) {
    if (by_path_.count(log.path) != 0) continue;  // a log listed twice is one log
    Steady& s = by_path_[log.path];
    if (log.is_time_series()) {
      s.windows = FindSteadyWindows(log, steady_);
      s.points = AverageWindows(log, s.windows);
    } else {
      s.points = OperatingPoints(log, steady_);
    }
  }
}

const Campaign::Steady& Campaign::Of(const DynoLog& log) const {
  const auto it = by_path_.find(log.path);
  MVEMCAL_DEMAND(it != by_path_.end());
  return it->second;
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
