#include "fitters/dynamic/one_parameter.h"

#include <boost/math/tools/minima.hpp>
#include <cmath>

namespace mvemcal {

FitResult FitOneParameter(const std::function<Eigen::VectorXd(double)>& residuals,
                          const std::vector<double>& observed, const ParameterSpec& spec) {
  auto rss = [&](double log_p) { return residuals(std::exp(log_p)).squaredNorm(); };
  // 16 bits: log p to 3e-5, i.e. p to 3e-5 relative, far inside any interval a time series
  // gives (the manifold volume's is 2e-3); each bit more costs a simulation of the log.
  const auto best =
      boost::math::tools::brent_find_minima(rss, std::log(spec.lower), std::log(spec.upper), 16);
  const double p = std::exp(best.first);
  const Eigen::VectorXd r = residuals(p);
  const double h = 1e-3 * p;
  Eigen::MatrixXd J(r.size(), 1);
  // d(simulated)/dp: the residual is measured - simulated.
  J.col(0) = (residuals(p - h) - residuals(p + h)) / (2.0 * h);
  ParameterSpec s = spec;
  s.start = p;
  FitResult result;
  StatisticsFromJacobian(J, r, observed, std::vector<double>(observed.size(), 1.0), {s}, {p},
                         LeastSquaresOptions{}, &result);
  result.termination = FitTermination::kConverged;
  // Samples of a time series are correlated: the per-point outlier rule does not apply.
  result.points = PointDiagnostics();
  result.residuals.assign(r.data(), r.data() + r.size());
  result.warnings.push_back(
      "fitted by simulation to a time series: its residuals are correlated, so the interval "
      "is optimistic");
  return result;
}

}  // namespace mvemcal
