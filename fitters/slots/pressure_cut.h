#pragma once
// The throttle fit's pressure-ratio cut, chosen from the data. Near Pm = P0 the flow is set
// by the engine, not the throttle, and f is so steep there that the pressure sensor's noise
// becomes tens of percent of the flow: such points add noise rather than information in a
// fit of relative flow errors, and a form that is wrong there bends the fit everywhere else.
// How near is too near is a property of the campaign (its pressure noise, its throttle), so
// it is chosen by K-fold cross-validation:
//   - the candidate cuts are 0.90, 0.93, 0.95, 0.97, 0.98 and 0.99, those that leave enough
//     points to fit;
//   - every cut's fold fits are scored on the same held-out points, all those at or below
//     the largest cut, by the error of what the throttle model is for: the steady manifold
//     pressure. At each held-out point's angle, the fitted throttle's flow is balanced
//     against an engine that draws the measured flow at the measured Pm and scales with Pm
//     (speed density), and the Pm/P0 of that balance is compared with the measured one. The
//     error is finite where f is steep (a flow error there moves Pm little) and where it is
//     flat (choked: Pm moves with the flow), so every point, wide open included, is scored
//     alike, and a cut that fits only the small angles is scored on the large ones;
//   - the largest cut that predicts as well as the best is kept: its squared errors exceed
//     the best cut's, point by point, by less than one standard error of that paired
//     difference, or by a negligible 5 % of the best's mean (the one-standard-error rule of Hastie,
//     Tibshirani & Friedman, The Elements of Statistical Learning, 7.10, on paired errors: every
//     cut is scored on the same points, so the point-to-point noise cancels).
// The fits are of the form being fitted (its fold fits at each cut), so that `mvemcal fit`
// and `mvemcal run` choose the same cut for the same form; a comparison ranks its candidates
// at one given cut instead (the same points for every candidate). Sweeps of more than
// max_points points are subsampled (seeded) for the choice.

#include <string>
#include <vector>

#include "fitters/slots/throttle_fit.h"

namespace mvemcal {

struct CutChoiceOptions {
  std::vector<double> cuts = {0.90, 0.93, 0.95, 0.97, 0.98, 0.99};
  int folds = 5;
  unsigned long seed = 1;
  size_t max_points = 5000;
  // Below this many points at or below the largest cut no cut is chosen: the fallback is kept.
  size_t min_scored = 10;
  double fallback = 0.98;
  // An excess below this fraction of the best cut's mean squared error is negligible (2.5 %
  // in RMS), whatever its standard error: consistent but tiny differences are not a reason to
  // drop points.
  double tolerance = 0.05;
};

struct CutScore {
  double cut = 0.0;
  size_t fitted = 0;    // points at or below the cut
  double cv_rms = 0.0;  // RMS steady Pm/P0 error of the held-out points
  // The mean, over the scored points, of this cut's squared error less the best cut's
  // (0 for the best), and its standard error.
  double excess = 0.0;
  double std_error = 0.0;
};

struct PressureRatioCut {
  double chosen = 0.98;
  std::string form;  // the form fitted for the choice
  int folds = 5;
  double tolerance = 0.05;       // CutChoiceOptions::tolerance
  double scored_below = 0.99;    // the held-out points scored have Pm/P0 at or below this
  size_t scored = 0;             // how many
  std::vector<CutScore> scores;  // empty: too few points to choose; `chosen` is the fallback
  // One line for a fit's notes and a comparison's: the choice and every cut's score.
  std::string Describe() const;
};

// The cut for the form of `fit` (its max_pressure_ratio is ignored).
PressureRatioCut ChoosePressureRatioCut(const ThrottlePoints& points, const Constants& constants,
                                        const ThrottleFitOptions& fit,
                                        const CutChoiceOptions& options = {});

}  // namespace mvemcal
