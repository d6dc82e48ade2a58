#pragma once
// Weighted, bounded, robust nonlinear least squares on Ceres, with the statistics of every
// fit (DESIGN.md section 5): covariance scaled by s^2 = RSS/(n-k), standard errors, 95 %
// intervals from the t distribution, correlations, t-statistics and p-values, R^2, RMSE,
// AICc, BIC, parameters at a bound flagged, and rank deficiency detected and reported with
// the combination of parameters that the data cannot separate.
//
// A model is a RowModel: predictions for a range of rows, in double and in the ceres::Jet
// the solver differentiates with. Residuals are evaluated in chunks of rows per Ceres
// residual block (one row per block when a robust loss needs per-observation weighting).

#include <ceres/jet.h>

#include <memory>
#include <string>
#include <vector>

#include "fitters/core/fit_result.h"
#include "model/common/progress_callback.h"

namespace mvemcal {

// The Jet the generic path differentiates with: parameters are seeded in chunks of 8.
inline constexpr int kJetStride = 8;
using Jet8 = ceres::Jet<double, kJetStride>;
using LongJet8 = ceres::Jet<long double, kJetStride>;

class RowModel {
 public:
  virtual ~RowModel() = default;
  virtual size_t rows() const = 0;
  virtual size_t num_params() const = 0;
  virtual double observed(size_t row) const = 0;
  // The observation in extended precision, where the model keeps one (see PredictExtended).
  virtual long double observed_extended(size_t row) const { return observed(row); }
  virtual double weight(size_t /*row*/) const { return 1.0; }
  // f at rows [begin, end) into out[0 .. end-begin).
  virtual void Predict(const double* params, size_t begin, size_t end, double* out) const = 0;
  virtual void Predict(const Jet8* params, size_t begin, size_t end, Jet8* out) const = 0;
  // Optionally f in extended precision, so the final residual sum of squares of a fit with
  // residuals near the rounding of the data (NIST Lanczos1, RSS 1e-25) is not rounding
  // noise. Returns false when the model has no such path.
  virtual bool PredictExtended(const double* /*params*/, size_t /*begin*/, size_t /*end*/,
                               long double* /*out*/) const {
    return false;
  }
  // And its derivatives, for a final Gauss-Newton polish in extended precision.
  virtual bool PredictExtended(const LongJet8* /*params*/, size_t /*begin*/, size_t /*end*/,
                               LongJet8* /*out*/) const {
    return false;
  }
};

struct ParameterSpec {
  std::string name;
  std::string unit;
  double start = 0.0;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool fixed = false;
};

struct LeastSquaresOptions {
  enum class Method { kLevenbergMarquardt, kDogleg };
  Method method = Method::kLevenbergMarquardt;
  std::string loss = "none";  // none, huber, soft_l1, cauchy
  double loss_scale = 1.0;    // in units of the residual
  int max_iterations = 1000;
  double function_tolerance = 1e-15;
  double gradient_tolerance = 1e-15;
  double parameter_tolerance = 1e-15;
  size_t rows_per_block = 256;
  bool nonmonotonic_steps = false;
  double initial_trust_region_radius = 1e4;
  // When the first solve ends rank deficient (typically in a flat region such as an
  // exponential rate run off to infinity) or unconverged, solve again from the start with
  // this heavily damped initial trust region and keep the lower cost. 0 disables.
  double conservative_trust_region_radius = 1e-4;
  // Global search: > 0 runs `multistart` local searches (NLopt's BOBYQA, at most
  // kEvaluationsPerStart cost evaluations each) from quasi-random starts over the bounds,
  // every free parameter needing finite bounds, then polishes the best point with Ceres: a
  // cost linear in multistart, at most kMaxMultistart. The same seed gives the same result.
  static constexpr int kEvaluationsPerStart = 200;
  static constexpr int kMaxMultistart = 1000;
  int multistart = 0;
  ProgressCallback progress;  // over the global search's evaluations; may be empty
  unsigned long seed = 1;
  // Profile-likelihood intervals of every free parameter (plain least squares only).
  bool profile = false;
  // Relative singular value (of the column-scaled Jacobian) below which a direction is
  // taken as not identifiable.
  double rank_tolerance = 1e-9;

  bool IsValid(std::string* error) const;
};

// The rows that are distinct points of a fit: rows that differ in their observation, their
// weight or the model's prediction at `params` or at two points near them. A row repeated
// with the same values (the same inputs, as far as the model sees them) is one point however
// often it is given: it adds no degree of freedom.
size_t DistinctRows(const RowModel& model, const std::vector<double>& params);

// The first row at which the model's prediction at params is not finite; rows() if none.
size_t FirstNonFiniteRow(const RowModel& model, const std::vector<double>& params);

// Fits and fills every field of FitResult but slot, form_id, expression and provenance.
// Options that are not valid are the user's error (InputError). Data the fit cannot work
// from give a result that is not fitted (FitTermination::kNotFitted), before any work: no
// more observations than free parameters (no residual variance, so no intervals), or a model
// that is not finite at its start (y = b1/0, the log of a negative).
FitResult FitLeastSquares(const RowModel& model, const std::vector<ParameterSpec>& params,
                          const LeastSquaresOptions& options);

// The per-point diagnostics from the weighted residuals r, the leverages h (the hat
// matrix's diagonal), s^2 and the number of parameters k the hat matrix spans (Cook's
// distance), flagging |t| beyond the threshold.
void FillPointDiagnostics(const Eigen::VectorXd& r, std::vector<double> leverage, double s,
                          double k, PointDiagnostics* d);

// The statistics of a fit at `values` from the Jacobian J (n x k_all) of the weighted
// model (d sqrt(w) f / dp) and the weighted residuals r there. The linear fast paths call
// it with their design matrix.
void StatisticsFromJacobian(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                            const std::vector<double>& observed, const std::vector<double>& weights,
                            const std::vector<ParameterSpec>& specs,
                            const std::vector<double>& values, const LeastSquaresOptions& options,
                            FitResult* result);

// The parameter table of a fit from its covariance (over all parameters; fixed ones have zero
// rows): standard errors, t intervals with `dof` degrees of freedom, t and p, at-bound flags
// and warnings, the correlation matrix. Errors are left NaN when !full_rank or dof <= 0.
void FillParameterTable(const std::vector<ParameterSpec>& specs, const std::vector<double>& values,
                        const Eigen::MatrixXd& cov, bool full_rank, double dof, FitResult* result);
// The same with a flag per parameter: a rank-deficient fit still determines the parameters
// that no undetermined combination involves (their unit vector lies in the row space of the
// Jacobian); those keep their errors, the others are left NaN.
void FillParameterTable(const std::vector<ParameterSpec>& specs, const std::vector<double>& values,
                        const Eigen::MatrixXd& cov, const std::vector<bool>& estimable,
                        double dof, FitResult* result);

// The same from the normal equations: gram = J'J over all parameters (n observations), the
// RSS and the total sum of squares, for fast paths that never hold J.
void StatisticsFromNormalEquations(const Eigen::MatrixXd& gram, double rss, double tss, size_t n,
                                   const std::vector<ParameterSpec>& specs,
                                   const std::vector<double>& values,
                                   const LeastSquaresOptions& options, FitResult* result);

// The statistics of a fit at `values`, from the Jacobian of the weighted residuals there
// (through the model's Jets).
void FillStatistics(const RowModel& model, const std::vector<ParameterSpec>& specs,
                    const std::vector<double>& values, const LeastSquaresOptions& options,
                    FitResult* result);

}  // namespace mvemcal
