#include "fitters/core/least_squares.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <nlopt.hpp>
#include <random>

#include "model/common/error.h"

namespace mvemcal {
namespace {

// Residuals r_i = sqrt(w_i) (y_i - f_i) for rows [begin, end).
struct ChunkResidual {
  const RowModel* model;
  size_t begin;
  size_t end;

  template <typename T>
  bool operator()(T const* const* params, T* residuals) const {
    model->Predict(params[0], begin, end, residuals);
    for (size_t i = begin; i < end; ++i) {
      T& r = residuals[i - begin];
      r = std::sqrt(model->weight(i)) * (model->observed(i) - r);
    }
    return true;
  }
};

using ChunkCost = ceres::DynamicAutoDiffCostFunction<ChunkResidual, kJetStride>;

std::unique_ptr<ChunkCost> MakeCost(const RowModel& model, size_t begin, size_t end) {
  auto cost = std::make_unique<ChunkCost>(new ChunkResidual{&model, begin, end});
  cost->AddParameterBlock(static_cast<int>(model.num_params()));
  cost->SetNumResiduals(static_cast<int>(end - begin));
  return cost;
}

ceres::LossFunction* MakeLoss(const LeastSquaresOptions& o) {
  if (o.loss == "huber") return new ceres::HuberLoss(o.loss_scale);
  if (o.loss == "soft_l1") return new ceres::SoftLOneLoss(o.loss_scale);
  if (o.loss == "cauchy") return new ceres::CauchyLoss(o.loss_scale);
  return nullptr;
}

// Weighted RSS in extended precision at p, or -1 when the model has no extended path.
long double ExtendedRss(const RowModel& model, const std::vector<long double>& p) {
  const size_t n = model.rows();
  std::vector<LongJet8> pj(p.size());
  for (size_t j = 0; j < p.size(); ++j) pj[j] = LongJet8(p[j]);
  std::vector<LongJet8> f(std::min<size_t>(n, 4096));
  long double rss = 0.0L;
  for (size_t b = 0; b < n; b += 4096) {
    const size_t e = std::min(n, b + 4096);
    f.resize(e - b);
    if (!model.PredictExtended(pj.data(), b, e, f.data())) return -1.0L;
    for (size_t i = b; i < e; ++i) {
      const long double d = model.observed_extended(i) - f[i - b].a;
      rss += static_cast<long double>(model.weight(i)) * d * d;
    }
  }
  return rss;
}

// A few Gauss-Newton steps in long double from the double solution, with exact derivatives
// (Jets over long double). Double-precision LM stops where rounding of the residuals hides
// further progress; on problems whose residuals are near the data's rounding (NIST Lanczos1)
// this polish recovers the last digits. Unbounded, unweighted-loss fits only; a step is
// kept only when it lowers the extended RSS.
void PolishExtended(const RowModel& model, const std::vector<ParameterSpec>& specs,
                    std::vector<double>* x) {
  const size_t n = model.rows();
  std::vector<size_t> free;
  for (size_t j = 0; j < specs.size(); ++j) {
    if (specs[j].fixed) continue;
    if (std::isfinite(specs[j].lower) || std::isfinite(specs[j].upper)) return;
    free.push_back(j);
  }
  if (free.empty() || n <= free.size()) return;
  std::vector<long double> p(x->begin(), x->end());
  long double rss = ExtendedRss(model, p);
  if (rss < 0) return;
  using Matrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
  for (int iteration = 0; iteration < 4; ++iteration) {
    Matrix J(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(free.size()));
    Vector r(static_cast<Eigen::Index>(n));
    std::vector<LongJet8> pj(p.size());
    std::vector<LongJet8> f(n);
    for (size_t start = 0; start < free.size(); start += kJetStride) {
      for (size_t j = 0; j < p.size(); ++j) pj[j] = LongJet8(p[j]);
      for (size_t c = start; c < std::min(free.size(), start + kJetStride); ++c) {
        pj[free[c]] = LongJet8(p[free[c]], static_cast<int>(c - start));
      }
      if (!model.PredictExtended(pj.data(), 0, n, f.data())) return;
      for (size_t i = 0; i < n; ++i) {
        const long double sw = std::sqrt(static_cast<long double>(model.weight(i)));
        r(static_cast<Eigen::Index>(i)) = sw * (model.observed_extended(i) - f[i].a);
        for (size_t c = start; c < std::min(free.size(), start + kJetStride); ++c) {
          J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(c)) = sw * f[i].v[c - start];
        }
      }
    }
    const Vector step = J.colPivHouseholderQr().solve(r);
    std::vector<long double> trial = p;
    for (size_t c = 0; c < free.size(); ++c) trial[free[c]] += step(static_cast<Eigen::Index>(c));
    const long double trial_rss = ExtendedRss(model, trial);
    if (!(trial_rss < rss)) break;
    p = trial;
    rss = trial_rss;
  }
  for (size_t j = 0; j < p.size(); ++j) (*x)[j] = static_cast<double>(p[j]);
}

// One Ceres solve from *point (overwritten with the solution) with the given initial trust
// region, parameters fixed and bounded as `specs` say.
ceres::Solver::Summary SolveOnce(const RowModel& model, const std::vector<ParameterSpec>& specs,
                                 const LeastSquaresOptions& options, std::vector<double>* point,
                                 double radius) {
  const size_t n = model.rows();
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const size_t per_block = options.loss == "none" ? options.rows_per_block : 1;
  for (size_t b = 0; b < n; b += per_block) {
    problem.AddResidualBlock(MakeCost(model, b, std::min(n, b + per_block)).release(),
                             MakeLoss(options), point->data());
  }
  std::vector<int> fixed;
  for (size_t j = 0; j < specs.size(); ++j) {
    if (specs[j].fixed) fixed.push_back(static_cast<int>(j));
  }
  if (fixed.size() == specs.size()) {
    problem.SetParameterBlockConstant(point->data());
  } else if (!fixed.empty()) {
    problem.SetManifold(point->data(),
                        new ceres::SubsetManifold(static_cast<int>(specs.size()), fixed));
  }
  for (size_t j = 0; j < specs.size(); ++j) {
    if (specs[j].fixed) continue;
    if (std::isfinite(specs[j].lower)) {
      problem.SetParameterLowerBound(point->data(), static_cast<int>(j), specs[j].lower);
    }
    if (std::isfinite(specs[j].upper)) {
      problem.SetParameterUpperBound(point->data(), static_cast<int>(j), specs[j].upper);
    }
  }
  ceres::Solver::Options solver;
  solver.trust_region_strategy_type = options.method == LeastSquaresOptions::Method::kDogleg
                                          ? ceres::DOGLEG
                                          : ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.num_threads = 1;
  solver.use_nonmonotonic_steps = options.nonmonotonic_steps;
  solver.initial_trust_region_radius = radius;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  return summary;
}

// AICc and BIC of a Gaussian likelihood at the RSS with k effective parameters.
void SetInformationCriteria(double kk, FitStatistics* s) {
  const double nn = static_cast<double>(s->n);
  const double loglik_term = nn * std::log(std::max(s->rss, 1e-300) / nn);
  s->aicc = loglik_term + 2.0 * kk +
            (nn - kk - 1.0 > 0 ? 2.0 * kk * (kk + 1.0) / (nn - kk - 1.0)
                               : std::numeric_limits<double>::infinity());
  s->bic = loglik_term + kk * std::log(nn);
}

// A robust loss weighs large residuals down, so the plain s^2 (J'J)^-1, which counts every
// residual in full, is too wide under outliers (2.5-3.6x, and 100 % coverage). The
// M-estimator's sandwich instead (Huber 1967; with White's n / (n - k)): with Ceres'
// rho(s), s = r^2, psi(r) = rho'(r^2) r and psi'(r) = rho'(r^2) + 2 r^2 rho''(r^2),
//   A = sum psi'(r_i) J_i J_i',  B = sum psi(r_i)^2 J_i J_i',  Cov = n/(n-k) A^-1 B A^-1.
// A redescending loss's psi' < 0 far out counts as 0. Returns false (and leaves the plain
// covariance) where A is singular.
bool RobustCovariance(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                      const std::vector<ParameterSpec>& specs, const std::vector<double>& values,
                      const LeastSquaresOptions& options, FitResult* result) {
  std::vector<size_t> free;
  for (size_t j = 0; j < specs.size(); ++j) {
    if (!specs[j].fixed) free.push_back(j);
  }
  const auto k = static_cast<Eigen::Index>(free.size());
  const auto n = static_cast<Eigen::Index>(r.size());
  if (k == 0 || n <= k) return false;
  const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options));
  // Columns scaled by |p| (as for the plain covariance) for the conditioning of A.
  Eigen::VectorXd scale(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    const double magnitude = std::abs(values[free[static_cast<size_t>(c)]]);
    scale(c) = magnitude > 0 ? magnitude : 1.0;
  }
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(k, k), B = Eigen::MatrixXd::Zero(k, k);
  Eigen::VectorXd g(k);
  for (Eigen::Index i = 0; i < n; ++i) {
    double rho[3];
    loss->Evaluate(r(i) * r(i), rho);
    const double psi = rho[1] * r(i);
    const double dpsi = std::max(0.0, rho[1] + 2.0 * r(i) * r(i) * rho[2]);
    for (Eigen::Index c = 0; c < k; ++c) g(c) = J(i, static_cast<Eigen::Index>(free[static_cast<size_t>(c)])) * scale(c);
    A.noalias() += dpsi * g * g.transpose();
    B.noalias() += psi * psi * g * g.transpose();
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (lu.rank() < k) return false;
  const Eigen::MatrixXd a_inv = lu.inverse();
  const Eigen::MatrixXd scaled =
      static_cast<double>(n) / static_cast<double>(n - k) * a_inv * B * a_inv;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(specs.size()),
                                              static_cast<Eigen::Index>(specs.size()));
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) {
      cov(static_cast<Eigen::Index>(free[static_cast<size_t>(a)]),
          static_cast<Eigen::Index>(free[static_cast<size_t>(b)])) = scale(a) * scaled(a, b) * scale(b);
    }
  }
  FillParameterTable(specs, values, cov, true, static_cast<double>(n - k), result);
  result->notes.push_back(fmt::format(
      "standard errors and intervals from the robust (sandwich) covariance of the {} loss "
      "(scale {:g}), not s^2 (J'J)^-1",
      options.loss, options.loss_scale));
  return true;
}

}  // namespace

bool LeastSquaresOptions::IsValid(std::string* error) const {
  auto bad = [&](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (loss != "none" && loss != "huber" && loss != "soft_l1" && loss != "cauchy") {
    return bad(fmt::format("unknown loss '{}': expected none, huber, soft_l1 or cauchy", loss));
  }
  if (!(loss_scale > 0.0)) return bad("the loss scale must be positive");
  if (max_iterations < 1) return bad("max_iterations must be at least 1");
  if (rows_per_block < 1) return bad("rows_per_block must be at least 1");
  if (multistart < 0 || multistart > kMaxMultistart) {
    return bad(fmt::format("multistart must be in [0, {}], got {}", kMaxMultistart, multistart));
  }
  return true;
}

void FillStatistics(const RowModel& model, const std::vector<ParameterSpec>& specs,
                    const std::vector<double>& values, const LeastSquaresOptions& options,
                    FitResult* result) {
  const size_t n = model.rows();
  const size_t k_all = specs.size();

  // Jacobian of the weighted residuals (n x k_all) and the residuals, through the same Jets.
  Eigen::MatrixXd J(n, k_all);
  Eigen::VectorXd r(n);
  result->residuals.assign(n, 0.0);
  std::vector<Jet8> p(k_all);
  std::vector<Jet8> f;
  const size_t block = 4096;
  for (size_t start = 0; start < k_all || start == 0; start += kJetStride) {
    for (size_t j = 0; j < k_all; ++j) {
      p[j] = (j >= start && j < start + kJetStride) ? Jet8(values[j], static_cast<int>(j - start))
                                                    : Jet8(values[j]);
    }
    for (size_t b = 0; b < n; b += block) {
      const size_t e = std::min(n, b + block);
      f.resize(e - b);
      model.Predict(p.data(), b, e, f.data());
      for (size_t i = b; i < e; ++i) {
        const double sw = std::sqrt(model.weight(i));
        r(static_cast<Eigen::Index>(i)) = sw * (model.observed(i) - f[i - b].a);
        result->residuals[i] = model.observed(i) - f[i - b].a;
        for (size_t j = start; j < std::min(k_all, start + kJetStride); ++j) {
          J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
              -sw * f[i - b].v[j - start];
        }
      }
    }
    if (k_all == 0) break;
  }

  std::vector<double> observed(n), weights(n);
  for (size_t i = 0; i < n; ++i) {
    observed[i] = model.observed(i);
    weights[i] = model.weight(i);
  }
  result->stats.distinct = DistinctRows(model, values);
  StatisticsFromJacobian(-J, r, observed, weights, specs, values, options, result);
  if (options.loss != "none" && !result->rank_deficient) {
    RobustCovariance(J, r, specs, values, options, result);
  }
  {
    std::vector<long double> fx(std::min<size_t>(n, block));
    long double rss = 0.0L;
    bool extended = n > 0;
    for (size_t b = 0; b < n && extended; b += block) {
      const size_t e = std::min(n, b + block);
      fx.resize(e - b);
      extended = model.PredictExtended(values.data(), b, e, fx.data());
      for (size_t i = b; extended && i < e; ++i) {
        const long double d = model.observed_extended(i) - fx[i - b];
        rss += static_cast<long double>(model.weight(i)) * d * d;
      }
    }
    if (extended) {
      // Refresh the RSS-derived statistics from the extended-precision sum.
      FitStatistics& s = result->stats;
      s.rss = static_cast<double>(rss);
      s.rmse = std::sqrt(s.rss / static_cast<double>(n));
      SetInformationCriteria(
          static_cast<double>(std::min<size_t>(s.k, static_cast<size_t>(result->rank))), &s);
    }
  }
}

void FillParameterTable(const std::vector<ParameterSpec>& specs, const std::vector<double>& values,
                        const Eigen::MatrixXd& cov, bool full_rank, double dof, FitResult* result) {
  FillParameterTable(specs, values, cov, std::vector<bool>(specs.size(), full_rank), dof, result);
}

void FillParameterTable(const std::vector<ParameterSpec>& specs, const std::vector<double>& values,
                        const Eigen::MatrixXd& cov, const std::vector<bool>& estimable, double dof,
                        FitResult* result) {
  const size_t k_all = specs.size();
  double t_quantile = std::numeric_limits<double>::quiet_NaN();
  std::unique_ptr<boost::math::students_t_distribution<double>> t_dist;
  if (dof > 0) {
    t_dist = std::make_unique<boost::math::students_t_distribution<double>>(dof);
    t_quantile = boost::math::quantile(*t_dist, 0.975);
  }
  result->params.clear();
  for (size_t j = 0; j < k_all; ++j) {
    ParameterEstimate e;
    e.name = specs[j].name;
    e.unit = specs[j].unit;
    e.value = values[j];
    e.lower = specs[j].lower;
    e.upper = specs[j].upper;
    e.fixed = specs[j].fixed;
    const double width = std::max(std::abs(e.value), 1.0) * 1e-9;
    e.at_bound = !e.fixed && ((std::isfinite(e.lower) && std::abs(e.value - e.lower) <= width) ||
                              (std::isfinite(e.upper) && std::abs(e.upper - e.value) <= width));
    if (!e.fixed && estimable[j] && dof > 0) {
      e.std_error =
          std::sqrt(std::max(0.0, cov(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j))));
      e.ci_low = e.value - t_quantile * e.std_error;
      e.ci_high = e.value + t_quantile * e.std_error;
      e.t_statistic =
          e.std_error > 0 ? e.value / e.std_error : std::numeric_limits<double>::infinity();
      e.p_value =
          std::isfinite(e.t_statistic)
              ? 2.0 * boost::math::cdf(boost::math::complement(*t_dist, std::abs(e.t_statistic)))
              : 0.0;
    }
    if (e.at_bound) {
      std::string warning = fmt::format(
          "parameter {} = {:.6g} is at its bound [{:g}, {:g}]: its interval assumes it is free",
          e.name, e.value, e.lower, e.upper);
      // Once, also when a fitter fills the table again (a reparametrisation, a robust loss).
      if (std::find(result->warnings.begin(), result->warnings.end(), warning) ==
          result->warnings.end()) {
        result->warnings.push_back(std::move(warning));
      }
    }
    result->params.push_back(e);
  }
  result->correlation =
      Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(k_all), static_cast<Eigen::Index>(k_all));
  for (size_t a = 0; a < k_all; ++a) {
    for (size_t b = 0; b < k_all; ++b) {
      const double da = cov(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(a));
      const double db = cov(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(b));
      if (a != b && da > 0 && db > 0) {
        result->correlation(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) =
            cov(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) / std::sqrt(da * db);
      }
    }
  }
}

void StatisticsFromR(const Eigen::MatrixXd& R, const Eigen::VectorXd& scale, double rss, double tss,
                     size_t n, const std::vector<ParameterSpec>& specs,
                     const std::vector<double>& values, const LeastSquaresOptions& options,
                     FitResult* result) {
  const size_t k_all = specs.size();
  std::vector<size_t> free;
  for (size_t j = 0; j < k_all; ++j) {
    if (!specs[j].fixed) free.push_back(j);
  }
  const size_t k = free.size();
  FitStatistics& s = result->stats;
  s.n = n;
  s.k = k;
  s.rss = rss;
  const double dof = s.dof();
  s.s2 = dof > 0 ? s.rss / dof : std::numeric_limits<double>::quiet_NaN();
  s.rmse = std::sqrt(s.rss / static_cast<double>(n));
  s.r2 = tss > 0 ? 1.0 - s.rss / tss : std::numeric_limits<double>::quiet_NaN();
  SetInformationCriteria(static_cast<double>(k), &s);

  // Covariance s^2 (J'J)^-1 over the free parameters, by SVD of the column-scaled Jacobian.
  Eigen::MatrixXd cov =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(k_all), static_cast<Eigen::Index>(k_all));
  result->rank = 0;
  // Which parameters no undetermined direction involves: their projection on the null space.
  std::vector<double> null_weight(k, 0.0);
  if (k > 0) {
    // R'R = (J S)'(J S) over the free columns: its SVD gives the singular values and right
    // vectors of the scaled Jacobian.
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeThinV);
    const Eigen::VectorXd& sv = svd.singularValues();
    const double smax = sv.size() > 0 ? sv(0) : 0.0;
    Eigen::VectorXd inv2 = Eigen::VectorXd::Zero(sv.size());
    for (Eigen::Index i = 0; i < sv.size(); ++i) {
      if (sv(i) > options.rank_tolerance * smax) {
        inv2(i) = 1.0 / (sv(i) * sv(i));
        ++result->rank;
      } else {
        // A direction the data cannot determine: name the combination.
        const Eigen::VectorXd v = svd.matrixV().col(i);
        for (size_t c = 0; c < k; ++c)
          null_weight[c] += v(static_cast<Eigen::Index>(c)) * v(static_cast<Eigen::Index>(c));
        std::vector<std::pair<double, size_t>> parts;
        for (size_t c = 0; c < k; ++c)
          parts.push_back({std::abs(v(static_cast<Eigen::Index>(c))), c});
        std::sort(parts.rbegin(), parts.rend());
        std::string combination;
        for (const auto& [weight, c] : parts) {
          if (weight < 0.05) break;
          combination += fmt::format("{}{:+.3f}*{}", combination.empty() ? "" : " ",
                                     v(static_cast<Eigen::Index>(c)), specs[free[c]].name);
        }
        result->warnings.push_back(fmt::format(
            "rank deficient: the data do not determine the combination ({}) of the "
            "parameters (relative changes); their estimates and errors are not meaningful "
            "separately (singular value {:.2g} of {:.2g})",
            combination, sv(i), smax));
      }
    }
    result->rank_deficient = result->rank < static_cast<int>(k);
    const Eigen::MatrixXd V = svd.matrixV();
    const Eigen::MatrixXd cov_scaled = V * inv2.asDiagonal() * V.transpose();
    for (size_t a = 0; a < k; ++a) {
      for (size_t b = 0; b < k; ++b) {
        cov(static_cast<Eigen::Index>(free[a]), static_cast<Eigen::Index>(free[b])) =
            s.s2 * scale(static_cast<Eigen::Index>(a)) *
            cov_scaled(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) *
            scale(static_cast<Eigen::Index>(b));
      }
    }
  }
  if (k > 0 && result->rank < static_cast<int>(k)) {
    // The likelihood has rank identifiable directions, not k: count those.
    SetInformationCriteria(static_cast<double>(result->rank), &s);
    result->warnings.push_back(
        fmt::format("AICc and BIC count the {} identifiable directions, not the {} parameters",
                    result->rank, k));
  }
  // A parameter whose unit vector lies in the row space (null-space weight below 1e-8) is
  // estimable, and the pseudo-inverse gives its variance.
  std::vector<bool> estimable(k_all, false);
  for (size_t c = 0; c < k; ++c) estimable[free[c]] = null_weight[c] < 1e-8;
  FillParameterTable(specs, values, cov, estimable, dof, result);
  WarnIfWorseThanConstant(result);
  if (dof <= 0) {
    result->warnings.push_back(fmt::format(
        "{} observations ({} distinct) for {} free parameters: no degrees of freedom for "
        "errors",
        n, s.distinct > 0 ? s.distinct : n, k));
  } else if (s.distinct > 0 && s.distinct < n) {
    result->warnings.push_back(fmt::format(
        "{} of the {} observations repeat another with the same values ({} distinct points): "
        "the errors take them as replicate measurements; a row given twice by mistake "
        "makes them optimistic",
        n - s.distinct, n, s.distinct));
  }
}

void StatisticsFromJacobian(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                            const std::vector<double>& observed, const std::vector<double>& weights,
                            const std::vector<ParameterSpec>& specs,
                            const std::vector<double>& values, const LeastSquaresOptions& options,
                            FitResult* result) {
  const size_t n = observed.size();
  std::vector<size_t> free;
  for (size_t j = 0; j < specs.size(); ++j) {
    if (!specs[j].fixed) free.push_back(j);
  }
  const size_t k = free.size();
  double wsum = 0.0, wy = 0.0;
  for (size_t i = 0; i < n; ++i) {
    wsum += weights[i];
    wy += weights[i] * observed[i];
  }
  const double mean = wy / wsum;
  double tss = 0.0;
  for (size_t i = 0; i < n; ++i) tss += weights[i] * (observed[i] - mean) * (observed[i] - mean);
  // Relative sensitivities: columns scaled by |p_j|, so units do not matter but a parameter
  // the residuals do not respond to (a zero column) stays visible.
  Eigen::VectorXd scale(static_cast<Eigen::Index>(k));
  Eigen::MatrixXd R, Jf;
  if (k > 0) {
    Jf.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(k));
    for (size_t c = 0; c < k; ++c) {
      const double magnitude = std::abs(values[free[c]]);
      scale(static_cast<Eigen::Index>(c)) = magnitude > 0 ? magnitude : 1.0;
      Jf.col(static_cast<Eigen::Index>(c)) =
          J.col(static_cast<Eigen::Index>(free[c])) * scale(static_cast<Eigen::Index>(c));
    }
    // One QR of the tall matrix; the small R carries its singular structure.
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Jf);
    R = qr.matrixQR()
            .topRows(static_cast<Eigen::Index>(std::min(n, k)))
            .triangularView<Eigen::Upper>();
  }
  StatisticsFromR(R, scale, r.squaredNorm(), tss, n, specs, values, options, result);
  const double s = std::sqrt(result->stats.s2);
  if (k == 0 || !(s > 0.0)) return;
  // The hat matrix over the identifiable directions: R = U S V', h_i = |S^-1 V' jf_i|^2.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  Eigen::MatrixXd m = svd.matrixV();
  Eigen::Index used = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) {
    if (sv(i) > options.rank_tolerance * sv(0)) m.col(used++) = svd.matrixV().col(i) / sv(i);
  }
  // Row by row (no n x r temporary): h_i = |jf_i M|^2, M = V_r S_r^-1.
  if (used == 0) return;
  const Eigen::MatrixXd mt = m.leftCols(used).transpose();  // r x k
  std::vector<double> leverage(n);
  for (size_t i = 0; i < n; ++i) {
    leverage[i] = (mt * Jf.row(static_cast<Eigen::Index>(i)).transpose()).squaredNorm();
  }
  FillPointDiagnostics(r, std::move(leverage), s, static_cast<double>(used), &result->points);
}

void FillPointDiagnostics(const Eigen::VectorXd& r, std::vector<double> leverage, double s,
                          double k, PointDiagnostics* d) {
  const size_t n = leverage.size();
  d->leverage = std::move(leverage);
  d->studentized.resize(n);
  d->cooks_distance.resize(n);
  d->flagged.clear();
  for (size_t i = 0; i < n; ++i) {
    const double hi = std::min(d->leverage[i], 1.0 - 1e-12);
    const double t = r(static_cast<Eigen::Index>(i)) / (s * std::sqrt(1.0 - hi));
    d->studentized[i] = t;
    d->cooks_distance[i] = t * t * hi / (k * (1.0 - hi));
    if (std::abs(t) > PointDiagnostics::kThreshold) d->flagged.push_back(i);
  }
}

void StatisticsFromNormalEquations(const Eigen::MatrixXd& gram, double rss, double tss, size_t n,
                                   const std::vector<ParameterSpec>& specs,
                                   const std::vector<double>& values,
                                   const LeastSquaresOptions& options, FitResult* result) {
  std::vector<size_t> free;
  for (size_t j = 0; j < specs.size(); ++j) {
    if (!specs[j].fixed) free.push_back(j);
  }
  const size_t k = free.size();
  Eigen::VectorXd scale(static_cast<Eigen::Index>(k));
  Eigen::MatrixXd A(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k));
  for (size_t a = 0; a < k; ++a) {
    const double magnitude = std::abs(values[free[a]]);
    scale(static_cast<Eigen::Index>(a)) = magnitude > 0 ? magnitude : 1.0;
  }
  for (size_t a = 0; a < k; ++a) {
    for (size_t b = 0; b < k; ++b) {
      A(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) =
          scale(static_cast<Eigen::Index>(a)) *
          gram(static_cast<Eigen::Index>(free[a]), static_cast<Eigen::Index>(free[b])) *
          scale(static_cast<Eigen::Index>(b));
    }
  }
  // R = sqrt(Lambda) Q' from A = Q Lambda Q', so R'R = A even when A is singular.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::MatrixXd R = lambda.asDiagonal() * eig.eigenvectors().transpose();
  StatisticsFromR(R, scale, rss, tss, n, specs, values, options, result);
}

namespace {

// The k-th point of the Halton sequence in d dimensions (bases the first primes, again from
// the first past 25 dimensions), shifted modulo 1 by `shift` (a Cranley-Patterson rotation,
// drawn from the seed): quasi-random starts that cover the box evenly whatever their number.
std::vector<double> HaltonPoint(size_t k, const std::vector<double>& shift) {
  static constexpr unsigned kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29, 31, 37, 41,
                                         43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89, 97};
  std::vector<double> u(shift.size());
  for (size_t d = 0; d < shift.size(); ++d) {
    const unsigned base = kPrimes[d % std::size(kPrimes)];
    double value = 0.0, digit = 1.0 / base;
    for (size_t i = k + 1; i > 0; i /= base, digit /= base) {
      value += static_cast<double>(i % base) * digit;
    }
    u[d] = std::fmod(value + shift[d], 1.0);
  }
  return u;
}

// The cost of the global search at the free parameters z (the others at `point`), its
// evaluations counted for the progress callback.
struct GlobalCost {
  const RowModel* model;
  std::vector<double> point;
  const std::vector<size_t>* free;
  std::vector<double> f;
  const ProgressCallback* progress;
  int evaluations;
  int budget;

  static double Of(unsigned, const double* z, double*, void* data) {
    GlobalCost* c = static_cast<GlobalCost*>(data);
    if (++c->evaluations % 64 == 0 && *c->progress) {
      (*c->progress)(static_cast<double>(c->evaluations) / c->budget, "global search");
    }
    for (size_t k = 0; k < c->free->size(); ++k) c->point[(*c->free)[k]] = z[k];
    c->model->Predict(c->point.data(), 0, c->f.size(), c->f.data());
    double sum = 0.0;
    for (size_t i = 0; i < c->f.size(); ++i) {
      const double r = c->model->observed(i) - c->f[i];
      sum += c->model->weight(i) * r * r;
    }
    return std::isfinite(sum) ? sum : std::numeric_limits<double>::max();
  }
};

// --multistart N: N local searches (BOBYQA, kEvaluationsPerStart evaluations at most each)
// within the bounds of the free parameters, the first from the given start, the others from
// quasi-random points; the best point found is the start of the local solve (x). A cost
// linear in N (NLopt's MLSL, used before, compares every sample with every other: ~N^3).
// Returns the note for the solver summary.
std::string GlobalSearch(const RowModel& model, const std::vector<ParameterSpec>& specs,
                         const LeastSquaresOptions& options, std::vector<double>* point) {
  std::vector<double>& x = *point;
  std::vector<size_t> free;
  for (size_t j = 0; j < specs.size(); ++j) {
    if (specs[j].fixed) continue;
    if (!std::isfinite(specs[j].lower) || !std::isfinite(specs[j].upper)) {
      throw InputError(
          fmt::format("--multistart searches within the bounds: give {} finite "
                      "bounds (--bound {}=LOW:HIGH)",
                      specs[j].name, specs[j].name));
    }
    free.push_back(j);
  }
  if (free.empty()) return "";
  const int per_start = LeastSquaresOptions::kEvaluationsPerStart;
  GlobalCost cost{&model, x, &free, std::vector<double>(model.rows()), &options.progress, 0,
                  per_start * options.multistart};
  nlopt::opt local(nlopt::LN_BOBYQA, static_cast<unsigned>(free.size()));
  std::vector<double> lo, hi, best_z;
  for (size_t j : free) {
    lo.push_back(specs[j].lower);
    hi.push_back(specs[j].upper);
    best_z.push_back(std::clamp(specs[j].start, specs[j].lower, specs[j].upper));
  }
  local.set_lower_bounds(lo);
  local.set_upper_bounds(hi);
  local.set_min_objective(GlobalCost::Of, &cost);
  local.set_xtol_rel(1e-8);
  local.set_maxeval(per_start);
  std::mt19937_64 random(options.seed);
  std::vector<double> shift(free.size());
  for (double& s : shift) s = static_cast<double>(random() >> 11) * 0x1.0p-53;
  double best = std::numeric_limits<double>::infinity();
  for (int start = 0; start < options.multistart; ++start) {
    std::vector<double> z = best_z;
    if (start > 0) {
      const std::vector<double> u = HaltonPoint(static_cast<size_t>(start - 1), shift);
      for (size_t k = 0; k < free.size(); ++k) z[k] = lo[k] + u[k] * (hi[k] - lo[k]);
    }
    double value = std::numeric_limits<double>::infinity();
    try {
      local.optimize(z, value);
    } catch (const std::exception&) {
      // NLopt signals a reached budget or a roundoff stop by throwing in some versions; z
      // holds the best point of this search either way.
      value = GlobalCost::Of(0, z.data(), nullptr, &cost);
    }
    if (value < best) {
      best = value;
      best_z = z;
    }
  }
  for (size_t k = 0; k < free.size(); ++k) x[free[k]] = best_z[k];
  return fmt::format(" (global search: {} BOBYQA searches, {} evaluations, seed {})",
                     options.multistart, cost.evaluations, options.seed);
}

// The damped restart is for a solve that did not converge or ran into a flat region (an
// exponential rate run off to infinity: determined at the start, undetermined at the end).
// Parameters the Jacobian leaves undetermined already where the solve started are the
// form's own deficiency on these data (an over-parameterised eta_i whose terms the data
// cannot separate): when the end has the start's rank and leaves no other parameter
// undetermined, a restart is skipped (it would solve the same flat problem again).
bool NeedsRestart(const RowModel& model, const std::vector<ParameterSpec>& specs,
                  const LeastSquaresOptions& options, const std::vector<double>& first_start,
                  const FitResult& result) {
  const int k_free = static_cast<int>(
      std::count_if(specs.begin(), specs.end(), [](const ParameterSpec& p) { return !p.fixed; }));
  if (!result.converged()) return true;
  if (result.rank >= k_free) return false;
  FitResult at_start;
  FillStatistics(model, specs, first_start, options, &at_start);
  if (result.rank < at_start.rank) return true;
  for (size_t j = 0; j < specs.size(); ++j) {
    if (specs[j].fixed) continue;
    if (!std::isfinite(result.params[j].std_error) && std::isfinite(at_start.params[j].std_error)) {
      return true;
    }
  }
  return false;
}

// --profile: profile-likelihood 95 % intervals, each parameter held and the others refitted
// from the best point, the edge where the RSS rises to RSS (1 + F(0.95; 1, n-k) / (n-k)).
void ProfileIntervals(const RowModel& model, const std::vector<ParameterSpec>& specs,
                      const LeastSquaresOptions& options, const std::vector<double>& best_x,
                      FitResult* out) {
  FitResult& result = *out;
  const int k_free = static_cast<int>(
      std::count_if(specs.begin(), specs.end(), [](const ParameterSpec& p) { return !p.fixed; }));
  if (options.loss != "none") {
    result.warnings.push_back("profile intervals are computed for plain least squares only");
  } else if (result.rank == k_free && result.stats.dof() > 0) {
    const double dof = result.stats.dof();
    const boost::math::fisher_f_distribution<double> F(1.0, dof);
    const double threshold = result.stats.rss * (1.0 + boost::math::quantile(F, 0.95) / dof);
    LeastSquaresOptions inner = options;
    inner.multistart = 0;
    for (size_t j = 0; j < specs.size(); ++j) {
      ParameterEstimate& e = result.params[j];
      if (e.fixed || !std::isfinite(e.std_error) || e.std_error <= 0) continue;
      std::vector<ParameterSpec> held = specs;
      held[j].fixed = true;
      auto profile_rss = [&](double v) {
        std::vector<double> point = best_x;
        point[j] = v;
        held[j].start = v;
        const ceres::Solver::Summary s =
            SolveOnce(model, held, inner, &point, options.initial_trust_region_radius);
        return 2.0 * s.final_cost;
      };
      for (int side : {-1, 1}) {
        const double bound = side < 0 ? specs[j].lower : specs[j].upper;
        double inside = e.value;
        double outside = std::numeric_limits<double>::quiet_NaN();
        for (double m = 1.0; m <= 64.0; m *= 2.0) {
          double v = e.value + side * m * e.std_error;
          if (std::isfinite(bound) && side * (v - bound) > 0) v = bound;
          if (profile_rss(v) > threshold) {
            outside = v;
            break;
          }
          inside = v;
          if (std::isfinite(bound) && v == bound) break;
        }
        double edge = inside;
        if (std::isfinite(outside)) {
          for (int it = 0; it < 30; ++it) {
            const double mid = 0.5 * (inside + outside);
            (profile_rss(mid) > threshold ? outside : inside) = mid;
          }
          edge = 0.5 * (inside + outside);
        }
        (side < 0 ? e.profile_low : e.profile_high) = edge;
      }
    }
  } else {
    result.warnings.push_back(
        "no profile intervals: the fit is rank deficient or has no "
        "degrees of freedom");
  }
}

}  // namespace

size_t DistinctRows(const RowModel& model, const std::vector<double>& params) {
  const size_t n = model.rows();
  constexpr size_t kPoints = 3;  // params, and two points near them
  std::vector<std::vector<double>> f(kPoints, std::vector<double>(n));
  for (size_t p = 0; p < kPoints; ++p) {
    std::vector<double> q = params;
    for (size_t j = 0; j < q.size() && p > 0; ++j) {
      const double nudge = 1e-3 * static_cast<double>(1 + (3 * j + 5 * p) % 7);
      q[j] += nudge * (q[j] != 0.0 ? q[j] : 1.0);
    }
    model.Predict(q.data(), 0, n, f[p].data());
  }
  // Bit patterns (+0 and -0 as one), so that NaN predictions compare too.
  const auto bits = [](double v) {
    std::uint64_t b = 0;
    if (v != 0.0) std::memcpy(&b, &v, sizeof b);
    return b;
  };
  std::vector<std::array<std::uint64_t, 2 + kPoints>> keys(n);
  for (size_t i = 0; i < n; ++i) {
    keys[i] = {bits(model.observed(i)), bits(model.weight(i)), bits(f[0][i]), bits(f[1][i]),
               bits(f[2][i])};
  }
  std::sort(keys.begin(), keys.end());
  return static_cast<size_t>(std::unique(keys.begin(), keys.end()) - keys.begin());
}

size_t FirstNonFiniteRow(const RowModel& model, const std::vector<double>& params) {
  const size_t n = model.rows();
  std::vector<double> f(n);
  model.Predict(params.data(), 0, n, f.data());
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(f[i])) return i;
  }
  return n;
}

FitResult FitLeastSquares(const RowModel& model, const std::vector<ParameterSpec>& specs,
                          const LeastSquaresOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (specs.size() != model.num_params()) {
    throw std::invalid_argument("FitLeastSquares: parameter count mismatch");
  }
  const size_t free = static_cast<size_t>(
      std::count_if(specs.begin(), specs.end(), [](const ParameterSpec& p) { return !p.fixed; }));
  std::vector<double> x;
  for (const ParameterSpec& p : specs) x.push_back(p.start);
  if (const size_t distinct = model.rows() <= free ? model.rows() : DistinctRows(model, x);
      distinct <= free) {
    return NotFitted(fmt::format(
        "{} observations{} for {} free parameters: a fit needs more distinct points than free "
        "parameters (for its residual variance, and so its intervals); add data, or fix "
        "parameters",
        model.rows(),
        distinct < model.rows()
            ? fmt::format(", {} distinct (the others repeat one with the same values),",
                          distinct)
            : "",
        free));
  }
  if (const size_t bad = FirstNonFiniteRow(model, x); bad < model.rows()) {
    return NotFitted(fmt::format(
        "the model is not finite at its start values on observation {} of {}: check the "
        "expression, the start values and the range of the data",
        bad + 1, model.rows()));
  }
  const std::string global_note =
      options.multistart > 0 ? GlobalSearch(model, specs, options, &x) : std::string();
  auto solve = [&](std::vector<double>* point, double radius) {
    return SolveOnce(model, specs, options, point, radius);
  };

  const std::vector<double> first_start = x;  // the literature's, or the global search's
  ceres::Solver::Summary summary = solve(&x, options.initial_trust_region_radius);
  auto finish = [&](const std::vector<double>& values, const ceres::Solver::Summary& sum) {
    FitResult r;
    r.termination = sum.termination_type == ceres::CONVERGENCE      ? FitTermination::kConverged
                    : sum.termination_type == ceres::NO_CONVERGENCE ? FitTermination::kIterationLimit
                                                                    : FitTermination::kFailed;
    r.solver_summary = sum.BriefReport();
    r.iterations = static_cast<int>(sum.iterations.size());
    if (!r.converged()) {
      r.message = sum.message;
      r.warnings.push_back("the solver did not converge: " + sum.message);
    }
    FillStatistics(model, specs, values, options, &r);
    return r;
  };
  if (options.loss == "none") PolishExtended(model, specs, &x);
  FitResult result = finish(x, summary);
  result.solver_summary += global_note;
  std::vector<double> best_x = x;
  std::vector<double> start;
  for (const ParameterSpec& p : specs) start.push_back(p.start);
  const bool restart = NeedsRestart(model, specs, options, first_start, result);
  if (options.conservative_trust_region_radius > 0 && restart) {
    std::vector<double> retry = start;
    const ceres::Solver::Summary second = solve(&retry, options.conservative_trust_region_radius);
    if (second.final_cost < summary.final_cost) {
      if (options.loss == "none") PolishExtended(model, specs, &retry);
      result = finish(retry, second);
      best_x = retry;
      result.solver_summary += " (after a restart with a damped initial trust region)";
    }
  }
  if (options.profile) ProfileIntervals(model, specs, options, best_x, &result);
  return result;
}

}  // namespace mvemcal
