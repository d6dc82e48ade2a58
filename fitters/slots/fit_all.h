#pragma once
// `mvemcal fit all --dataset DIR --out PARAMS.json`: the parameter set of the one orchestrator
// (fitters/select/calibrate.h: every slot compared with cross-validation, one selection rule,
// the dynamics, spark map and fuel film), the same set `mvemcal run` validates.
//
// Which log feeds which slot comes from DIR/manifest.json when present ("logs": [{"file",
// "feeds": [...], "columns", "relax"}]), else from the columns each log has (LogUses).

#include <string>

#include "data/dynolog/campaign.h"
#include "data/dynolog/dataset.h"
#include "fitters/core/fit_result.h"
#include "model/params/parameter_set.h"

namespace mvemcal {

struct FitAllReport {
  ParameterSet parameter_set;
  std::string text;  // a readable summary per slot
  std::vector<std::string> not_validated;  // Calibration::NotValidated
};

// The spark map (slot "spark", form spark.map) from the fired steady points of the logs that
// feed the thermal slot and log spark_advance: the engine's spark schedule, which the
// simulator runs by default. Not fitted (with why) when no fired point logs spark.
FitResult FitSparkMap(const Campaign& campaign);

FitAllReport FitAll(const std::string& dataset_directory);
FitAllReport FitAll(const Dataset& dataset);  // with the default steady-state options
FitAllReport FitAll(const Campaign& campaign);

}  // namespace mvemcal
