#pragma once
// `mvemcal fit all --dataset DIR --out PARAMS.json`: every slot the dataset can feed, each
// with the candidate form of lowest AICc among those that converge (the throttle's: among
// those whose g and f pass the physics checks, with full rank, when there are any; a first
// ranking: `mvemcal compare` and `run` rank with cross-validation), then the manifold volume
// from a throttle-step log with those sub-models, written as the parameter set the
// simulator reads: the engine plus one fit result per slot.
//
// Which log feeds which slot comes from DIR/manifest.json when present ("logs": [{"file",
// "feeds": [...], "columns"}]), else from the columns each log has (LogUses).

#include <nlohmann/json.hpp>
#include <string>

#include "data/dynolog/dataset.h"
#include "fitters/core/fit_result.h"

namespace mvemcal {

struct FitAllReport {
  nlohmann::json parameter_set;
  std::string text;  // a readable summary per slot
};

// The spark map (slot "spark", form spark.map) from the fired steady points of the logs that
// feed the thermal slot and log spark_advance: the engine's spark schedule, which the
// simulator runs by default. InputError when no fired point logs spark.
FitResult FitSparkMap(const Dataset& dataset);

FitAllReport FitAll(const std::string& dataset_directory);
FitAllReport FitAll(const Dataset& dataset);

}  // namespace mvemcal
