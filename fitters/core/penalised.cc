#include "fitters/core/penalised.h"

#include <fmt/format.h>

#include <algorithm>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "model/tables/lookup_table.h"

namespace mvemcal {

void AddSecondDifferences(const std::vector<double>& xs, const std::vector<double>& ys,
                          const std::vector<int>& column, Eigen::MatrixXd* dtd) {
  const int nx = static_cast<int>(xs.size()), ny = static_cast<int>(ys.size());
  // f'' at node i from its neighbours (divided differences), in units of the axis' mean
  // spacing, weighted by the node's share of the axis: [1, -2, 1] on an even grid.
  auto add = [&](int a, int b, int c, const std::vector<double>& axis, int i) {
    const int idx[3] = {column[static_cast<size_t>(a)], column[static_cast<size_t>(b)],
                        column[static_cast<size_t>(c)]};
    if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0) return;  // a fixed cell: not penalised
    const size_t u = static_cast<size_t>(i);
    const double mean = (axis.back() - axis.front()) / static_cast<double>(axis.size() - 1);
    const double h1 = (axis[u] - axis[u - 1]) / mean, h2 = (axis[u + 1] - axis[u]) / mean;
    const double weight = std::sqrt(0.5 * (h1 + h2));
    const double coef[3] = {weight * 2.0 / (h1 * (h1 + h2)), -weight * 2.0 / (h1 * h2),
                            weight * 2.0 / (h2 * (h1 + h2))};
    for (int p = 0; p < 3; ++p) {
      for (int q = 0; q < 3; ++q) (*dtd)(idx[p], idx[q]) += coef[p] * coef[q];
    }
  };
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 1; iy + 1 < ny; ++iy) {
      add(ix * ny + iy - 1, ix * ny + iy, ix * ny + iy + 1, ys, iy);
    }
  }
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 1; ix + 1 < nx; ++ix) {
      add((ix - 1) * ny + iy, ix * ny + iy, (ix + 1) * ny + iy, xs, ix);
    }
  }
}

PenalisedFit SolvePenalised(const Eigen::MatrixXd& X, const Eigen::VectorXd& r0,
                            const Eigen::VectorXd& w, const Eigen::MatrixXd& dtd, double lambda) {
  const Eigen::Index N = X.rows(), K = X.cols();
  const Eigen::MatrixXd XtWX = X.transpose() * w.asDiagonal() * X;
  const double scale = XtWX.trace() / std::max(dtd.trace(), 1e-300);
  const Eigen::VectorXd XtWr = X.transpose() * (w.asDiagonal() * r0);
  const double ridge_factor = 1e-12;  // keeps cells no datum and no penalty reaches finite
  auto system = [&](double lam) {
    Eigen::MatrixXd A = XtWX + lam * scale * dtd;
    A.diagonal().array() += ridge_factor * std::max(A.diagonal().maxCoeff(), 1e-300);
    return A;
  };
  PenalisedFit fit;
  fit.lambda = lambda;
  fit.how = "given";
  if (lambda < 0) {
    // REML with the scale profiled out: minimise over lambda
    //   (n - m) log(|r - X b|^2_W + lambda s b'D'Db) + log|A| - rank(D'D) log lambda,
    // m the dimension of the penalty's null space (Wood 2011, JRSS B 73(1), section 2).
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scale * dtd,
                                                             Eigen::EigenvaluesOnly);
    const double tol = 1e-9 * std::max(eig.eigenvalues().maxCoeff(), 1e-300);
    const double rank = static_cast<double>((eig.eigenvalues().array() > tol).count());
    const double m = static_cast<double>(K) - rank;
    double best = std::numeric_limits<double>::infinity();
    for (int e = -12; e <= 8; ++e) {
      const double candidate = std::pow(10.0, 0.5 * e);
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(system(candidate));
      const Eigen::VectorXd beta = ldlt.solve(XtWr);
      const Eigen::VectorXd resid = r0 - X * beta;
      const double penalised_rss =
          resid.dot(w.asDiagonal() * resid) + candidate * scale * beta.dot(dtd * beta);
      const double criterion = (static_cast<double>(N) - m) * std::log(penalised_rss) +
                               ldlt.vectorD().array().abs().log().sum() -
                               rank * std::log(candidate);
      if (std::isfinite(criterion) && criterion < best) {
        best = criterion;
        fit.lambda = candidate;
      }
    }
    fit.how = "chosen by REML";
  }
  const Eigen::MatrixXd A = system(fit.lambda);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
  fit.beta = ldlt.solve(XtWr);
  const Eigen::MatrixXd AinvXtWX = ldlt.solve(XtWX);
  fit.edf = AinvXtWX.trace();
  const Eigen::VectorXd resid = r0 - X * fit.beta;
  fit.rss = resid.dot(w.asDiagonal() * resid);
  const double dof = static_cast<double>(N) - fit.edf;
  const double s2 = dof > 0 ? fit.rss / dof : std::numeric_limits<double>::quiet_NaN();
  // The Bayesian covariance s2 A^-1 (Wahba 1983, Nychka 1988; mgcv's Vp): beside the noise it
  // carries the smoothing's bias, so a band between logged points widens with the gap.
  fit.covariance = s2 * ldlt.solve(Eigen::MatrixXd::Identity(K, K));
  return fit;
}

PenalisedFit SmoothTable2D(const std::vector<double>& xs, const std::vector<double>& ys,
                           const std::vector<double>& x, const std::vector<double>& y,
                           const std::vector<double>& z, const std::vector<double>& weight,
                           double lambda) {
  const int nx = static_cast<int>(xs.size()), ny = static_cast<int>(ys.size());
  const Eigen::Index N = static_cast<Eigen::Index>(z.size()), K = nx * ny;
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(N, K);
  Eigen::VectorXd r(N), w(N);
  std::vector<double> unit(static_cast<size_t>(K), 0.0);
  for (Eigen::Index i = 0; i < N; ++i) {
    // The bilinear weights of point i: the table with one cell at 1, cell by cell would cost
    // K evaluations; the four corners are found directly.
    const auto bx = table_internal::Locate(xs.data(), nx, x[static_cast<size_t>(i)]);
    const auto by = table_internal::Locate(ys.data(), ny, y[static_cast<size_t>(i)]);
    for (int dx = 0; dx < 2; ++dx) {
      for (int dy = 0; dy < 2; ++dy) {
        const int cell = (bx.index + dx) * ny + (by.index + dy);
        unit[static_cast<size_t>(cell)] = 1.0;
        X(i, cell) = Interpolate2D(xs.data(), nx, ys.data(), ny, unit.data(),
                                   x[static_cast<size_t>(i)], y[static_cast<size_t>(i)]);
        unit[static_cast<size_t>(cell)] = 0.0;
      }
    }
    r(i) = z[static_cast<size_t>(i)];
    w(i) = weight.empty() ? 1.0 : weight[static_cast<size_t>(i)];
  }
  Eigen::MatrixXd dtd = Eigen::MatrixXd::Zero(K, K);
  std::vector<int> column(static_cast<size_t>(K));
  for (Eigen::Index c = 0; c < K; ++c) column[static_cast<size_t>(c)] = static_cast<int>(c);
  AddSecondDifferences(xs, ys, column, &dtd);
  return SolvePenalised(X, r, w, dtd, lambda);
}

}  // namespace mvemcal
