#pragma once
// Penalised linear least squares: minimise sum w (r - X b)^2 + sum_k lambda_k s_k |D_k b|^2
// with D_0, D_1 the second differences of grid cells along each axis (a bilinear surface is
// not penalised), s_k = trace(X'WX) / trace(D_k'D_k) so each lambda is scale-free, and the
// lambdas, one per axis as in mgcv's tensor-product smooths (a speed ripple need not roughen
// the pressure direction), chosen by REML (over 10^-6 .. 10^4, refined by half decades) when not given. Serves the map
// forms (ve.map, eta_i.map, spark.map) and the lookup tables that the validation builds from
// measured data. Statistics use the effective number of parameters edf = trace(A^-1 X'WX),
// A = X'WX + sum lambda_k s_k D_k'D_k, and the Bayesian covariance s2 A^-1 with
// s2 = RSS / (n - edf), which carries the smoothing's bias besides the noise: the sandwich
// s2 A^-1 X'WX A^-1 does not, and on the bundled campaign's replicas its eta_v band covered
// the truth engine in 64 % of them.

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

namespace mvemcal {

// The second-difference penalties D_k'D_k along the grid's first (speed) and second axis.
using Penalties = std::array<Eigen::MatrixXd, 2>;

struct PenalisedFit {
  Eigen::VectorXd beta;
  Eigen::MatrixXd covariance;
  std::array<double, 2> lambda = {0.0, 0.0};  // per axis
  double edf = 0.0;
  double rss = 0.0;  // weighted
  std::string how;   // "given" or "chosen by REML"
};

// The second differences along each axis of an nx x ny grid, cells row-major (x outer), as
// columns `column[cell]` of a problem with k unknowns (-1: not an unknown). On a
// grid from the data the nodes are uneven; the differences are of the cells, as in
// P-splines (divided differences, tried, put the second engine's eta_v 2.03 % off at 4000
// rpm between its logged 37 and 74 kPa, where the truth test holds 2 %).
void AddSecondDifferences(int nx, int ny, const std::vector<int>& column, Penalties* penalties);

PenalisedFit SolvePenalised(const Eigen::MatrixXd& X, const Eigen::VectorXd& r,
                            const Eigen::VectorXd& w, const Penalties& penalties, double lambda);

// A table over (xs, ys) from scattered points (x, y, z, weight): bilinear design, cells
// smoothed by SolvePenalised (lambda < 0: chosen by REML). Cells row-major (x outer).
PenalisedFit SmoothTable2D(const std::vector<double>& xs, const std::vector<double>& ys,
                           const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& z, const std::vector<double>& weight,
                           double lambda = -1.0);

}  // namespace mvemcal
