#pragma once
// One positive parameter p of a dynamic model fitted by simulation: Brent's minimisation of
// the RSS of the residuals (measured - simulated) over log p in [lower, upper] (Boost.Math),
// then the statistics from the Jacobian by central differences at 1e-3 p. The residuals of a
// time series are correlated, so the interval is optimistic; the fitters say so.

#include <Eigen/Dense>
#include <functional>
#include <vector>

#include "fitters/core/fit_result.h"
#include "fitters/core/least_squares.h"

namespace mvemcal {

FitResult FitOneParameter(const std::function<Eigen::VectorXd(double)>& residuals,
                          const std::vector<double>& observed, const ParameterSpec& spec);

}  // namespace mvemcal
