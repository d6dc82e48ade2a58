#pragma once
// Penalised linear least squares: minimise sum w (r - X b)^2 + lambda s |D b|^2 with D the
// second differences of grid cells (a bilinear surface is not penalised), s = trace(X'WX) /
// trace(D'D) so lambda is scale-free, and lambda chosen by K-fold cross-validation over
// 10^-6 .. 10^2 when not given. Serves the map forms (ve.map, eta_i.map) and the lookup tables
// that the validation builds from measured data. Statistics use the effective number of
// parameters edf = trace(A^-1 X'WX), A = X'WX + lambda s D'D, and the covariance
// s2 A^-1 X'WX A^-1 with s2 = RSS / (n - edf).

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

// D'D of the second differences along both axes of an nx x ny grid, cells row-major (x
// outer), as columns `column[cell]` of a problem with k unknowns (-1: not an unknown).
void AddSecondDifferences(int nx, int ny, const std::vector<int>& column, Eigen::MatrixXd* dtd);

PenalisedFit SolvePenalised(const Eigen::MatrixXd& X, const Eigen::VectorXd& r,
                            const Eigen::VectorXd& w, const Eigen::MatrixXd& dtd, double lambda,
                            int folds = 5, unsigned long seed = 1);

// A table over (xs, ys) from scattered points (x, y, z, weight): bilinear design, cells
// smoothed by SolvePenalised (lambda < 0: by cross-validation). Cells row-major (x outer).
PenalisedFit SmoothTable2D(const std::vector<double>& xs, const std::vector<double>& ys,
                           const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& z, const std::vector<double>& weight,
                           double lambda = -1.0);

}  // namespace mvemcal
