#pragma once
// One slot's fit from its logs, as `mvemcal fit <slot>` and the Python module's fit() ask
// for it: a FitRequest in (the slot table's row, the engine, the logs, the steady-state
// options and the fit's options), a FitOutcome out (the fit, and the measured and fitted
// values at the points it used, which its report draws). Each caller parses its own options
// (a command line, Python's arguments) into the request and writes what it wants of the
// outcome; which points a slot fits, which fitter runs and what it is told are here, once.
// `fit all` and `run` fit the same slots through Calibrate, on the same points (the
// campaign's) and with the same fitters.

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "data/dynolog/slot_table.h"
#include "data/dynolog/steady_state.h"
#include "fitters/core/fit_result.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/engine/engine_spec.h"

namespace mvemcal {

// Fits the points at the rows it is given (indices into `where`, each point's "FILE:LINE");
// a selection calls it once or more (`mvemcal fit --exclude`, `--exclude-flagged`) and
// returns the fit it keeps.
using FitOfRows = std::function<FitResult(const std::vector<size_t>& rows)>;
using PointSelection =
    std::function<FitResult(const std::vector<std::string>& where, const FitOfRows& fit)>;

struct FitRequest {
  const SlotDescriptor* slot = nullptr;  // a row fitted by SlotFitter::kThrottle or kForms
  EngineSpec engine;
  std::vector<DynoLog> logs;  // read with FitReadOptions
  SteadyStateOptions steady;
  ThrottleFitOptions throttle;  // the throttle and pressure slots
  SlotFitRequest forms;         // the form slots; its `slot` is the row's fitted_as
  PointSelection select;        // null: every point, one fit
  bool report_values = true;    // FitOutcome's observed, predicted and inputs
};

struct FitOutcome {
  FitResult result;      // not fitted (with why) where the points cannot carry the fit
  std::string response;  // what `observed` is, with its unit
  // At the points the fit used, in its order; empty where it kept no residuals.
  std::vector<double> observed, predicted;
  std::vector<std::pair<std::string, std::vector<double>>> inputs;
};

// What every log of a slot's fit must have (the thermal fit reads motoring logs too, so the
// losses'), and the fit's name in the reader's messages.
ReadOptions FitReadOptions(const SlotDescriptor& slot, const EngineSpec& engine);

// The request's fit. A motoring slot's log that is not a motoring log is an InputError; so
// is a request that names no form of the slot, or a row that is not fitted from steady
// points (manifold, rotational, fuel_film).
FitOutcome FitFromLogs(const FitRequest& request);

}  // namespace mvemcal
