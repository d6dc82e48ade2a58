#include "fitters/slots/pressure_cut.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "fitters/core/folds.h"
#include "fitters/core/one_se_rule.h"
#include "model/forms/form_parts.h"

namespace mvemcal {
namespace {

// The steady Pm/P0 at each point's angle where the fitted throttle's flow meets an engine
// that draws the measured flow at the measured pressure and scales with Pm (speed density):
// the root of h(p) = M_thr g f(p) - flow p / (Pm/P0) in [0, 1] (the model's flow falls from
// the choked flow to 0 at p = 1, the engine's rises from 0: h(0) >= 0 > h(1); a model flow
// <= 0 gives 0). By false position with the Illinois step (Dowell & Jarratt 1971: the end
// that stays is halved in h, so the bracket closes superlinearly), from a bracket of +/-0.02
// around the measured ratio where it holds one, to a step below 1e-13 (far below any
// sensor): a few evaluations of f where bisection takes 40; the angle's factor once.
std::vector<double> SteadyPressureRatio(const ThrottlePoints& at, const Constants& c,
                                        const ThrottleFitOptions& options,
                                        const std::vector<double>& values) {
  const size_t n = at.size();
  const ThrottleFactors model = ThrottleFactorsAt(at, c, options, values);
  // Every point's root at once, in lockstep: each round evaluates f at all the points still
  // open in one call (each point's own steps are those of a root found alone).
  auto h = [&](size_t j, double p, double fp) {
    return model.angle[j] * fp - at.flow[j] * p / at.pressure_ratio[j];
  };
  std::vector<double> out(n, 0.0), lo(n), hi(n), h_lo(n), h_hi(n), p(n), step(n);
  std::vector<int> side(n, 0);  // the end moved last: -1 lo, +1 hi
  std::vector<double> x(n), fx(n);
  // A fitted throttle balances near the measured ratio: bracket it there first, else the
  // whole [0, 1].
  for (size_t j = 0; j < n; ++j) {
    const double m = at.pressure_ratio[j];
    lo[j] = std::max(0.0, m - 0.02);
    hi[j] = std::min(1.0, m + 0.02);
  }
  model.pressure(lo.data(), n, x.data());
  model.pressure(hi.data(), n, fx.data());
  double f01[2];
  const double ends[2] = {0.0, 1.0};
  model.pressure(ends, 2, f01);
  std::vector<size_t> open;
  for (size_t j = 0; j < n; ++j) {
    h_lo[j] = h(j, lo[j], x[j]);
    h_hi[j] = h(j, hi[j], fx[j]);
    if (!(h_lo[j] > 0.0 && h_hi[j] < 0.0)) {
      lo[j] = 0.0;
      hi[j] = 1.0;
      h_lo[j] = h(j, 0.0, f01[0]);
      h_hi[j] = h(j, 1.0, f01[1]);
      if (!(h_lo[j] > 0.0)) continue;  // no flow above the engine's at p = 0: 0
      if (!(h_hi[j] < 0.0)) {          // the model still flows at p = 1: 1
        out[j] = 1.0;
        continue;
      }
    }
    p[j] = lo[j];
    open.push_back(j);
  }
  const std::vector<size_t> bracketed = open;
  for (int iteration = 0; iteration < 100 && !open.empty(); ++iteration) {
    for (size_t k = 0; k < open.size(); ++k) {
      const size_t j = open[k];
      double xj = hi[j] - h_hi[j] * (hi[j] - lo[j]) / (h_hi[j] - h_lo[j]);
      if (!(xj > lo[j] && xj < hi[j])) xj = 0.5 * (lo[j] + hi[j]);
      step[j] = std::abs(xj - p[j]);
      p[j] = xj;
      x[k] = xj;
    }
    model.pressure(x.data(), open.size(), fx.data());
    size_t kept = 0;
    for (size_t k = 0; k < open.size(); ++k) {
      const size_t j = open[k];
      const double hp = h(j, p[j], fx[k]);
      bool done = false;
      if (hp > 0.0) {
        lo[j] = p[j];
        h_lo[j] = hp;
        if (side[j] == -1) h_hi[j] *= 0.5;  // lo moved twice in a row: halve the end that stays
        side[j] = -1;
      } else if (hp < 0.0) {
        hi[j] = p[j];
        h_hi[j] = hp;
        if (side[j] == +1) h_lo[j] *= 0.5;
        side[j] = +1;
      } else {
        done = true;
      }
      done = done || step[j] < 1e-13 || hi[j] - lo[j] < 1e-13;
      if (!done) open[kept++] = j;
    }
    open.resize(kept);
  }
  for (size_t j : bracketed) out[j] = p[j];
  return out;
}

}  // namespace

std::string PressureRatioCut::Describe() const {
  if (scores.empty()) {
    return scored == 0
               ? fmt::format(
                     "Pm/P0 cut {:g}: too few points at or below {:g} to choose one by "
                     "cross-validation",
                     chosen, scored_below)
               : fmt::format(
                     "Pm/P0 cut {:g}: no candidate cut could be cross-validated (a fold fit "
                     "failed or did not converge at every cut)",
                     chosen);
  }
  std::string table;
  for (const CutScore& s : scores) {
    table += fmt::format("{}{:g}: {:.2f} %", table.empty() ? "" : ", ", s.cut, 100.0 * s.cv_rms);
  }
  return fmt::format(
      "Pm/P0 cut {:g}, chosen by {}-fold cross-validation of {}: the largest cut whose "
      "held-out squared errors of the steady Pm/P0 (against an engine drawing the measured "
      "flow, scaling with Pm) exceed the best cut's by less than one standard error of their "
      "paired difference or {:g} % of the best's mean, on the {} held-out points at or below "
      "{:g} (RMS in % of P0: {})",
      chosen, folds, form, 100.0 * tolerance, scored, scored_below, table);
}

PressureRatioCut ChoosePressureRatioCut(const ThrottlePoints& points, const Constants& c,
                                        const ThrottleFitOptions& fit,
                                        const CutChoiceOptions& options) {
  PressureRatioCut out;
  out.form = fit.physical   ? FormParts::Throttle(fit.cd_form, fit.area_form).id()
             : fit.g_custom ? fit.g_custom->id
                            : fit.g_form;
  if (!fit.physical) {
    out.form = FormParts::Throttle(out.form, fit.f_custom ? fit.f_custom->id : fit.f_form).id();
  }
  out.chosen = options.fallback;
  out.folds = options.folds;
  out.tolerance = options.tolerance;
  std::vector<double> cuts = options.cuts;
  std::sort(cuts.begin(), cuts.end());
  if (cuts.empty()) return out;
  out.scored_below = cuts.back();

  // The points any cut fits, subsampled (fold 0 of a seeded assignment) when there are many.
  std::vector<size_t> rows;
  for (size_t i = 0; i < points.size(); ++i) {
    if (points.pressure_ratio[i] <= cuts.back()) rows.push_back(i);
  }
  if (rows.size() > options.max_points) {
    const int parts = static_cast<int>((rows.size() + options.max_points - 1) / options.max_points);
    const std::vector<int> part = FoldAssignment(rows.size(), parts, options.seed);
    std::vector<size_t> kept;
    for (size_t r = 0; r < rows.size(); ++r) {
      if (part[r] == 0) kept.push_back(rows[r]);
    }
    rows = std::move(kept);
  }
  const std::vector<int> fold = FoldAssignment(rows.size(), options.folds, options.seed);
  const size_t scored = rows.size();
  if (scored < options.min_scored) return out;
  out.scored = scored;
  const ThrottlePoints sample = SubsetOf(points, rows);  // row r of the choice is sample[r]

  ThrottleFitOptions reference = fit;
  reference.max_pressure_ratio = 1.0;  // the training points are cut already
  reference.point_diagnostics = false;
  // The cut is chosen on one-pass fits weighted by the measured flow: the fit's own weights
  // (the final fit's) flatten the held-out errors over the cuts, so the noisiest points
  // near Pm = P0 would no longer be seen to hurt.
  reference.model_weights = false;
  const ThrottleSubsetFits fits(sample, c, reference);
  // Every cut's squared relative errors at the scored points, in one order (fold by fold).
  std::vector<std::vector<double>> squared;
  for (double cut : cuts) {
    CutScore score;
    score.cut = cut;
    score.fitted = static_cast<size_t>(std::count_if(
        sample.pressure_ratio.begin(), sample.pressure_ratio.end(),
        [&](double pr) { return pr <= cut; }));
    std::vector<double> e2;
    for (int k = 0; k < options.folds; ++k) {
      std::vector<size_t> train, test;
      for (size_t r = 0; r < scored; ++r) {
        if (fold[r] != k && sample.pressure_ratio[r] <= cut) train.push_back(r);
        if (fold[r] == k) test.push_back(r);
      }
      const std::optional<std::vector<double>> values = fits.Fit(train);
      if (!values) break;
      const std::vector<double> predicted =
          SteadyPressureRatio(SubsetOf(sample, test), c, reference, *values);
      for (size_t j = 0; j < test.size(); ++j) {
        const double e = predicted[j] - sample.pressure_ratio[test[j]];
        e2.push_back(e * e);
      }
    }
    // A fold fit that did not converge, or had too few points at this cut.
    if (e2.size() != scored) continue;
    double sum = 0.0;
    for (double v : e2) sum += v;
    score.cv_rms = std::sqrt(sum / static_cast<double>(scored));
    out.scores.push_back(score);
    squared.push_back(std::move(e2));
  }
  if (out.scores.empty()) return out;
  const std::vector<PairedExcess> rule = PairedOneStandardErrorRule(squared, options.tolerance);
  for (size_t s = 0; s < out.scores.size(); ++s) {
    out.scores[s].excess = rule[s].mean;
    out.scores[s].std_error = rule[s].std_error;
    if (rule[s].as_good) out.chosen = out.scores[s].cut;  // sorted: the largest
  }
  return out;
}

}  // namespace mvemcal
