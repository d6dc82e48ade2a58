#include "fitters/core/penalised.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "model/common/demand.h"
#include "model/tables/lookup_table.h"

namespace mvemcal {

void AddSecondDifferences(int nx, int ny, const std::vector<int>& column, Penalties* penalties) {
  auto add = [&](int a, int b, int c, Eigen::MatrixXd* dtd) {
    const int idx[3] = {column[static_cast<size_t>(a)], column[static_cast<size_t>(b)],
                        column[static_cast<size_t>(c)]};
    if (idx[0] < 0 || idx[1] < 0 || idx[2] < 0) return;  // a fixed cell: not penalised
    const double coef[3] = {1.0, -2.0, 1.0};
    for (int p = 0; p < 3; ++p) {
      for (int q = 0; q < 3; ++q) (*dtd)(idx[p], idx[q]) += coef[p] * coef[q];
    }
  };
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 1; iy + 1 < ny; ++iy) {
      add(ix * ny + iy - 1, ix * ny + iy, ix * ny + iy + 1, &(*penalties)[1]);
    }
  }
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 1; ix + 1 < nx; ++ix) {
      add((ix - 1) * ny + iy, ix * ny + iy, (ix + 1) * ny + iy, &(*penalties)[0]);
    }
  }
}

PenalisedFit SolvePenalised(const Eigen::MatrixXd& X, const Eigen::VectorXd& r0,
                            const Eigen::VectorXd& w, const Penalties& penalties, double lambda) {
  const Eigen::Index N = X.rows(), K = X.cols();
  MVEMCAL_DEMAND(r0.size() == N && w.size() == N);
  const Eigen::MatrixXd XtWX = X.transpose() * w.asDiagonal() * X;
  const Eigen::VectorXd XtWr = X.transpose() * (w.asDiagonal() * r0);
  // Each axis' penalty scaled to the data's: lambda is scale-free.
  std::array<Eigen::MatrixXd, 2> S;
  for (size_t k = 0; k < 2; ++k) {
    const double trace = penalties[k].trace();  // 0: an axis of 2 nodes, nothing to penalise
    S[k] = trace > 0.0 ? Eigen::MatrixXd(XtWX.trace() / trace * penalties[k])
                       : Eigen::MatrixXd::Zero(K, K);
  }
  auto penalty = [&](const std::array<double, 2>& lam) {
    return Eigen::MatrixXd(lam[0] * S[0] + lam[1] * S[1]);
  };
  const double ridge_factor = 1e-12;  // keeps cells no datum and no penalty reaches finite
  auto system = [&](const std::array<double, 2>& lam) {
    Eigen::MatrixXd A = XtWX + penalty(lam);
    A.diagonal().array() += ridge_factor * std::max(A.diagonal().maxCoeff(), 1e-300);
    return A;
  };
  PenalisedFit fit;
  fit.lambda = {lambda, lambda};
  fit.how = "given";
  if (lambda < 0) {
    // REML with the scale profiled out (Wood 2011, JRSS B 73(1), section 2): minimise
    //   (n - m) log(|r - X b|^2_W + b'S b) + log|X'WX + S| - log|S|_+,  S = sum lambda_k S_k,
    // m the dimension of the penalties' common null space. |S|_+ is |S + P0| with P0 the
    // projector on that null space. Over a grid of every other decade, then one decade and a
    // half decade around the best.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S[0] + S[1]);
    const double tol = 1e-9 * std::max(eig.eigenvalues().maxCoeff(), 1e-300);
    Eigen::Index m = 0;
    while (m < K && eig.eigenvalues()(m) <= tol) ++m;
    const Eigen::MatrixXd null = eig.eigenvectors().leftCols(m);
    const Eigen::MatrixXd P0 = null * null.transpose();
    auto criterion = [&](const std::array<double, 2>& lam) {
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(system(lam));
      const Eigen::VectorXd beta = ldlt.solve(XtWr);
      const Eigen::VectorXd resid = r0 - X * beta;
      const Eigen::MatrixXd Sl = penalty(lam);
      const double penalised_rss =
          std::max(resid.dot(w.asDiagonal() * resid) + beta.dot(Sl * beta), 1e-300);
      const Eigen::LDLT<Eigen::MatrixXd> sl(Sl + P0);
      return (static_cast<double>(N - m)) * std::log(penalised_rss) +
             ldlt.vectorD().array().abs().log().sum() - sl.vectorD().array().abs().log().sum();
    };
    double best = std::numeric_limits<double>::infinity();
    fit.lambda = {1.0, 1.0};  // should no weight give a finite criterion
    auto consider = [&](const std::array<double, 2>& lam) {
      const double c = criterion(lam);
      if (std::isfinite(c) && c < best) {
        best = c;
        fit.lambda = lam;
      }
    };
    for (int a = -6; a <= 4; a += 2) {
      for (int b = -6; b <= 4; b += 2) consider({std::pow(10.0, a), std::pow(10.0, b)});
    }
    for (double step : {1.0, 0.5}) {
      const std::array<double, 2> centre = fit.lambda;
      for (double da : {-step, 0.0, step}) {
        for (double db : {-step, 0.0, step}) {
          consider({centre[0] * std::pow(10.0, da), centre[1] * std::pow(10.0, db)});
        }
      }
    }
    fit.how = "chosen by REML";
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(system(fit.lambda));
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
  Penalties penalties = {Eigen::MatrixXd::Zero(K, K), Eigen::MatrixXd::Zero(K, K)};
  std::vector<int> column(static_cast<size_t>(K));
  for (Eigen::Index c = 0; c < K; ++c) column[static_cast<size_t>(c)] = static_cast<int>(c);
  AddSecondDifferences(nx, ny, column, &penalties);
  return SolvePenalised(X, r, w, penalties, lambda);
}

}  // namespace mvemcal
