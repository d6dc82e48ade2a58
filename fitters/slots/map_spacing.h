#pragma once
// The node spacing of a map form's grid (ve.map, eta_i.map, spark.map), chosen from the data
// when engine.json's "map_grid" gives no pressure step. The grid spans the data's envelope
// (MapGridOf); its speed nodes are the logged speed levels (or engine.json's step), and its
// pressure step is chosen by K-fold cross-validation of the map fit:
//   - the candidates are MapGridOf's default step (about 12.5 kPa, at most 10 nodes) and half
//     of it (a quarter costs 3-10x the fit and never won on the bundled campaigns), to 0.5
//     kPa, those giving at most 61 nodes;
//   - every candidate is scored on every point held out, by the fit's own weighted residual:
//     a smoothed map (penalised least squares, a linear smoother at its REML weights) by its
//     exact leave-one-out residuals e_i / (1 - h_i) from the one fit (the weights are those
//     of all the points, as mgcv's GCV has them); any other fit by K folds that share the
//     grid of all the points (as a comparison's do);
//   - the coarsest step that predicts as well as the best is kept: its squared errors exceed
//     the best's, point by point, by less than one standard error of the paired difference,
//     or by 5 % of the best's mean (the one-standard-error rule, as for the throttle's
//     pressure-ratio cut: fitters/core/one_se_rule.h). The smoothness penalty (REML) keeps a
//     fine grid from overfitting; the rule keeps the grid no finer than the data need.

#include <string>
#include <vector>

#include "fitters/slots/form_fit.h"

namespace mvemcal {

struct SpacingChoiceOptions {
  std::vector<double> fractions = {1.0, 0.5};  // of the default pressure step
  int folds = 5;
  unsigned long seed = 1;
  size_t min_points = 20;  // fewer: the default step is kept
  double tolerance = 0.05;
};

struct SpacingScore {
  double pressure_step = 0.0;  // Pa
  size_t nodes = 0;            // pressure nodes
  double cv_rms = 0.0;         // RMS held-out weighted residual
  double excess = 0.0;         // mean squared-error excess over the best, and its std error
  double std_error = 0.0;
};

struct MapSpacingChoice {
  MapGrid grid;  // the chosen grid over all the points
  std::string form;
  int folds = 5;
  double tolerance = 0.05;
  std::vector<SpacingScore> scores;  // empty: not chosen (engine.json's step, or too few points)
  double chosen_step = 0.0;
  std::string Describe() const;  // one line for the fit's notes
};

// The grid for a map form of `request` over `points`: engine.json's map_grid where it gives a
// pressure step, else the step chosen by cross-validation.
MapSpacingChoice ChooseMapGrid(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                               const SlotFitRequest& request,
                               const SpacingChoiceOptions& options = {});

}  // namespace mvemcal
