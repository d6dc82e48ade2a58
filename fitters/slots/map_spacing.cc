#include "fitters/slots/map_spacing.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "fitters/core/folds.h"
#include "fitters/core/one_se_rule.h"
#include "model/common/expected.h"

namespace mvemcal {

std::string MapSpacingChoice::Describe() const {
  std::string table;
  for (const SpacingScore& s : scores) {
    table += fmt::format("{}{:g} kPa ({} nodes): {:.4g}", table.empty() ? "" : ", ",
                         s.pressure_step * 1e-3, s.nodes, s.cv_rms);
  }
  return fmt::format(
      "map grid {} x {} nodes, Pm every {:g} kPa, chosen by cross-validation of {} (leave-one-out "
      "at the smoothing weights, or {} folds): the coarsest whose held-out squared residuals "
      "exceed the best's by less than one standard "
      "error of their paired difference or {:g} % of the best's mean (RMS weighted residual: "
      "{}); engine.json's map_grid sets it instead",
      grid.speed.size(), grid.pressure.size(), chosen_step * 1e-3, form, folds, 100.0 * tolerance,
      table);
}

namespace {

// One spacing's cross-validated weighted squared errors, point by point, of the fit `r` on
// its grid (`all` the problem on all the points, for the response and its weights); none
// where a fit fails or an error is not finite.
std::optional<std::vector<double>> CrossValidatedSquares(const std::vector<OperatingPoint>& points,
                                                         const EngineSpec& engine,
                                                         const SlotFitRequest& r,
                                                         const SlotProblem& all, bool smoothed,
                                                         const std::vector<int>& fold, int folds) {
  std::vector<double> e2(points.size(), 0.0);
  bool ok = true;
  // A smoothed map is a linear smoother at its REML weights: its leave-one-out residuals
  // are e_i / (1 - h_i) from the one fit, with the penalised hat matrix's h_i (the PRESS
  // residuals of the fit's own diagnostics).
  const FitResult whole = FitSlot(points, engine, r);
  ok = whole.fitted();
  if (smoothed && whole.points.leverage.size() == points.size() &&
      whole.residuals.size() == points.size()) {
    for (size_t i = 0; i < points.size(); ++i) {
      const double e = whole.residuals[i] / (1.0 - std::min(whole.points.leverage[i], 1 - 1e-9));
      e2[i] = all.model->weight(i) * e * e;
      ok = ok && std::isfinite(e2[i]);
    }
  } else {
    // Otherwise K folds, every fold on the grid of all the points.
    for (int k = 0; k < folds && ok; ++k) {
      std::vector<OperatingPoint> train, test;
      std::vector<size_t> test_rows;
      for (size_t i = 0; i < points.size(); ++i) {
        if (fold[i] == k) {
          test.push_back(points[i]);
          test_rows.push_back(i);
        } else {
          train.push_back(points[i]);
        }
      }
      const FitResult fit = FitSlot(train, engine, r);
      if (!fit.converged()) {
        ok = false;
        break;
      }
      std::vector<double> values;
      for (const ParameterEstimate& p : fit.params) values.push_back(p.value);
      const std::vector<double> predicted = PredictSlot(test, engine, r, values);
      for (size_t j = 0; j < test_rows.size(); ++j) {
        const size_t i = test_rows[j];
        const double e = all.model->observed(i) - predicted[j];
        e2[i] = all.model->weight(i) * e * e;
        ok = ok && std::isfinite(e2[i]);
      }
    }
  }
  if (!ok) return std::nullopt;
  return e2;
}

}  // namespace

MapSpacingChoice ChooseMapGrid(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                               const SlotFitRequest& request, const SpacingChoiceOptions& options) {
  MapSpacingChoice out;
  out.folds = options.folds;
  out.tolerance = options.tolerance;
  Expected<MapGrid> engines = TryMapGridOf(points, engine.map_grid);
  if (!engines.ok()) return out;  // no grid: the fit says why
  out.grid = std::move(engines).value();
  if (engine.map_grid.pressure_step > 0.0 || points.size() < options.min_points ||
      out.grid.pressure.size() < 2) {
    return out;
  }
  const double default_step = out.grid.pressure[1] - out.grid.pressure[0];
  Expected<SlotProblem> built = TryBuildSlotProblem(points, engine, request);
  if (!built.ok()) return out;  // the fit says why
  const SlotProblem all = std::move(built).value();
  out.form = all.form_id;
  // A smoothed map (FitSlot's penalised path: every part linear, no robust loss) is a linear
  // smoother; any other fit is cross-validated by folds.
  const bool smoothed =
      request.least_squares.loss == "none" &&
      std::all_of(all.parts.begin(), all.parts.end(),
                  [](const SlotProblem::Part& p) { return p.form->linear_in_params; });
  const std::vector<int> fold = FoldAssignment(points.size(), options.folds, options.seed);
  std::vector<std::vector<double>> squared;
  std::vector<MapGrid> grids;
  for (double fraction : options.fractions) {
    MapSpacing spacing = engine.map_grid;
    // To 0.5 kPa: a step an engineer would write in engine.json.
    spacing.pressure_step = std::max(500.0, std::round(default_step * fraction / 500.0) * 500.0);
    SlotFitRequest r = request;
    if (fraction == 1.0) {
      r.map_grid = out.grid;  // the default grid itself (its nodes evenly over the envelope)
      spacing.pressure_step = default_step;
    } else {
      Expected<MapGrid> grid = TryMapGridOf(points, spacing);
      if (!grid.ok()) continue;  // more than 61 nodes
      r.map_grid = std::move(grid).value();
    }
    if (!grids.empty() && r.map_grid.pressure.size() == grids.back().pressure.size()) continue;
    std::optional<std::vector<double>> e2 =
        CrossValidatedSquares(points, engine, r, all, smoothed, fold, options.folds);
    if (!e2) continue;
    SpacingScore s;
    s.pressure_step = spacing.pressure_step;
    s.nodes = r.map_grid.pressure.size();
    double sum = 0.0;
    for (double v : *e2) sum += v;
    s.cv_rms = std::sqrt(sum / static_cast<double>(points.size()));
    out.scores.push_back(s);
    squared.push_back(std::move(*e2));
    grids.push_back(r.map_grid);
  }
  if (out.scores.empty()) return out;
  const std::vector<PairedExcess> rule = PairedOneStandardErrorRule(squared, options.tolerance);
  // From the finest to the coarsest: the coarsest within the rule is kept.
  size_t chosen = 0;
  for (size_t s = out.scores.size(); s-- > 0;) {
    out.scores[s].excess = rule[s].mean;
    out.scores[s].std_error = rule[s].std_error;
    if (rule[s].as_good) chosen = s;
  }
  out.grid = grids[chosen];
  out.chosen_step = out.scores[chosen].pressure_step;
  return out;
}

}  // namespace mvemcal
