#pragma once
// The throttle fit's internals its files share (throttle_fit.cc: the model and the Ceres
// fits; throttle_streamed.cc: the streamed normal-equation solve; throttle_subsets.cc: the
// subset fits of the cut choice). Not part of the fitters' interface.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fitters/slots/throttle_fit.h"

namespace mvemcal {
namespace throttle_internal {

// The points a fit uses (Pm/P0 at or below the cut) and their weights, over all the points.
class UsedPoints {
 public:
  // The options' cut is resolved (FitThrottle).
  // weight_flow: the flows relative errors are of (the model's), or null for the measured.
  UsedPoints(const ThrottlePoints& all, const ThrottleFitOptions& options,
             const std::vector<double>* weight_flow = nullptr)
      : all_(all),
        options_(options),
        cut_(options.max_pressure_ratio.value()),
        weight_flow_(weight_flow != nullptr ? *weight_flow : all.flow) {
    for (double pr : all.pressure_ratio) dropped_ += pr > cut_ ? 1 : 0;
  }
  const ThrottlePoints& all() const { return all_; }
  size_t dropped() const { return dropped_; }
  size_t size() const { return all_.size() - dropped_; }
  bool used(size_t i) const { return all_.pressure_ratio[i] <= cut_; }
  double cut() const { return cut_; }
  double weight(size_t i) const {
    if (!options_.relative_errors) return all_.weight.empty() ? 1.0 : all_.weight[i];
    const double m = std::max(std::abs(weight_flow_[i]), 1e-6);
    return 1.0 / (m * m);
  }
  // sqrt(weight(i)) without the square root where it is known (relative errors, none).
  double root_weight(size_t i) const {
    if (!options_.relative_errors) return all_.weight.empty() ? 1.0 : std::sqrt(all_.weight[i]);
    return 1.0 / std::max(std::abs(weight_flow_[i]), 1e-6);
  }
  // The used points with their weights, for the paths that iterate over a copy.
  ThrottlePoints Copy() const {
    ThrottlePoints points;
    points.inputs = all_.inputs;
    points.reference_pressure = all_.reference_pressure;
    points.reference_temperature = all_.reference_temperature;
    for (size_t i = 0; i < all_.size(); ++i) {
      if (!used(i)) continue;
      points.angle.push_back(all_.angle[i]);
      points.pressure_ratio.push_back(all_.pressure_ratio[i]);
      points.ambient_factor.push_back(all_.ambient_factor[i]);
      points.flow.push_back(all_.flow[i]);
      points.weight.push_back(weight(i));
      if (!all_.line.empty()) {
        points.log.push_back(all_.log[i]);
        points.line.push_back(all_.line[i]);
      }
    }
    return points;
  }

 private:
  const ThrottlePoints& all_;
  const ThrottleFitOptions& options_;
  double cut_;
  const std::vector<double>& weight_flow_;
  size_t dropped_ = 0;
};

// Weighted sums of the streamed normal equations over a range of points.
struct NormalSums {
  static constexpr size_t kMaxColumns = 4;
  long double xtx[kMaxColumns][kMaxColumns] = {};
  long double xty[kMaxColumns] = {};
  long double yty = 0.0L, wsum = 0.0L, wy = 0.0L, wyy = 0.0L;

  void Add(const NormalSums& o) {
    for (size_t p = 0; p < kMaxColumns; ++p) {
      xty[p] += o.xty[p];
      for (size_t q = 0; q < kMaxColumns; ++q) xtx[p][q] += o.xtx[p][q];
    }
    yty += o.yty;
    wsum += o.wsum;
    wy += o.wy;
    wyy += o.wyy;
  }
};

// The rows of the streamed solve without their weights, computed once per fit and shared by
// its passes (the fit, the reweighted refit, their predictions and the diagnostics): per used
// point, g's basis b(phi) (a g without a fixed part) and f(Pm/P0).
struct StreamedRows {
  size_t kg = 0;
  std::vector<size_t> index;  // the used points, into all the points
  std::vector<double> basis;  // index.size() x kg
  std::vector<double> fv;     // f(Pm/P0)
  bool empty() const { return index.empty(); }
};

// The k x k system of the sums, column-scaled, and its solution.
struct NormalSolve {
  Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic> XtX;
  Eigen::Matrix<long double, Eigen::Dynamic, 1> Xty;
  Eigen::MatrixXd gram, A;
  Eigen::VectorXd scale, sol;
};

// Why the first point of `rows` (all the points when null) with a flow of zero or less below
// its upstream pressure cannot be fitted; empty when there is none (throttle_fit.cc).
std::string ThrottleFlowProblem(const ThrottlePoints& points, const std::vector<size_t>* rows);

// Whether the normalised fit takes the streamed path (path 2; throttle_fit.cc).
bool Streamed(const FormInfo& g, const FormInfo& f, const ThrottleFitOptions& options);

// Whether a linear g has no fixed part, its basis at the open angle in `basis_open`
// (throttle_fit.cc).
bool ScaleInG(const FormInfo& g, const Constants& c, std::vector<double>* basis_open);

// The streamed path's rows of the used points (throttle_streamed.cc).
StreamedRows BuildStreamedRows(const UsedPoints& used, const Constants& c, const FormInfo& g,
                               const FormInfo& f);

// The sums over rows [first, last) of `rows`, or over the rows subset[first, last) when a
// subset is given (throttle_streamed.cc).
void AccumulateNormalSums(const UsedPoints& used, const StreamedRows& rows,
                          const std::vector<size_t>* subset, size_t first, size_t last,
                          NormalSums* out);

// The k x k system of the sums solved (throttle_streamed.cc).
NormalSolve SolveNormalSums(const NormalSums& sums, size_t kg);

// Path 2, the streamed fit of the a's (throttle_streamed.cc).
FitResult FitStreamed(const UsedPoints& used, const StreamedRows& rows,
                      const std::vector<ParameterSpec>& a_specs,
                      const LeastSquaresOptions& least_squares, bool diagnostics,
                      std::vector<double>* a);

// The streamed rows' predictions with the fit's values (throttle_streamed.cc).
std::vector<double> PredictStreamed(const ThrottlePoints& all, const StreamedRows& rows,
                                    const std::vector<double>& values);

}  // namespace throttle_internal
}  // namespace mvemcal
