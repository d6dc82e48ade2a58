#pragma once
// A campaign: a dataset's logs with their steady points, found once with one set of
// steady-state options. Its constructor is the one caller of the steady-state detection
// (steady_state.h); every fit, the comparisons, the lookup-table model, the validation and
// the report take their points from it, so the windows that `inspect` shows with the same
// options (--min-duration, --speed-tol, ...) are the points that `fit`, `compare` and `run`
// fit.

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "data/dynolog/dataset.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/steady_state.h"

namespace mvemcal {

class Campaign {
 public:
  Campaign() = default;
  // Every log's steady windows (time series) and points, with `steady` (valid: an
  // InputError naming the option otherwise).
  Campaign(Dataset dataset, const SteadyStateOptions& steady);

  const Dataset& dataset() const { return dataset_; }
  const EngineSpec& engine() const { return dataset_.engine; }
  const SteadyStateOptions& steady() const { return steady_; }

  // A log's steady windows (empty for a table of steady points) and its operating points
  // (OperatingPoints: the windows' averages, or the rows). A log is known by its path, rows
  // and quantities (a file listed twice with other column maps is two logs); the dataset's
  // logs are found when the campaign is built, any other log the first time it is asked for
  // (thread-safe).
  const std::vector<SteadyWindow>& WindowsOf(const DynoLog& log) const;
  const std::vector<OperatingPoint>& PointsOf(const DynoLog& log) const;
  // The points of those of `logs` of a kind (fired: not motoring), in order.
  std::vector<OperatingPoint> PointsOf(const std::vector<DynoLog>& logs, LogKind kind) const;

 private:
  struct Steady {
    std::vector<SteadyWindow> windows;
    std::vector<OperatingPoint> points;
  };
  const Steady& Of(const DynoLog& log) const;

  Dataset dataset_;
  SteadyStateOptions steady_;
  mutable std::map<std::string, Steady> by_log_;  // nodes stay put: references remain valid
  mutable std::unique_ptr<std::mutex> mutex_ = std::make_unique<std::mutex>();
};

// The campaign of a dataset directory's logs (LoadDataset).
Campaign BuildCampaign(Dataset dataset, const SteadyStateOptions& steady = {});

// The campaign of logs read on their own (`fit SLOT --data ...`, the Python module): a
// dataset of those logs with `engine`.
Campaign CampaignOfLogs(const std::vector<DynoLog>& logs, const EngineSpec& engine = {},
                        const SteadyStateOptions& steady = {});

}  // namespace mvemcal
