#pragma once
// The result of one fit (DESIGN.md section 4): for every parameter its value, standard error,
// 95 % interval, t-statistic and p-value, unit and whether it sits at a bound; the fit
// statistics; the correlation matrix; convergence, the solver's summary, warnings and
// provenance. Written as JSON (ToJson) and as a readable report (Report).

#include <Eigen/Dense>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/common/error.h"
#include "model/forms/maps.h"
#include "model/params/parameter_set.h"

namespace mvemcal {

struct ParameterEstimate {
  std::string name;
  std::string unit;
  double value = 0.0;
  double std_error = std::numeric_limits<double>::quiet_NaN();
  double ci_low = std::numeric_limits<double>::quiet_NaN();
  double ci_high = std::numeric_limits<double>::quiet_NaN();
  double t_statistic = std::numeric_limits<double>::quiet_NaN();
  double p_value = std::numeric_limits<double>::quiet_NaN();
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool fixed = false;
  bool at_bound = false;
  // Profile-likelihood 95 % interval (on request): where the RSS with this parameter held
  // and the others refitted rises to RSS (1 + F(0.95; 1, n-k) / (n-k)).
  double profile_low = std::numeric_limits<double>::quiet_NaN();
  double profile_high = std::numeric_limits<double>::quiet_NaN();
};

struct FitStatistics {
  size_t n = 0;       // observations
  size_t k = 0;       // free parameters
  // Distinct points among the observations (a row repeated with the same values is one
  // point); 0 where the fitter did not count them. A fit needs more distinct points than
  // free parameters; its degrees of freedom count every row, as NIST's certified errors do
  // (Chwirut1 and Nelson repeat rows as replicate measurements).
  size_t distinct = 0;
  double rss = 0.0;   // weighted residual sum of squares (at the loss' inliers, plain)
  double s2 = 0.0;    // rss / (n - k)
  double rmse = 0.0;  // sqrt(rss / n)
  double r2 = 0.0;
  double aicc = 0.0;
  double bic = 0.0;
  double cv_rmse = std::numeric_limits<double>::quiet_NaN();
  // Weighted by 1 / y^2 (the throttle's flow, the dyno load's power): rss, s2 and rmse are of
  // relative residuals, and s2 is the variance of a measurement's relative error.
  bool relative = false;

  // The degrees of freedom of the residual variance.
  double dof() const { return static_cast<double>(n) - static_cast<double>(k); }
};

// Per observation of a fit (its rows, in order): the leverage h_i (the diagonal of the hat
// matrix of the weighted Jacobian at the optimum, over its identifiable directions), the
// internally studentized residual sqrt(w_i) e_i / (s sqrt(1 - h_i)) and Cook's distance
// t_i^2 h_i / (k (1 - h_i)). Empty where not computed (the streaming fast path, no degrees of
// freedom).
struct PointDiagnostics {
  // |studentized| above this flags a point: 4 (a 1-in-15,000 event for normal errors, so
  // a map of a few hundred points flags none by chance).
  static constexpr double kThreshold = 4.0;
  std::vector<double> leverage, studentized, cooks_distance;
  std::vector<size_t> flagged;  // rows beyond the threshold, in order
  // Per fitted row, where it comes from ("FILE:LINE", OperatingPoint::where), where the
  // fitter knows it; empty otherwise.
  std::vector<std::string> where;
  bool empty() const { return studentized.empty(); }
};

// The warning naming the flagged points (by file and line where known), empty when none.
std::string FlaggedPointsWarning(const PointDiagnostics& points);

// A point the user left out of a fit (--exclude) or had refitted without (--exclude-flagged).
struct ExcludedPoint {
  std::string where;   // "FILE:LINE"
  std::string reason;  // "--exclude", or "flagged: studentized residual +5.2"
};

struct InputFile {
  std::string path;
  std::string sha256;
};

// How a fit ended, as Ceres' TerminationType: an outcome its caller reads, never an exception
// it has to catch (a candidate the data cannot fit, a fold with too few points). The user's
// own errors (an unknown form, a bad option) stay InputError.
enum class FitTermination {
  kNotFitted,       // nothing was solved: the data cannot carry the fit; `message` says why
                    // (too few points for its free parameters, a model not finite at its
                    // start, a quantity the logs lack)
  kConverged,       // the solver's tolerances were met, or the fit was solved directly
  kIterationLimit,  // stopped by the iteration limit (its cost had fallen; the estimate stands)
  kFailed,          // the solver stopped without a usable step (Ceres' FAILURE)
};

struct FitResult {
  std::string slot;
  std::string form_id;
  std::string expression;  // user-defined forms
  MapGrid grid;            // map forms: the nodes their cells sit on
  std::vector<ParameterEstimate> params;
  FitStatistics stats;
  Eigen::MatrixXd correlation;  // over all parameters (fixed ones have 0 off-diagonal, 1 diag)
  int rank = 0;                 // numerical rank of the Jacobian of the free parameters
  bool rank_deficient = false;  // rank below the free parameters: some direction undetermined
  FitTermination termination = FitTermination::kNotFitted;
  // Why the fit ended as it did where it did not converge: the solver's message, or what
  // kept it from being fitted. Empty when converged.
  std::string message;
  // Not fitted for a log's reason: that log's InputError (its file and line), which
  // ThrowIfNotFitted throws as it is; null otherwise.
  std::shared_ptr<const InputError> reason;
  int iterations = 0;  // solver iterations of the kept solve (0: a direct solve)
  std::string solver_summary;
  std::vector<std::string> warnings;
  // What was chosen from the data and how (the throttle's pressure-ratio cut), not a problem.
  std::vector<std::string> notes;
  std::vector<InputFile> inputs;
  std::string version;
  std::string command_line;
  std::vector<double> residuals;  // y - f, unweighted, per observation
  PointDiagnostics points;
  std::vector<ExcludedPoint> excluded;

  bool converged() const { return termination == FitTermination::kConverged; }
  bool fitted() const { return termination != FitTermination::kNotFitted; }
  // The user's boundary (a `fit` command, the Python module): a fit the data could not carry
  // becomes the InputError it is there (exit 2, the message naming the log where it can).
  void ThrowIfNotFitted() const;
  const ParameterEstimate& param(const std::string& name) const;
  // One line, as Ceres' Summary::BriefReport: slot and form, n and k, RMSE and R^2, and how
  // the solve ended ("converged in 12 iterations", "solved directly", "NOT converged"), with
  // the rank where the data do not determine every free parameter.
  std::string BriefReport() const;
};

// A fit the data cannot carry: nothing solved, and why (with the log's file and line).
FitResult NotFitted(std::string why);
FitResult NotFitted(const InputError& why);

nlohmann::json ToJson(const FitResult& result);
// The parameter set's entry of a fit: form, grid, values, covariance (from the standard
// errors and correlations; zero for fixed or undetermined parameters, which are listed) and
// the fit's record (ToJson) for the report.
SlotParameters ToSlotParameters(const FitResult& result);
// The parameter table with units, errors, intervals, the correlations, the fit statistics
// and the warnings, for stdout.
std::string Report(const FitResult& result);

// Adds the warning that a fit explains its data worse than their weighted mean would
// (R^2 < 0), once. Every fitter calls it after its statistics: such a fit is never shown
// "converged" without it.
void WarnIfWorseThanConstant(FitResult* result);

// Hex SHA-256 of a file's bytes (provenance).
std::string Sha256OfFile(const std::string& path);
std::string Sha256OfBytes(const std::string& bytes);

}  // namespace mvemcal
