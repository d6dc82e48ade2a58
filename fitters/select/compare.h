#pragma once
// Model selection: every candidate form of a slot fitted to the same data and scored the
// ways the regression practice of the seed's chapter 2, MATLAB MBC (PRESS RMSE) and lmfit
// (AIC, BIC) score them, all at once:
//   k, RMSE, max |error|, relative error (median, 95th percentile), AICc, BIC, delta-AICc
//   and Akaike weight, K-fold cross-validated RMSE (folds seeded), an extrapolation score
//   (fit on the interior of the axis range, predict the ends), the terms whose t-test is
//   not significant at 5 %, and the plausibility findings of the fitted forms.
// A candidate is a pair of closures (fit on some rows, predict every row), so every slot
// and user expressions plug in the same way (fitters/select/candidates.h builds them).
// A candidate the data cannot fit (FitTermination::kNotFitted) or that does not converge is
// reported with its reason, never dropped; an exception out of one (a user's error, a bug)
// stops the comparison.

#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "fitters/core/fit_result.h"
#include "fitters/core/folds.h"
#include "model/common/progress_callback.h"

namespace mvemcal {

// A curve of a fitted candidate for the report's figures ("g" over the angle, "f" over
// Pm/P0, ...), or a reference curve (the isentropic standard).
struct Curve {
  std::string figure;
  std::string label;
  std::vector<double> x, y;
};

struct Candidate {
  std::string id;  // form ids exactly as `mvemcal forms` prints them (G*F for the throttle)
  // Fits on the given rows of the problem; `warm` (may be null) is the fit on all rows, a
  // start for the fold and interior fits.
  std::function<FitResult(const std::vector<size_t>& rows, const FitResult* warm)> fit;
  // The response at every row of the problem with a fit's parameter values.
  std::function<std::vector<double>(const FitResult& fit)> predict;
  // Physics findings of the fitted forms (empty: plausible).
  std::function<std::vector<std::string>(const FitResult& fit)> check;
  // Optional: extra named scores and curves of a fit.
  std::function<std::map<std::string, double>(const FitResult& fit)> extras;
  std::function<std::vector<Curve>(const FitResult& fit)> curves;
};

struct ComparisonProblem {
  std::string slot;
  std::string response;  // "air mass flow [kg/s]"
  std::string axis;      // the extrapolation axis, e.g. "throttle angle [deg]"
  std::string metric;    // what rmse and cv_rmse measure ("relative flow residual", ...)
  std::vector<double> observed;
  std::vector<double> weight;      // of the fits; empty: 1
  std::vector<double> axis_value;  // per row
  // The inputs per row, each by name with its unit ("engine speed [rpm]"): the axes of the
  // report's residual plots.
  std::vector<std::pair<std::string, std::vector<double>>> inputs;
  std::vector<Candidate> candidates;
  std::vector<Curve> reference_curves;
  std::vector<std::string> notes;
};

struct CompareOptions {
  int folds = 5;
  unsigned long seed = 1;
  // The central fraction of the axis range fitted for the extrapolation score.
  double interior = 0.8;
  // cv_rmse, rmse, aicc, bic, akaike_weight, extrapolation_rmse, max_abs_error, rel_p95, k
  std::string rank_by = "cv_rmse";
  int threads = 2;
  ProgressCallback progress;  // over the comparison's fits; may be empty
  bool IsValid(std::string* error) const;
};

struct CandidateScore {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string id;
  bool ok = false;
  std::string failure;  // why not ok
  FitResult fit;
  std::vector<double> prediction;  // at every row
  size_t k = 0;
  double rmse = kNaN;  // sqrt(sum w e^2 / n): the fit's own metric
  double max_abs_error = kNaN;
  double rel_median = kNaN;  // |e| / |y| in %
  double rel_p95 = kNaN;
  double aicc = kNaN, bic = kNaN, delta_aicc = kNaN, akaike_weight = kNaN;
  double cv_rmse = kNaN;
  double extrapolation_rmse = kNaN;
  int cv_failures = 0;            // folds whose fit failed (cv_rmse is NaN then)
  std::string cv_failure;         // the first fold's reason
  int cv_at_iteration_limit = 0;  // fold fits stopped by the iteration limit (still used)
  std::vector<std::string> not_significant;
  std::vector<std::string> findings;
  std::map<std::string, double> extras;
  std::vector<Curve> curves;
};

struct ComparisonResult {
  std::string slot, response, axis, metric, rank_by;
  int folds = 0;
  unsigned long seed = 0;
  size_t n = 0;
  std::vector<CandidateScore> ranked;  // ok candidates, best first
  std::vector<CandidateScore> failed;  // in the problem's order
  std::vector<Curve> reference_curves;
  std::vector<std::string> notes;
  std::vector<double> observed, axis_value;
  std::vector<std::pair<std::string, std::vector<double>>> inputs;  // the problem's
};

// The value of a ranking column of a score (NaN when not computed).
double ScoreColumn(const CandidateScore& s, const std::string& column);

ComparisonResult Compare(const ComparisonProblem& problem, const CompareOptions& options);

}  // namespace mvemcal
