#include <array>
#include <functional>
#include <thread>

#include "fitters/slots/throttle_internal.h"
#include "model/common/demand.h"

namespace mvemcal {
namespace throttle_internal {
namespace {

// One block's sums with the column count K known at compile time (unrolled), in double,
// carried into `out` in long double.
template <size_t K>
void AddBlock(size_t m, const double* basis, const double* fv, const double* amb,
              const double* flow, const double* root_weight, NormalSums* out) {
  // L rows at a time, each into its own lane of the sums (independent additions the compiler
  // turns into vector instructions), the lanes added up in order at the end.
  constexpr size_t L = 4;
  double bxtx[K][K][L] = {}, bxty[K][L] = {}, byty[L] = {}, bw[L] = {}, bwy[L] = {}, bwyy[L] = {};
  auto row = [&](size_t i, size_t l) {
    const double sw = root_weight[i];
    const double w = sw * sw;
    const double scale = sw * fv[i] * amb[i];
    double xi[K];
    for (size_t j = 0; j < K; ++j) xi[j] = basis[i * K + j] * scale;
    const double yi = sw * flow[i];
    for (size_t p = 0; p < K; ++p) {
      bxty[p][l] += xi[p] * yi;
      for (size_t q = p; q < K; ++q) bxtx[p][q][l] += xi[p] * xi[q];
    }
    byty[l] += yi * yi;
    bw[l] += w;
    bwy[l] += w * flow[i];
    bwyy[l] += w * flow[i] * flow[i];
  };
  size_t i = 0;
  for (; i + L <= m; i += L) {
    for (size_t l = 0; l < L; ++l) row(i + l, l);
  }
  for (; i < m; ++i) row(i, 0);
  for (size_t l = 0; l < L; ++l) {
    for (size_t p = 0; p < K; ++p) {
      out->xty[p] += bxty[p][l];
      for (size_t q = p; q < K; ++q) out->xtx[p][q] += bxtx[p][q][l];
    }
    out->yty += byty[l];
    out->wsum += bw[l];
    out->wy += bwy[l];
    out->wyy += bwyy[l];
  }
}

// Rows [first, last) of `rows`' used points, in blocks of 512 (the forms' batched loops).
void FillStreamedRows(const ThrottlePoints& all, const Constants& c, const FormInfo& g,
                      const FormInfo& f, size_t first, size_t last, StreamedRows* rows) {
  constexpr size_t kBlock = 512;
  const size_t kg = rows->kg;
  std::array<double, kBlock> offset{}, angle{}, pr{};
  for (size_t begin = first; begin < last; begin += kBlock) {
    const size_t m = std::min(kBlock, last - begin);
    for (size_t i = 0; i < m; ++i) {
      angle[i] = all.angle[rows->index[begin + i]];
      pr[i] = all.pressure_ratio[rows->index[begin + i]];
    }
    g.linear_basis(c, angle.data(), m, 1, offset.data(), &rows->basis[begin * kg]);
    f.evaluate_many(c, nullptr, pr.data(), m, 1, &rows->fv[begin]);
  }
}

// Split over two threads from 50000 points (the machines this runs on have two cores).
bool TwoThreads(size_t points) {
  return points >= 50000 && std::thread::hardware_concurrency() >= 2;
}

}  // namespace

StreamedRows BuildStreamedRows(const UsedPoints& used, const Constants& c, const FormInfo& g,
                               const FormInfo& f) {
  StreamedRows rows;
  rows.kg = g.params.size();
  const ThrottlePoints& all = used.all();
  rows.index.reserve(used.size());
  for (size_t i = 0; i < all.size(); ++i) {
    if (used.used(i)) rows.index.push_back(i);
  }
  const size_t n = rows.index.size();
  rows.basis.resize(n * rows.kg);
  rows.fv.resize(n);
  if (TwoThreads(all.size())) {
    // The halves start on a block boundary, so both threads fill whole blocks.
    const size_t half = (n / 2) / 512 * 512;
    std::thread worker(FillStreamedRows, std::cref(all), std::cref(c), std::cref(g), std::cref(f),
                       half, n, &rows);
    FillStreamedRows(all, c, g, f, 0, half, &rows);
    worker.join();
  } else {
    FillStreamedRows(all, c, g, f, 0, n, &rows);
  }
  return rows;
}

// The sums over rows [first, last) of `rows`, or over the rows subset[first, last) when a
// subset is given, in blocks of 512.
void AccumulateNormalSums(const UsedPoints& used, const StreamedRows& rows,
                          const std::vector<size_t>* subset, size_t first, size_t last,
                          NormalSums* out) {
  constexpr size_t kBlock = 512;
  const ThrottlePoints& all = used.all();
  const size_t kg = rows.kg;
  std::array<double, kBlock> amb{}, flow{}, root_weight{}, fv_block{};
  std::vector<double> basis_block(subset != nullptr ? kBlock * kg : 0);
  for (size_t begin = first; begin < last; begin += kBlock) {
    const size_t m = std::min(kBlock, last - begin);
    for (size_t i = 0; i < m; ++i) {
      const size_t r = subset != nullptr ? (*subset)[begin + i] : begin + i;
      const size_t p = rows.index[r];
      amb[i] = all.ambient_factor[p];
      flow[i] = all.flow[p];
      root_weight[i] = used.root_weight(p);
      if (subset != nullptr) {
        fv_block[i] = rows.fv[r];
        for (size_t j = 0; j < kg; ++j) basis_block[i * kg + j] = rows.basis[r * kg + j];
      }
    }
    const double* b = subset != nullptr ? basis_block.data() : &rows.basis[begin * kg];
    const double* fv = subset != nullptr ? fv_block.data() : &rows.fv[begin];
    switch (kg) {
      case 1:
        AddBlock<1>(m, b, fv, amb.data(), flow.data(), root_weight.data(), out);
        break;
      case 2:
        AddBlock<2>(m, b, fv, amb.data(), flow.data(), root_weight.data(), out);
        break;
      case 3:
        AddBlock<3>(m, b, fv, amb.data(), flow.data(), root_weight.data(), out);
        break;
      default:
        AddBlock<4>(m, b, fv, amb.data(), flow.data(), root_weight.data(), out);
        break;
    }
  }
}

namespace {

// Rows [first, last): weighted residuals into r, leverages into h.
void StreamedDiagnosticsRange(const UsedPoints& used, const StreamedRows& rows,
                              const std::vector<double>& a, const Eigen::MatrixXd& gram_inverse,
                              size_t first, size_t last, double* r, double* h_out) {
  const ThrottlePoints& all = used.all();
  const size_t kg = rows.kg;
  double gi[NormalSums::kMaxColumns][NormalSums::kMaxColumns] = {};
  for (size_t p = 0; p < kg; ++p) {
    for (size_t q = 0; q < kg; ++q) {
      gi[p][q] = gram_inverse(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(q));
    }
  }
  double x[NormalSums::kMaxColumns];
  for (size_t row = first; row < last; ++row) {
    const size_t p = rows.index[row];
    const double scale = used.root_weight(p) * rows.fv[row] * all.ambient_factor[p];
    double fit = 0.0;
    for (size_t j = 0; j < kg; ++j) {
      x[j] = rows.basis[row * kg + j] * scale;
      fit += x[j] * a[j];
    }
    r[row] = used.root_weight(p) * all.flow[p] - fit;
    double h = 0.0;
    for (size_t j = 0; j < kg; ++j) {
      double gx = 0.0;
      for (size_t l = 0; l < kg; ++l) gx += gi[j][l] * x[l];
      h += x[j] * gx;
    }
    h_out[row] = h;
  }
}

// The per-point diagnostics of the streamed solve: h_i = x_i' (X'X)^-1 x_i and the residual
// y_i - x_i'a over the rows (never stored with their weights), split over two threads from
// 50000 points as the sums are.
void StreamedDiagnostics(const UsedPoints& used, const StreamedRows& rows,
                         const std::vector<double>& a, const Eigen::MatrixXd& gram_inverse,
                         double s, PointDiagnostics* d) {
  const size_t n = rows.index.size();
  Eigen::VectorXd r(static_cast<Eigen::Index>(n));
  std::vector<double> leverage(n);
  if (TwoThreads(used.all().size())) {
    std::thread worker(StreamedDiagnosticsRange, std::cref(used), std::cref(rows), std::cref(a),
                       std::cref(gram_inverse), n / 2, n, r.data(), leverage.data());
    StreamedDiagnosticsRange(used, rows, a, gram_inverse, 0, n / 2, r.data(), leverage.data());
    worker.join();
  } else {
    StreamedDiagnosticsRange(used, rows, a, gram_inverse, 0, n, r.data(), leverage.data());
  }
  FillPointDiagnostics(r, std::move(leverage), s, static_cast<double>(rows.kg), d);
}

}  // namespace

NormalSolve SolveNormalSums(const NormalSums& sums, size_t kg) {
  const Eigen::Index K = static_cast<Eigen::Index>(kg);
  NormalSolve s;
  s.XtX.resize(K, K);
  s.Xty.resize(K);
  for (Eigen::Index p = 0; p < K; ++p) {
    s.Xty(p) = sums.xty[p];
    for (Eigen::Index q = p; q < K; ++q) s.XtX(p, q) = s.XtX(q, p) = sums.xtx[p][q];
  }
  s.gram = s.XtX.cast<double>();
  s.scale.resize(K);
  for (Eigen::Index j = 0; j < K; ++j) {
    s.scale(j) = s.gram(j, j) > 0 ? 1.0 / std::sqrt(s.gram(j, j)) : 1.0;
  }
  s.A = s.scale.asDiagonal() * s.gram * s.scale.asDiagonal();
  s.sol = s.scale.asDiagonal() * s.A.ldlt().solve(s.scale.asDiagonal() * s.Xty.cast<double>());
  return s;
}

// Path 2, a linear g and an f without free parameters: streaming normal equations. Rows
// x_i = sqrt(w_i) b(phi_i) f(pr_i) ambient_i are accumulated into X'X, X'y and y'y in long
// double, so RSS = y'y - 2 a'X'y + a'X'Xa keeps its digits: one pass over the data, then a
// k x k solve (column-scaled LDLT) and the statistics from the same k x k system.
FitResult FitStreamed(const UsedPoints& used, const StreamedRows& rows,
                      const std::vector<ParameterSpec>& a_specs,
                      const LeastSquaresOptions& least_squares, bool diagnostics,
                      std::vector<double>* a) {
  const size_t kg = rows.kg;
  MVEMCAL_DEMAND(kg >= 1 && kg <= NormalSums::kMaxColumns);
  const Eigen::Index K = static_cast<Eigen::Index>(kg);
  const size_t n = rows.index.size();
  NormalSums sums;
  if (TwoThreads(used.all().size())) {
    NormalSums second;
    const size_t half = (n / 2) / 512 * 512;
    std::thread worker(AccumulateNormalSums, std::cref(used), std::cref(rows), nullptr, half, n,
                       &second);
    AccumulateNormalSums(used, rows, nullptr, 0, half, &sums);
    worker.join();
    sums.Add(second);
  } else {
    AccumulateNormalSums(used, rows, nullptr, 0, n, &sums);
  }
  const NormalSolve solve = SolveNormalSums(sums, kg);
  const auto& XtX = solve.XtX;
  const auto& Xty = solve.Xty;
  const Eigen::MatrixXd& gram = solve.gram;
  const Eigen::MatrixXd& A = solve.A;
  const Eigen::VectorXd& scale = solve.scale;
  const Eigen::VectorXd& sol = solve.sol;
  for (size_t j = 0; j < kg; ++j) (*a)[j] = sol(static_cast<Eigen::Index>(j));
  const Eigen::Matrix<long double, Eigen::Dynamic, 1> al = sol.cast<long double>();
  const long double rss = sums.yty - 2.0L * al.dot(Xty) + al.dot(XtX * al);
  // Total sum of squares of the weighted observations about their weighted mean.
  const long double mean = sums.wy / sums.wsum;
  const long double tss = sums.wyy - sums.wsum * mean * mean;
  FitResult fit;
  StatisticsFromNormalEquations(gram, static_cast<double>(std::max(rss, 0.0L)),
                                static_cast<double>(tss), used.size(), a_specs, *a, least_squares,
                                &fit);
  fit.termination = FitTermination::kConverged;
  fit.solver_summary = "linear in its coefficients: one direct solve";
  if (diagnostics && fit.stats.s2 > 0 && fit.rank == static_cast<int>(kg)) {
    const Eigen::MatrixXd gram_inverse =
        scale.asDiagonal() * A.ldlt().solve(Eigen::MatrixXd::Identity(K, K)) * scale.asDiagonal();
    StreamedDiagnostics(used, rows, *a, gram_inverse, std::sqrt(fit.stats.s2), &fit.points);
  }
  return fit;
}

// M_thr g(phi) f(Pm/P0) ambient at the streamed rows' points with the fit's values (M_thr,
// then g's coefficients), the measured flow at the points the rows leave out.
std::vector<double> PredictStreamed(const ThrottlePoints& all, const StreamedRows& rows,
                                    const std::vector<double>& values) {
  std::vector<double> out = all.flow;
  for (size_t r = 0; r < rows.index.size(); ++r) {
    double g = 0.0;
    for (size_t j = 0; j < rows.kg; ++j) g += values[1 + j] * rows.basis[r * rows.kg + j];
    const size_t p = rows.index[r];
    out[p] = values[0] * g * rows.fv[r] * all.ambient_factor[p];
  }
  return out;
}

}  // namespace throttle_internal
}  // namespace mvemcal
