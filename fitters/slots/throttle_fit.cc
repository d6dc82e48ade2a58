#include "fitters/slots/throttle_fit.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <array>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <functional>
#include <thread>

#include "fitters/slots/pressure_cut.h"
#include "fitters/slots/throttle_internal.h"
#include "model/common/demand.h"
#include "model/common/error.h"
#include "model/forms/form_parts.h"
#include "model/forms/pressure_ratio.h"
#include "model/forms/registry.h"

namespace mvemcal {

using throttle_internal::BuildStreamedRows;
using throttle_internal::FitStreamed;
using throttle_internal::PredictStreamed;
using throttle_internal::ScaleInG;
using throttle_internal::Streamed;
using throttle_internal::StreamedRows;
using throttle_internal::ThrottleFlowProblem;
using throttle_internal::UsedPoints;

namespace {

// m = scale * g(phi; theta_g) * f(pr; theta_f) * ambient, where `scale` is M_thr (or 1 in the
// a-parameterisation of a linear g, whose coefficients then carry M_thr), optionally divided
// by g(open).
class ThrottleModel : public RowModel {
 public:
  ThrottleModel(const ThrottlePoints& points, const Constants& c, const FormInfo& g,
                const FormInfo& f, bool has_scale, bool divide_by_open)
      : points_(points), c_(c), g_(g), f_(f), has_scale_(has_scale), divide_(divide_by_open) {}

  size_t rows() const override { return points_.size(); }
  size_t num_params() const override {
    return (has_scale_ ? 1 : 0) + g_.params.size() + f_.params.size();
  }
  double observed(size_t i) const override { return points_.flow[i]; }
  double weight(size_t i) const override {
    return points_.weight.empty() ? 1.0 : points_.weight[i];
  }
  void Predict(const double* p, size_t b, size_t e, double* out) const override {
    Run(p, b, e, out, g_.evaluate, f_.evaluate);
  }
  void Predict(const Jet8* p, size_t b, size_t e, Jet8* out) const override {
    Run(p, b, e, out, g_.evaluate_fit_jet, f_.evaluate_fit_jet);
  }

 private:
  template <typename T, typename Eval>
  void Run(const T* p, size_t b, size_t e, T* out, const Eval& eval_g, const Eval& eval_f) const {
    const T scale = has_scale_ ? p[0] : T(1.0);
    const T* pg = p + (has_scale_ ? 1 : 0);
    const T* pf = pg + g_.params.size();
    T open_value = T(1.0);
    if (divide_) {
      const T x_open = T(c_.open_angle);
      eval_g(c_, pg, &x_open, &open_value);
    }
    for (size_t i = b; i < e; ++i) {
      const T phi = T(points_.angle[i]);
      const T pr = T(points_.pressure_ratio[i]);
      T g, f;
      eval_g(c_, pg, &phi, &g);
      eval_f(c_, pf, &pr, &f);
      out[i - b] = scale * g / open_value * f * points_.ambient_factor[i];
    }
  }

  const ThrottlePoints& points_;
  Constants c_;
  const FormInfo& g_;
  const FormInfo& f_;
  bool has_scale_;
  bool divide_;
};

// m = C_d(phi; theta) A(phi) K P0/sqrt(R T0) f_isentropic(pr), K the choked flow function.
// K P0 / sqrt(R T0) at the points' reference inlet: the choked flow per unit area.
double ChokedFlowPerArea(const ThrottlePoints& points, const Constants& c) {
  const double g = c.gamma;
  const double psi_choked =
      std::sqrt(g) * std::pow(2.0 / (g + 1.0), (g + 1.0) / (2.0 * (g - 1.0)));
  return points.reference_pressure / std::sqrt(c.gas_constant * points.reference_temperature) *
         psi_choked;
}

}  // namespace

namespace throttle_internal {

// Below its upstream pressure a manifold draws air through the throttle, so a flow of zero
// or less there is a sensor dropout or a sign slip, not a measurement; under relative
// weighting one such point outweighs all the others (M_thr went from 0.085 to -7.3 kg/s).
// Why the first such point of `rows` (all the points when null) cannot be fitted; empty when
// there is none.
std::string ThrottleFlowProblem(const ThrottlePoints& points, const std::vector<size_t>* rows) {
  const size_t n = rows != nullptr ? rows->size() : points.size();
  for (size_t k = 0; k < n; ++k) {
    const size_t i = rows != nullptr ? (*rows)[k] : k;
    if (points.pressure_ratio[i] < 0.99 && !(points.flow[i] > 0.0)) {
      const std::string where = ThrottlePointWhere(points, i);
      return fmt::format(
          "{}{}air_mass_flow is {:g} g/s at Pm/P0 = {:.3f}: below its upstream pressure the "
          "manifold draws air through the throttle, so this is a sensor dropout or a sign slip; "
          "leave the point out{}",
          where, where.empty() ? "" : ": ", points.flow[i] * 1e3, points.pressure_ratio[i],
          where.empty() ? "" : " with --exclude " + where);
    }
  }
  return {};
}

}  // namespace throttle_internal

namespace {

class PhysicalThrottleModel : public RowModel {
 public:
  PhysicalThrottleModel(const ThrottlePoints& points, const Constants& c, const FormInfo& cd,
                        const FormInfo& area)
      : points_(points), c_(c), cd_(cd) {
    const double g = c.gamma;
    const double k = ChokedFlowPerArea(points, c);
    // Everything but C_d, per point.
    for (size_t i = 0; i < points.size(); ++i) {
      double a = 0.0;
      area.evaluate(c, nullptr, &points.angle[i], &a);
      const double f = IsentropicPressureFunction(points.pressure_ratio[i], g);
      factor_.push_back(a * k * f * points.ambient_factor[i]);
    }
  }
  size_t rows() const override { return points_.size(); }
  size_t num_params() const override { return cd_.params.size(); }
  double observed(size_t i) const override { return points_.flow[i]; }
  double weight(size_t i) const override {
    return points_.weight.empty() ? 1.0 : points_.weight[i];
  }
  void Predict(const double* p, size_t b, size_t e, double* out) const override {
    for (size_t i = b; i < e; ++i) {
      double cd = 0.0;
      cd_.evaluate(c_, p, &points_.angle[i], &cd);
      out[i - b] = cd * factor_[i];
    }
  }
  void Predict(const Jet8* p, size_t b, size_t e, Jet8* out) const override {
    for (size_t i = b; i < e; ++i) {
      const Jet8 x(points_.angle[i]);
      Jet8 cd;
      cd_.evaluate_fit_jet(c_, p, &x, &cd);
      out[i - b] = cd * factor_[i];
    }
  }

 private:
  const ThrottlePoints& points_;
  Constants c_;
  const FormInfo& cd_;
  std::vector<double> factor_;
};

// Variable projection (Golub-Pereyra, with Kaufman's Jacobian) of the separable model
// m = sum_j a_j b_j(phi) f(pr; theta) ambient: for f's parameters theta the a's solve the
// weighted linear least squares exactly (k x k normal equations, column-scaled), and the
// residual of that solution is minimised over theta alone. The Jacobian is
// P_perp (dX/dtheta) a, P_perp = I - X (X'X)^-1 X', with df/dtheta from the Jet.
class ProjectedThrottleCost : public ceres::CostFunction {
 public:
  ProjectedThrottleCost(const ThrottlePoints& points, const Constants& c, const FormInfo& g,
                        const FormInfo& f)
      : points_(points), c_(c), f_(f), k_(static_cast<Eigen::Index>(g.params.size())) {
    const size_t n = points.size();
    std::vector<double> offset(n), basis(n * g.params.size());
    g.linear_basis(c, points.angle.data(), n, 1, offset.data(), basis.data());
    basis_ =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            basis.data(), static_cast<Eigen::Index>(n), k_);
    z_.resize(static_cast<Eigen::Index>(n));
    root_weight_.resize(static_cast<Eigen::Index>(n));
    for (size_t i = 0; i < n; ++i) {
      root_weight_(Eigen::Index(i)) = std::sqrt(points.weight[i]);
      z_(Eigen::Index(i)) = root_weight_(Eigen::Index(i)) * points.flow[i];
    }
    set_num_residuals(static_cast<int>(n));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(f.params.size()));
  }

  // The linear coefficients at theta (and the weighted design matrix, residuals, f's
  // derivatives on request).
  Eigen::VectorXd Solve(const double* theta, Eigen::MatrixXd* x_out, Eigen::MatrixXd* df) const {
    const Eigen::Index n = z_.size();
    const size_t kf = f_.params.size();
    Eigen::VectorXd scale(n);
    FitJet p[8];
    for (size_t j = 0; j < kf; ++j) p[j] = FitJet(theta[j], static_cast<int>(j));
    if (df != nullptr) df->resize(n, static_cast<Eigen::Index>(kf));
    for (Eigen::Index i = 0; i < n; ++i) {
      const FitJet pr(points_.pressure_ratio[static_cast<size_t>(i)]);
      FitJet fv;
      f_.evaluate_fit_jet(c_, p, &pr, &fv);
      const double w = root_weight_(i) * points_.ambient_factor[static_cast<size_t>(i)];
      scale(i) = w * fv.a;
      if (df != nullptr) {
        for (size_t k = 0; k < kf; ++k) (*df)(i, Eigen::Index(k)) = w * fv.v[Eigen::Index(k)];
      }
    }
    Eigen::MatrixXd x = scale.asDiagonal() * basis_;
    const Eigen::MatrixXd gram = x.transpose() * x;
    Eigen::VectorXd d(k_);
    for (Eigen::Index j = 0; j < k_; ++j) d(j) = gram(j, j) > 0 ? 1.0 / std::sqrt(gram(j, j)) : 1.0;
    ldlt_.compute(d.asDiagonal() * gram * d.asDiagonal());
    col_scale_ = d;
    const Eigen::VectorXd a = d.asDiagonal() * ldlt_.solve(d.asDiagonal() * (x.transpose() * z_));
    if (x_out != nullptr) *x_out = std::move(x);
    return a;
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Index n = z_.size();
    Eigen::MatrixXd x, df;
    const Eigen::VectorXd a = Solve(parameters[0], &x, jacobians ? &df : nullptr);
    Eigen::Map<Eigen::VectorXd> r(residuals, n);
    r = x * a - z_;
    if (!r.allFinite()) return false;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      const Eigen::Index kf = df.cols();
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(
          jacobians[0], n, kf);
      const Eigen::VectorXd ga = basis_ * a;  // g_a(phi_i)
      for (Eigen::Index k = 0; k < kf; ++k) {
        const Eigen::VectorXd u = ga.cwiseProduct(df.col(k));
        const Eigen::VectorXd coef =
            col_scale_.asDiagonal() * ldlt_.solve(col_scale_.asDiagonal() * (x.transpose() * u));
        jac.col(k) = u - x * coef;
      }
    }
    return true;
  }

 private:
  const ThrottlePoints& points_;
  Constants c_;
  const FormInfo& f_;
  Eigen::Index k_;
  Eigen::MatrixXd basis_;
  Eigen::VectorXd z_, root_weight_;
  mutable Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  mutable Eigen::VectorXd col_scale_;
};

// The basis of an affine form: g(theta) = g0 + sum_j theta_j b_j, from its Jacobian at 0.
void AffineBasis(const FormInfo& form, const Constants& c, double x, double* g0, double* basis) {
  std::vector<double> zero(form.params.size(), 0.0);
  std::vector<double> dp(form.params.size());
  double y = 0.0;
  form.evaluate_with_jacobian(c, zero.data(), &x, &y, dp.data(), nullptr);
  *g0 = y;
  for (size_t j = 0; j < dp.size(); ++j) basis[j] = dp[j];
}

// M_thr, the wide-open choked flow.
ParameterSpec ThrottleScaleSpec() { return {"M_thr", "kg/s", 0.1, 0.0, 5.0, false}; }

std::vector<ParameterSpec> SpecsOf(const FormInfo& form) {
  std::vector<ParameterSpec> specs;
  for (const Parameter& p : form.params) {
    specs.push_back({p.name, p.unit, p.value, p.lower, p.upper, false});
  }
  return specs;
}

// Path 1, the physical form: C_d's parameters by least squares, A(phi) and Psi fixed.
FitResult FitPhysicalThrottle(const UsedPoints& used, const Constants& c,
                              const ThrottleFitOptions& options) {
  const FormInfo& cd = RequireForm(options.cd_form, Slot::kDischarge);
  const FormInfo& area = RequireForm(options.area_form, Slot::kThrottleArea);
  const ThrottlePoints points = used.Copy();
  if (points.size() <= cd.params.size() + 1) {
    return NotFitted(fmt::format("the throttle fit of {} x {} needs more than {} points, got {}",
                                 cd.id, area.id, cd.params.size() + 1, points.size()));
  }
  std::vector<ParameterSpec> specs = SpecsOf(cd);
  if (options.start.size() == specs.size()) {
    for (size_t j = 0; j < specs.size(); ++j) specs[j].start = options.start[j];
  }
  PhysicalThrottleModel model(points, c, cd, area);
  FitResult result = FitLeastSquares(model, specs, options.least_squares);
  if (used.dropped() > 0) {
    result.warnings.push_back(fmt::format("left out {} of {} points with Pm/P0 > {:g}",
                                          used.dropped(), used.all().size(), used.cut()));
  }
  result.slot = "throttle";
  result.form_id = FormParts::Throttle(cd.id, area.id).id();
  result.inputs = used.all().inputs;
  return result;
}

// Variable projection for f's parameters alone; on convergence the starts of `a_specs`
// (the a's, then f's) become its optimum.
bool ProjectedStart(const ThrottlePoints& points, const Constants& c, const FormInfo& g,
                    const FormInfo& f, const LeastSquaresOptions& ls,
                    std::vector<ParameterSpec>* a_specs) {
  const size_t kg = g.params.size();
  const size_t kf = f.params.size();
  std::vector<double> theta;
  for (size_t j = 0; j < kf; ++j) theta.push_back((*a_specs)[kg + j].start);
  auto* cost = new ProjectedThrottleCost(points, c, g, f);
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, theta.data());
  for (size_t j = 0; j < kf; ++j) {
    const ParameterSpec& sp = (*a_specs)[kg + j];
    if (std::isfinite(sp.lower)) problem.SetParameterLowerBound(theta.data(), int(j), sp.lower);
    if (std::isfinite(sp.upper)) problem.SetParameterUpperBound(theta.data(), int(j), sp.upper);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  // A smooth projection converges in a few iterations; one that does not (a kink in f) is
  // left to the joint fit rather than ground against the iteration limit.
  so.max_num_iterations = std::min(ls.max_iterations, 50);
  so.function_tolerance = ls.function_tolerance;
  so.gradient_tolerance = ls.gradient_tolerance;
  so.parameter_tolerance = ls.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  const Eigen::VectorXd a0 = cost->Solve(theta.data(), nullptr, nullptr);
  if (summary.termination_type != ceres::CONVERGENCE || !a0.allFinite()) return false;
  for (size_t j = 0; j < kg; ++j) (*a_specs)[j].start = a0(Eigen::Index(j));
  for (size_t j = 0; j < kf; ++j) (*a_specs)[kg + j].start = theta[j];
  return true;
}

// Paths 3 and 4, a linear g with f's parameters free (or any loss, multistart or start):
// the joint least squares of the a's and f's, started from the variable projection's
// optimum where that applies (path 3), else from the literature (path 4).
FitResult FitJointScaled(const ThrottlePoints& points, const Constants& c, const FormInfo& g,
                         const FormInfo& f, std::vector<ParameterSpec> a_specs,
                         const ThrottleFitOptions& options) {
  const size_t kf = f.params.size();
  ThrottleModel model(points, c, g, f, /*has_scale=*/false, /*divide=*/false);
  const std::vector<ParameterSpec> default_specs = a_specs;
  const bool projected = options.fast_path && kf > 0 && kf <= 8 &&
                         options.least_squares.loss == "none" &&
                         options.least_squares.multistart == 0 && options.start.empty() &&
                         ProjectedStart(points, c, g, f, options.least_squares, &a_specs);
  LeastSquaresOptions polish = options.least_squares;
  // From the projected optimum the joint problem needs a step or two; one that needs more is
  // crawling along a kink, and the fallback below is cheaper.
  if (projected) polish.max_iterations = std::min(polish.max_iterations, 25);
  FitResult fit = FitLeastSquares(model, a_specs, polish);
  if (!projected || fit.converged() || !fit.fitted()) return fit;
  // A kink in f (Hendricks' switch at p_c) can hold the projection where the joint problem
  // crawls: first the joint fit on from where the polish stopped, with the full budget; then,
  // if that does not converge either, the joint fit from the literature start. The lower
  // cost wins, a converged fit only on a tie: a fallback that "converged" somewhere worse (on
  // the bundled sweep g.cos3 x f.hendricks from the literature start: RSS 1.0 against 0.047)
  // is not a fit to keep.
  auto keep_better = [&](FitResult candidate) {
    if (!candidate.fitted()) return;  // its RSS of 0 is no fit's
    const bool lower = candidate.stats.rss < fit.stats.rss * (1.0 - 1e-9);
    const bool tie = !lower && candidate.stats.rss <= fit.stats.rss * (1.0 + 1e-9);
    if (lower || (tie && candidate.converged())) fit = std::move(candidate);
  };
  std::vector<ParameterSpec> from_polish = a_specs;
  for (size_t j = 0; j < from_polish.size(); ++j) from_polish[j].start = fit.params[j].value;
  // A budget of 100: a smooth optimum nearby is reached in a few dozen iterations; a kink is
  // crept along for ever (1000 more iterations lowered g.cos3 x f.hendricks's cost by 0.3 %),
  // and the literature start below is the other chance.
  LeastSquaresOptions onward = options.least_squares;
  onward.max_iterations = std::min(onward.max_iterations, 100);
  keep_better(FitLeastSquares(model, from_polish, onward));
  if (!fit.converged()) keep_better(FitLeastSquares(model, default_specs, options.least_squares));
  return fit;
}

// The fit of a = M_thr * theta (then f's) reported as M_thr = b_open . a, theta = a / M_thr
// (then f's), with the covariance by the delta method.
void ReportNormalised(FitResult a_fit, const std::vector<double>& a,
                      const std::vector<double>& basis_open,
                      const std::vector<ParameterSpec>& out_specs, size_t n, FitResult* result) {
  const size_t kg = basis_open.size();
  const size_t k_all = a.size();
  MVEMCAL_DEMAND(out_specs.size() == 1 + k_all && a_fit.params.size() == k_all && kg <= k_all);
  const auto I = [](size_t i) { return static_cast<Eigen::Index>(i); };
  double M = 0.0;
  for (size_t j = 0; j < kg; ++j) M += basis_open[j] * a[j];
  Eigen::MatrixXd cov_a = Eigen::MatrixXd::Zero(I(k_all), I(k_all));
  for (size_t p = 0; p < k_all; ++p) {
    for (size_t q = 0; q < k_all; ++q) {
      cov_a(I(p), I(q)) =
          a_fit.correlation(I(p), I(q)) * a_fit.params[p].std_error * a_fit.params[q].std_error;
    }
  }
  // G: d(M, theta, theta_f)/d(a, theta_f).
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(I(1 + k_all), I(k_all));
  for (size_t j = 0; j < kg; ++j) G(0, I(j)) = basis_open[j];
  for (size_t j = 0; j < kg; ++j) {
    for (size_t l = 0; l < kg; ++l) {
      G(I(1 + j), I(l)) = (j == l ? 1.0 / M : 0.0) - a[j] * basis_open[l] / (M * M);
    }
  }
  for (size_t j = kg; j < k_all; ++j) G(I(1 + j), I(j)) = 1.0;
  const Eigen::MatrixXd cov = G * cov_a * G.transpose();
  const bool full_rank = a_fit.rank == static_cast<int>(k_all);
  *result = std::move(a_fit);  // its residuals and point diagnostics (n of each) moved, not copied
  result->params.clear();
  std::vector<double> values = {M};
  for (size_t j = 0; j < kg; ++j) values.push_back(a[j] / M);
  for (size_t j = kg; j < k_all; ++j) values.push_back(a[j]);
  const double dof = static_cast<double>(n) - static_cast<double>(k_all);
  FillParameterTable(out_specs, values, cov, full_rank, dof, result);  // keeps the warnings
  for (size_t p = 1; p <= k_all; ++p) {
    ParameterEstimate& e = result->params[p];
    if (std::isfinite(e.std_error) && e.std_error <= 1e-9 * std::max(1.0, std::abs(e.value))) {
      // Determined by the normalisation g(open) = 1 alone (e.g. phi14 = 1 when cos(open) = 0).
      e.fixed = true;
      e.std_error = 0.0;
      e.ci_low = e.ci_high = e.value;
      e.t_statistic = std::numeric_limits<double>::quiet_NaN();
      e.p_value = std::numeric_limits<double>::quiet_NaN();
    }
  }
}

}  // namespace

namespace throttle_internal {

// Whether the normalised fit takes the streamed path (path 2): a linear g of at most 4
// coefficients, an f without parameters, no robust loss.
bool Streamed(const FormInfo& g, const FormInfo& f, const ThrottleFitOptions& options) {
  return options.fast_path && f.params.empty() && g.params.size() <= NormalSums::kMaxColumns &&
         options.least_squares.loss == "none";
}

}  // namespace throttle_internal

namespace {

// A linear g that carries the scale of M_thr (the polynomials), fitted normalised: the a's
// (with f's parameters) by path 2, 3 or 4, reported as M_thr and g(open) = 1.
// `rows`: the streamed path's rows, built here when empty and kept for the next pass.
FitResult FitNormalisedThrottle(const UsedPoints& used, const Constants& c, const FormInfo& g,
                                const FormInfo& f, const std::vector<double>& basis_open,
                                const ThrottleFitOptions& options, StreamedRows* rows) {
  const size_t kg = g.params.size();
  const size_t kf = f.params.size();
  const std::vector<ParameterSpec> g_specs = SpecsOf(g), f_specs = SpecsOf(f);
  std::vector<ParameterSpec> a_specs;
  for (size_t j = 0; j < kg; ++j) {
    ParameterSpec s = g_specs[j];
    s.name = "a_" + s.name;
    s.start = 0.1 * g_specs[j].start;
    s.lower = -std::numeric_limits<double>::infinity();
    s.upper = std::numeric_limits<double>::infinity();
    a_specs.push_back(s);
  }
  for (const ParameterSpec& s : f_specs) a_specs.push_back(s);
  if (options.start.size() == 1 + kg + kf) {
    for (size_t j = 0; j < kg; ++j) a_specs[j].start = options.start[0] * options.start[1 + j];
    for (size_t j = 0; j < kf; ++j) a_specs[kg + j].start = options.start[1 + kg + j];
  }
  std::vector<double> a(a_specs.size());
  FitResult a_fit;
  if (Streamed(g, f, options)) {
    if (rows->empty()) *rows = BuildStreamedRows(used, c, g, f);
    a_fit = FitStreamed(used, *rows, a_specs, options.least_squares, options.point_diagnostics,
                        &a);
  } else {
    a_fit = FitJointScaled(used.Copy(), c, g, f, a_specs, options);
    if (!a_fit.fitted()) return a_fit;  // not finite at its start: the caller names it
    for (size_t j = 0; j < a.size(); ++j) a[j] = a_fit.params[j].value;
  }
  std::vector<ParameterSpec> out_specs = {ThrottleScaleSpec()};
  for (ParameterSpec s : g_specs) {
    // Derived from the unbounded a's: the literature bounds of theta do not apply.
    s.lower = -std::numeric_limits<double>::infinity();
    s.upper = std::numeric_limits<double>::infinity();
    out_specs.push_back(s);
  }
  for (const ParameterSpec& s : f_specs) out_specs.push_back(s);
  FitResult result;
  ReportNormalised(std::move(a_fit), a, basis_open, out_specs, used.size(), &result);
  result.warnings.push_back(fmt::format(
      "g normalised: {} is fitted as M_thr * g with g(open) = 1 (the coefficients of g sum "
      "to 1 at {:g} deg), so M_thr is the wide-open choked flow",
      g.id, c.open_angle * 180.0 / 3.14159265358979323846));
  double widest = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < used.all().size(); ++i) {
    if (used.used(i)) widest = std::max(widest, used.all().angle[i]);
  }
  const double travel = c.open_angle - c.closed_angle;
  if (widest < c.open_angle - 0.1 * travel) {
    // The normalisation point is not identified by the data: M_thr and every coefficient
    // of g carry g's extrapolation from the widest point to the open angle.
    result.warnings.push_back(fmt::format(
        "g is normalised at {:g} deg, beyond the data (the widest fitted point is at {:.3g} "
        "deg): M_thr is g's extrapolation to there and correlates with all of g; give the "
        "throttle's real full opening in engine.json, or read M_thr * g only over the data",
        c.open_angle * 180.0 / 3.14159265358979323846, widest * 180.0 / 3.14159265358979323846));
  }
  return result;
}

// Path 5, any g and f: M_thr, g's and f's by least squares, M_thr started from the largest
// flow (wide open, choked) over g there. A g that carries its own scale leaves M_thr
// unbounded, so the rank deficiency shows.
FitResult FitScaledThrottle(const UsedPoints& used, const Constants& c, const FormInfo& g,
                            const FormInfo& f, bool scale_in_g, const ThrottleFitOptions& options) {
  std::vector<ParameterSpec> specs = {ThrottleScaleSpec()};
  for (const ParameterSpec& s : SpecsOf(g)) specs.push_back(s);
  for (const ParameterSpec& s : SpecsOf(f)) specs.push_back(s);
  const ThrottlePoints points = used.Copy();
  double max_flow = 0.0;
  for (double m : points.flow) max_flow = std::max(max_flow, m);
  double g_open = 1.0;
  const double g_lit = g.Evaluate1(c, g.DefaultParams(), {c.open_angle});
  if (std::abs(g_lit) > 1e-12) g_open = g_lit;
  specs[0].start = std::max(1e-6, max_flow / g_open);
  specs[0].upper = std::max(specs[0].upper, 10.0 * specs[0].start);
  if (scale_in_g) {
    specs[0].lower = -std::numeric_limits<double>::infinity();
    specs[0].upper = std::numeric_limits<double>::infinity();
  }
  if (options.start.size() == specs.size()) {
    for (size_t j = 0; j < specs.size(); ++j) {
      specs[j].start = std::min(std::max(options.start[j], specs[j].lower), specs[j].upper);
    }
  }
  ThrottleModel model(points, c, g, f, /*has_scale=*/true, /*divide=*/false);
  return FitLeastSquares(model, specs, options.least_squares);
}

// Where each fitted row comes from: "FILE:LINE" of its row or window, empty where unknown.
std::vector<std::string> WhereOfUsed(const UsedPoints& used) {
  const ThrottlePoints& all = used.all();
  std::vector<std::string> where;
  if (all.line.empty()) return where;  // points made in code
  for (size_t i = 0; i < all.size(); ++i) {
    if (!used.used(i)) continue;
    where.push_back(all.line.empty() ? std::string() : ThrottlePointWhere(all, i));
  }
  return where;
}

// The fitted rows' locations and the warning naming the flagged ones.
void NamePoints(const UsedPoints& used, FitResult* result) {
  if (!result->points.empty()) result->points.where = WhereOfUsed(used);
  if (const std::string flagged = FlaggedPointsWarning(result->points); !flagged.empty()) {
    result->warnings.push_back(flagged);
  }
}

}  // namespace

namespace throttle_internal {

// Whether a linear g has no fixed part (the polynomials), so its coefficients carry the
// scale of M_thr; its basis at the open angle in `basis_open`.
bool ScaleInG(const FormInfo& g, const Constants& c, std::vector<double>* basis_open) {
  const size_t kg = g.params.size();
  basis_open->assign(kg, 0.0);
  if (!g.linear_in_params || kg == 0) return false;
  double g0_open = 0.0;
  AffineBasis(g, c, c.open_angle, &g0_open, basis_open->data());
  if (g0_open != 0.0) return false;
  const std::vector<double> zero(kg, 0.0);
  for (double deg : {10.0, 45.0, 80.0}) {
    const double x = deg * 3.14159265358979323846 / 180.0;
    if (std::abs(g.Evaluate1(c, zero, {x})) > 0) return false;  // has a fixed part
  }
  return true;
}

}  // namespace throttle_internal

namespace {

// `rows`: shared by the passes at one cut (FitNormalisedThrottle).
FitResult FitThrottleAtCut(const ThrottlePoints& all_points, const Constants& c,
                           const ThrottleFitOptions& options, StreamedRows* rows,
                           const std::vector<double>* weight_flow = nullptr) {
  const UsedPoints used(all_points, options, weight_flow);
  if (options.physical) {
    if (!(c.throttle_bore > 0.0)) {
      throw InputError(fmt::format(
          "the physical throttle form {}*{} needs the throttle's bore and pin diameter: give "
          "engine.json's throttle section, or fit a G*F form over the position",
          options.cd_form, options.area_form));
    }
    FitResult result = FitPhysicalThrottle(used, c, options);
    result.stats.relative = options.relative_errors;  // its weights are UsedPoints'
    NamePoints(used, &result);
    return result;
  }
  const FormInfo& g =
      options.g_custom ? *options.g_custom : RequireForm(options.g_form, Slot::kThrottleAngle);
  const FormInfo& f =
      options.f_custom ? *options.f_custom : RequireForm(options.f_form, Slot::kPressure);
  const size_t n = used.size();
  const size_t k = 1 + g.params.size() + f.params.size();
  if (n < k + 1) {
    return NotFitted(fmt::format("the throttle fit of {} x {} needs more than {} points, got {}",
                                 g.id, f.id, k, n));
  }
  std::vector<double> basis_open;
  const bool scale_in_g = ScaleInG(g, c, &basis_open);
  FitResult result = scale_in_g && options.normalise
                         ? FitNormalisedThrottle(used, c, g, f, basis_open, options, rows)
                         : FitScaledThrottle(used, c, g, f, scale_in_g, options);
  if (used.dropped() > 0) {
    result.warnings.push_back(fmt::format(
        "left out {} of {} points with Pm/P0 > {:g}: there the flow is set by the engine and "
        "the pressure function is too steep for the throttle to be identified",
        used.dropped(), all_points.size(), used.cut()));
  }
  if (options.relative_errors) {
    result.stats.relative = true;
    result.warnings.push_back(
        weight_flow != nullptr
            ? "weighted by 1/flow^2 of the fit's own flow (relative flow errors; a refit "
              "weighted by the first fit's); RSS and RMSE are of relative residuals"
            : "weighted by 1/flow^2 (relative flow errors); RSS and RMSE are of relative "
              "residuals");
  }
  NamePoints(used, &result);
  result.slot = "throttle";
  result.form_id = FormParts::Throttle(g.id, f.id).id();
  result.inputs = all_points.inputs;
  return result;
}

}  // namespace

ThrottleFitOptions ThrottleFitOptionsOf(const std::string& form, const std::string& what) {
  ThrottleFitOptions options;
  const FormParts parts = FormParts::Parse(form);
  if (parts.ids.size() != 2 || (parts.kind != FormParts::Kind::kThrottleProduct &&
                                parts.kind != FormParts::Kind::kThrottlePhysical)) {
    throw InputError(fmt::format("{}: '{}' must be G*F, e.g. g.cos3*f.crossley_cook", what, form));
  }
  options.g_form = parts.ids[0];
  options.f_form = parts.ids[1];
  if (parts.kind == FormParts::Kind::kThrottlePhysical) {
    options.physical = true;
    options.cd_form = options.g_form;
    options.area_form = options.f_form;
  }
  return options;
}

FitResult FitThrottle(const ThrottlePoints& all_points, const Constants& c,
                      const ThrottleFitOptions& given) {
  if (std::string why = ThrottleFlowProblem(all_points, nullptr); !why.empty()) {
    return NotFitted(std::move(why));
  }
  ThrottleFitOptions options = given;
  std::string cut_note;
  if (!options.max_pressure_ratio) {
    const PressureRatioCut cut = ChoosePressureRatioCut(all_points, c, options);
    options.max_pressure_ratio = cut.chosen;
    cut_note = cut.Describe();
  }
  StreamedRows rows;  // the streamed path's, shared by the fit and the refit
  const bool reweighted = options.relative_errors && options.model_weights;
  // The per-point diagnostics are the refit's: the first pass goes without them.
  ThrottleFitOptions first = options;
  first.point_diagnostics = options.point_diagnostics && !reweighted;
  FitResult result = FitThrottleAtCut(all_points, c, first, &rows);
  bool refitted = false;
  if (reweighted && result.converged()) {
    // Reweighted once: the refit weighs by 1 / (the first fit's flow)^2, held fixed, and
    // starts from the first fit. That replaces the measurement's noise in the weights by the
    // fit's far smaller error, which removes the bias (0.4 % -> 0.004 % in the test); further
    // passes, towards the quasi-likelihood solution, change the flow by less than 1e-4.
    std::vector<double> values;
    for (const ParameterEstimate& p : result.params) values.push_back(p.value);
    const std::vector<double> predicted = rows.empty()
                                              ? PredictThrottle(all_points, c, options, values)
                                              : PredictStreamed(all_points, rows, values);
    ThrottleFitOptions warm = options;
    warm.start = values;
    FitResult refit = FitThrottleAtCut(all_points, c, warm, &rows, &predicted);
    if (refit.converged()) {
      result = std::move(refit);
      refitted = true;
    }
  }
  // Without the refit the first pass is the fit: with its diagnostics.
  if (!refitted && options.point_diagnostics != first.point_diagnostics) {
    result = FitThrottleAtCut(all_points, c, options, &rows);
  }
  if (!cut_note.empty()) result.notes.insert(result.notes.begin(), cut_note);
  return result;
}

std::vector<double> PredictThrottle(const ThrottlePoints& points, const Constants& c,
                                    const ThrottleFitOptions& options,
                                    const std::vector<double>& values) {
  std::vector<double> out(points.size());
  if (options.physical) {
    const FormInfo& cd = RequireForm(options.cd_form, Slot::kDischarge);
    const FormInfo& area = RequireForm(options.area_form, Slot::kThrottleArea);
    if (values.size() != cd.params.size()) {
      throw std::logic_error("PredictThrottle: wrong number of values for " + cd.id);
    }
    PhysicalThrottleModel model(points, c, cd, area);
    model.Predict(values.data(), 0, points.size(), out.data());
    return out;
  }
  const FormInfo& g =
      options.g_custom ? *options.g_custom : RequireForm(options.g_form, Slot::kThrottleAngle);
  const FormInfo& f =
      options.f_custom ? *options.f_custom : RequireForm(options.f_form, Slot::kPressure);
  ThrottleModel model(points, c, g, f, /*has_scale=*/true, /*divide=*/false);
  if (values.size() != model.num_params()) {
    throw std::logic_error("PredictThrottle: wrong number of values for " + g.id + "*" + f.id);
  }
  model.Predict(values.data(), 0, points.size(), out.data());
  return out;
}

ThrottleFactors ThrottleFactorsAt(const ThrottlePoints& points, const Constants& c,
                                  const ThrottleFitOptions& options,
                                  const std::vector<double>& values) {
  ThrottleFactors out;
  out.angle.resize(points.size());
  if (options.physical) {
    const FormInfo& cd = RequireForm(options.cd_form, Slot::kDischarge);
    const FormInfo& area = RequireForm(options.area_form, Slot::kThrottleArea);
    MVEMCAL_DEMAND(values.size() == cd.params.size());
    const double k = ChokedFlowPerArea(points, c);
    for (size_t i = 0; i < points.size(); ++i) {
      double cd_value = 0.0, a = 0.0;
      cd.evaluate(c, values.data(), &points.angle[i], &cd_value);
      area.evaluate(c, nullptr, &points.angle[i], &a);
      out.angle[i] = cd_value * a * k * points.ambient_factor[i];
    }
    const double gamma = c.gamma;
    out.pressure = [gamma](const double* pr, size_t n, double* y) {
      for (size_t i = 0; i < n; ++i) y[i] = IsentropicPressureFunction(pr[i], gamma);
    };
    return out;
  }
  const FormInfo* g =
      options.g_custom ? options.g_custom.get() : &RequireForm(options.g_form, Slot::kThrottleAngle);
  const FormInfo* f =
      options.f_custom ? options.f_custom.get() : &RequireForm(options.f_form, Slot::kPressure);
  MVEMCAL_DEMAND(values.size() == 1 + g->params.size() + f->params.size());
  for (size_t i = 0; i < points.size(); ++i) {
    double gv = 0.0;
    g->evaluate(c, values.data() + 1, &points.angle[i], &gv);
    out.angle[i] = values[0] * gv * points.ambient_factor[i];
  }
  const std::vector<double> theta_f(values.begin() + 1 + static_cast<std::ptrdiff_t>(g->params.size()),
                                    values.end());
  out.pressure = [f, c, theta_f](const double* pr, size_t n, double* y) {
    if (f->evaluate_many) {
      f->evaluate_many(c, theta_f.data(), pr, n, 1, y);
      return;
    }
    for (size_t i = 0; i < n; ++i) f->evaluate(c, theta_f.data(), &pr[i], &y[i]);
  };
  return out;
}

}  // namespace mvemcal
