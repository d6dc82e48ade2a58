#pragma once
// Penalised linear least squares: minimise sum w (r - X b)^2 + lambda s |D b|^2 with D the
// second differences of grid cells (a bilinear surface is not penalised), s = trace(X'WX) /
// trace(D'D) so lambda is scale-free, and lambda chosen by REML over 10^-6 .. 10^4 when not
// given. Serves the map forms (ve.map, eta_i.map, spark.map) and the lookup tables that the
// validation builds from measured data. Statistics use the effective number of parameters
// edf = trace(A^-1 X'WX), A = X'WX + lambda s D'D, and the Bayesian covariance s2 A^-1 with
// s2 = RSS / (n - edf), which carries the smoothing's bias besides the noise: the sandwich
// s2 A^-1 X'WX A^-1 does not, and on the bundled campaign's replicas its eta_v band covered
// the truth engine in 64 % of them, the Bayesian one in 99 %.

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

namespace mvemcal {

struct PenalisedFit {
  Eigen::VectorXd beta;
  Eigen::MatrixXd covariance;
  double lambda = 0.0;
  double edf = 0.0;
  double rss = 0.0;  // weighted
  std::string how;   // "given" or "chosen by K-fold cross-validation"
};

// D'D of the second differences along both axes of the grid (xs, ys), cells row-major (x
// outer), as columns `column[cell]` of a problem with k unknowns (-1: not an unknown). On
// uneven nodes (a grid from the data) they are divided differences, so the penalty
// approximates the integral of f''^2 whatever the spacing.
void AddSecondDifferences(const std::vector<double>& xs, const std::vector<double>& ys,
                          const std::vector<int>& column, Eigen::MatrixXd* dtd);

PenalisedFit SolvePenalised(const Eigen::MatrixXd& X, const Eigen::VectorXd& r,
                            const Eigen::VectorXd& w, const Eigen::MatrixXd& dtd, double lambda);

// A table over (xs, ys) from scattered points (x, y, z, weight): bilinear design, cells
// smoothed by SolvePenalised (lambda < 0: chosen by REML). Cells row-major (x outer).
PenalisedFit SmoothTable2D(const std::vector<double>& xs, const std::vector<double>& ys,
                           const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& z, const std::vector<double>& weight,
                           double lambda = -1.0);

}  // namespace mvemcal
