#include "fitters/core/penalised.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "fitters/core/folds.h"
#include "model/tables/lookup_table.h"

namespace mvemcal {

void AddSecondDifferences(int nx, int ny, const std::vector<int>& column, Eigen::MatrixXd* dtd) {
  auto add = [&](int a, int b, int c) {
    const int idx[3] = {column[static_cast<size_t>(a)], column[static_cast<size_t>(b)],
                        column[static_cast<size_t>(c)]};
    if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0) return;  // a fixed cell: not penalised
    const double coef[3] = {1.0, -2.0, 1.0};
    for (int p = 0; p < 3; ++p) {
      for (int q = 0; q < 3; ++q) (*dtd)(idx[p], idx[q]) += coef[p] * coef[q];
    }
  };
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 1; iy + 1 < ny; ++iy) add(ix * ny + iy - 1, ix * ny + iy, ix * ny + iy + 1);
  }
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 1; ix + 1 < nx; ++ix) add((ix - 1) * ny + iy, ix * ny + iy, (ix + 1) * ny + iy);
  }
}

PenalisedFit SolvePenalised(const Eigen::MatrixXd& X, const Eigen::VectorXd& r0,
                            const Eigen::VectorXd& w, const Eigen::MatrixXd& dtd, double lambda,
                            int folds, unsigned long seed) {
  const Eigen::Index N = X.rows(), K = X.cols();
  const Eigen::MatrixXd XtWX = X.transpose() * w.asDiagonal() * X;
  const double scale = XtWX.trace() / std::max(dtd.trace(), 1e-300);
  auto solve = [&](double lam, const std::vector<Eigen::Index>& rows) {
    Eigen::MatrixXd A = lam * scale * dtd;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(K);
    for (Eigen::Index i : rows) {
      A.noalias() += w(i) * X.row(i).transpose() * X.row(i);
      b.noalias() += w(i) * r0(i) * X.row(i).transpose();
    }
    // A tiny ridge keeps cells no datum and no penalty reaches finite.
    A.diagonal().array() += 1e-12 * std::max(A.diagonal().maxCoeff(), 1e-300);
    return Eigen::VectorXd(A.ldlt().solve(b));
  };
  PenalisedFit fit;
  fit.lambda = lambda;
  fit.how = "given";
  if (lambda < 0) {
    const std::vector<int> fold = FoldAssignment(static_cast<size_t>(N), folds, seed);
    double best = std::numeric_limits<double>::infinity();
    for (int e = -12; e <= 4; ++e) {
      const double candidate = std::pow(10.0, 0.5 * e);
      double sse = 0.0;
      for (int k = 0; k < folds; ++k) {
        std::vector<Eigen::Index> train, test;
        for (Eigen::Index i = 0; i < N; ++i) {
          (fold[static_cast<size_t>(i)] == k ? test : train).push_back(i);
        }
        const Eigen::VectorXd beta = solve(candidate, train);
        for (Eigen::Index i : test) {
          const double r = r0(i) - X.row(i).dot(beta);
          sse += w(i) * r * r;
        }
      }
      if (std::isfinite(sse) && sse < best) {
        best = sse;
        fit.lambda = candidate;
      }
    }
    fit.how = fmt::format("chosen by {}-fold cross-validation", folds);
  }
  std::vector<Eigen::Index> all(static_cast<size_t>(N));
  for (Eigen::Index i = 0; i < N; ++i) all[static_cast<size_t>(i)] = i;
  fit.beta = solve(fit.lambda, all);
  Eigen::MatrixXd A = XtWX + fit.lambda * scale * dtd;
  A.diagonal().array() += 1e-12 * std::max(A.diagonal().maxCoeff(), 1e-300);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
  const Eigen::MatrixXd AinvXtWX = ldlt.solve(XtWX);
  fit.edf = AinvXtWX.trace();
  const Eigen::VectorXd resid = r0 - X * fit.beta;
  fit.rss = resid.dot(w.asDiagonal() * resid);
  const double dof = static_cast<double>(N) - fit.edf;
  const double s2 = dof > 0 ? fit.rss / dof : std::numeric_limits<double>::quiet_NaN();
  fit.covariance = s2 * AinvXtWX * ldlt.solve(Eigen::MatrixXd::Identity(K, K));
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
  AddSecondDifferences(nx, ny, column, &dtd);
  return SolvePenalised(X, r, w, dtd, lambda);
}

}  // namespace mvemcal
