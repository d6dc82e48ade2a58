#pragma once
// The fuel_film slot from a time series of transients (throttle tip-ins at a measured air
// flow): the wall-wetting form's parameters such that the film model, driven by the measured
// injected fuel flow and the signals the form reads (Aquino: manifold temperature and throttle
// angle; Hendricks-Sorenson: speed and manifold pressure), gives the cylinders a fuel flow whose
// lambda = m_air / (m_fc L_th) matches the measured lambda.
//
// The film starts in equilibrium with the first sample's injection (the log should open on a
// steady stretch); it is integrated sample to sample by the classical Runge-Kutta method with
// the inputs linear in between (the film equation is linear in its state, its time constant
// 0.1-2 s against 10 ms samples), in double and under the fitters' Jet, so the derivatives are
// exact. Residuals in lambda; Ceres through the common least-squares core, with its
// statistics and its rank check. The lambda sensor's own lag and transport delay are not
// modelled: a log whose UEGO lags by more than a sample biases tau upward.
//
// Aquino's tau = f1 exp(-f2 Tm): with Tm held within 5 K over the log, f1 and f2 cannot be
// told apart, and f2 is held at its default (stated in the warnings) unless given.

#include <map>
#include <string>

#include "data/dynolog/dyno_log.h"
#include "fitters/core/fit_result.h"
#include "model/engine/engine_spec.h"
#include "model/forms/registry.h"

namespace mvemcal {

struct FuelFilmFitRequest {
  std::string form = DefaultFormId(Slot::kFuelFilm);
  std::map<std::string, double> fixed;  // parameters held at a value
};

// Not fitted (with why, the log named) where the log cannot carry the fit: a quantity it
// lacks, time that does not increase, under 20 samples. A request naming no fuel-film form
// or fixing a parameter the form lacks is an InputError.
FitResult FitFuelFilm(const DynoLog& log, const EngineSpec& engine,
                      const FuelFilmFitRequest& request = {});

// The lambda the film form predicts at the log's samples with parameters p (the fit's model,
// for tests and reports).
std::vector<double> PredictFuelFilmLambda(const DynoLog& log, const EngineSpec& engine,
                                          const std::string& form, const std::vector<double>& p);

}  // namespace mvemcal
