#include "fitters/slots/form_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "fitters/core/penalised.h"
#include "fitters/slots/map_spacing.h"
#include "model/common/demand.h"
#include "model/common/error.h"
#include "model/forms/form_parts.h"
#include "model/forms/registry.h"

namespace mvemcal {
namespace {

struct Term {
  const FormInfo* form;
  size_t offset;                            // first parameter in the joint vector
  double sign;                              // +1 or -1
  bool times_fuel_power = false;            // multiply by H_f m_f (thermal)
  std::vector<std::vector<double>> inputs;  // per point
};

class SumOfForms : public RowModel {
 public:
  SumOfForms(Constants c, std::vector<Term> terms, std::vector<double> response,
             std::vector<double> fuel_power, size_t num_params)
      : c_(c),
        terms_(std::move(terms)),
        response_(std::move(response)),
        fuel_power_(std::move(fuel_power)),
        num_params_(num_params) {}
  size_t rows() const override { return response_.size(); }
  size_t num_params() const override { return num_params_; }
  double observed(size_t i) const override { return response_[i]; }
  double weight(size_t i) const override { return weights_.empty() ? 1.0 : weights_[i]; }
  void SetWeights(std::vector<double> w) { weights_ = std::move(w); }
  void Predict(const double* p, size_t b, size_t e, double* out) const override {
    for (size_t i = b; i < e; ++i) {
      double sum = 0.0;
      for (const Term& t : terms_) {
        std::vector<double> y(t.form->outputs.size());
        t.form->evaluate(c_, p + t.offset, t.inputs[i].data(), y.data());
        sum += t.sign * y[0] * (t.times_fuel_power ? fuel_power_[i] : 1.0);
      }
      out[i - b] = sum;
    }
  }
  // A term none of whose parameters carries a derivative in `p` (the solver differentiates
  // 8 parameters at a time: in a joint fit of eta_i with the losses, the chunk of eta_i's
  // leaves the loss forms constant, and the other way round) is evaluated in double.
  void Predict(const Jet8* p, size_t b, size_t e, Jet8* out) const override {
    std::vector<char> active(terms_.size(), 0);
    std::vector<std::vector<double>> values(terms_.size());
    for (size_t k = 0; k < terms_.size(); ++k) {
      const Term& t = terms_[k];
      for (size_t j = 0; j < t.form->params.size(); ++j) {
        values[k].push_back(p[t.offset + j].a);
        if (!p[t.offset + j].v.isZero()) active[k] = 1;
      }
    }
    std::vector<Jet8> x, y;
    std::vector<double> yd;
    for (size_t i = b; i < e; ++i) {
      Jet8 sum(0.0);
      for (size_t k = 0; k < terms_.size(); ++k) {
        const Term& t = terms_[k];
        const double factor = t.sign * (t.times_fuel_power ? fuel_power_[i] : 1.0);
        if (!active[k]) {
          yd.assign(t.form->outputs.size(), 0.0);
          t.form->evaluate(c_, values[k].data(), t.inputs[i].data(), yd.data());
          sum += Jet8(yd[0] * factor);
          continue;
        }
        x.clear();
        for (double v : t.inputs[i]) x.push_back(Jet8(v));
        y.assign(t.form->outputs.size(), Jet8(0.0));
        t.form->evaluate_fit_jet(c_, p + t.offset, x.data(), y.data());
        sum += t.sign * y[0] * (t.times_fuel_power ? fuel_power_[i] : 1.0);
      }
      out[i - b] = sum;
    }
  }

 private:
  Constants c_;
  std::vector<Term> terms_;
  std::vector<double> response_;
  std::vector<double> fuel_power_;
  size_t num_params_;
  std::vector<double> weights_;
};

// A form's input at a point; where the log has none, what stands in for it (MeanOrStandIn:
// lambda 1, the throttle inlet and the exhaust at the ambient, the ambient at engine.json's);
// NaN where nothing does.
double InputOf(const Signal& s, const OperatingPoint& p, const EngineSpec& engine) {
  if (const auto it = p.mean.find(s.name); it != p.mean.end()) return it->second;
  return MeanOrStandIn(p, s.name, engine);
}

// The first point's log that lacks an input of f which nothing stands in for, and which forms
// of the family would do without it.
std::optional<InputError> LackedInput(const FormInfo& f, const std::vector<OperatingPoint>& points,
                                      const EngineSpec& engine, const std::string& slot) {
  for (const OperatingPoint& p : points) {
    for (const Signal& s : f.inputs) {
      if (!std::isnan(InputOf(s, p, engine))) continue;
      std::string without;
      for (const FormInfo* other : FormsOf(f.slot)) {
        const bool takes = std::any_of(other->inputs.begin(), other->inputs.end(),
                                       [&](const Signal& o) { return o.name == s.name; });
        if (!takes) without += (without.empty() ? "" : ", ") + other->id;
      }
      return InputError(
          p.file, 0, 0,
          fmt::format(
              "the {} fit of {} needs {}, which this log lacks{}", slot, f.id, s.name,
              without.empty() ? std::string() : "; forms that take no " + s.name + ": " + without));
    }
  }
  return std::nullopt;
}

std::vector<double> InputsOf(const FormInfo& f, const OperatingPoint& p, const EngineSpec& engine) {
  std::vector<double> x;
  for (const Signal& s : f.inputs) {
    x.push_back(InputOf(s, p, engine));
    MVEMCAL_DEMAND(!std::isnan(x.back()));  // LackedInput said so first
  }
  return x;
}

// A model affine in its free parameters, as the penalised solve takes it: its prediction with
// the free ones at 0 (the fixed ones at their values), each free one's column X, the response
// and its weights.
struct AffineDesign {
  std::vector<size_t> free;   // the free parameters
  std::vector<int> position;  // each parameter's column in X; -1: fixed
  std::vector<double> v0;     // the parameters with the free ones at 0
  Eigen::VectorXd offset, y, w;
  Eigen::MatrixXd X;
};

// The affine design of the problem's model over its first n rows.
AffineDesign AffineDesignOf(const SlotProblem& problem, size_t n) {
  const RowModel& model = *problem.model;
  const std::vector<ParameterSpec>& specs = problem.specs;
  AffineDesign a;
  a.position.assign(specs.size(), -1);
  for (size_t j = 0; j < specs.size(); ++j) {
    if (!specs[j].fixed) {
      a.position[j] = static_cast<int>(a.free.size());
      a.free.push_back(j);
    }
  }
  const Eigen::Index N = static_cast<Eigen::Index>(n), K = static_cast<Eigen::Index>(a.free.size());
  a.v0.resize(specs.size());
  for (size_t j = 0; j < specs.size(); ++j) a.v0[j] = specs[j].fixed ? specs[j].start : 0.0;
  a.offset.resize(N);
  a.y.resize(N);
  a.w.resize(N);
  model.Predict(a.v0.data(), 0, n, a.offset.data());
  a.X.resize(N, K);
  std::vector<double> column(n);
  for (Eigen::Index c = 0; c < K; ++c) {
    std::vector<double> v = a.v0;
    v[a.free[static_cast<size_t>(c)]] = 1.0;
    model.Predict(v.data(), 0, n, column.data());
    for (Eigen::Index i = 0; i < N; ++i) a.X(i, c) = column[static_cast<size_t>(i)] - a.offset(i);
  }
  for (Eigen::Index i = 0; i < N; ++i) {
    a.y(i) = model.observed(static_cast<size_t>(i));
    a.w(i) = model.weight(static_cast<size_t>(i));
  }
  return a;
}

// Second differences along each axis of every map part, over the K free parameters.
Penalties MapPenalties(const SlotProblem& problem, const std::vector<int>& position,
                       Eigen::Index K) {
  Penalties penalties = {Eigen::MatrixXd::Zero(K, K), Eigen::MatrixXd::Zero(K, K)};
  for (const SlotProblem::Part& part : problem.parts) {
    if (!part.form->is_map()) continue;
    const int nx = static_cast<int>(part.form->axis_x.size());
    const int ny = static_cast<int>(part.form->axis_y.size());
    const std::vector<int> cells(
        position.begin() + static_cast<std::ptrdiff_t>(part.offset),
        position.begin() + static_cast<std::ptrdiff_t>(part.offset + nx * ny));
    AddSecondDifferences(nx, ny, cells, &penalties);
  }
  return penalties;
}

// A smoothed fit's statistics over n points with edf effective parameters.
void FillSmoothedStatistics(size_t n, double edf, double rss, double s2, double tss,
                            FitStatistics* st) {
  st->n = n;
  st->k = static_cast<size_t>(std::lround(edf));
  st->rss = rss;
  st->s2 = s2;
  st->rmse = std::sqrt(rss / static_cast<double>(n));
  st->r2 = tss > 0 ? 1.0 - rss / tss : std::numeric_limits<double>::quiet_NaN();
  const double nn = static_cast<double>(n);
  const double loglik = nn * std::log(std::max(rss, 1e-300) / nn);
  st->aicc = loglik + 2.0 * edf +
             (nn - edf - 1.0 > 0 ? 2.0 * edf * (edf + 1.0) / (nn - edf - 1.0)
                                 : std::numeric_limits<double>::infinity());
  st->bic = loglik + edf * std::log(nn);
}

// A smoothed fit's residuals and, where s2 > 0, its points' diagnostics with the penalised
// leverages.
void FillSmoothedResiduals(const AffineDesign& a, const Eigen::VectorXd& beta,
                           const Eigen::MatrixXd& cov_free, double s2, double edf, size_t n,
                           FitResult* result) {
  const Eigen::Index N = static_cast<Eigen::Index>(n);
  Eigen::VectorXd weighted(N);
  for (Eigen::Index i = 0; i < N; ++i) {
    result->residuals.push_back(a.y(i) - a.offset(i) - a.X.row(i).dot(beta));
    weighted(i) = std::sqrt(a.w(i)) * result->residuals.back();
  }
  if (s2 > 0) {
    // The penalised hat matrix H = X (X'WX + S)^-1 X'W; the Bayesian covariance is
    // s^2 (X'WX + S)^-1, so h_i = w_i x_i' cov x_i / s^2, and its trace is the edf.
    std::vector<double> leverage(n);
    for (Eigen::Index i = 0; i < N; ++i) {
      leverage[static_cast<size_t>(i)] =
          a.w(i) * a.X.row(i).dot(cov_free * a.X.row(i).transpose()) / s2;
    }
    FillPointDiagnostics(weighted, std::move(leverage), std::sqrt(s2), edf, &result->points);
  }
}

// Penalised least squares of a model affine in its free parameters, one or more of which are
// map cells: minimise sum w (y - offset - X b)^2 + sum_k lambda_k |D_k b|^2, D_k the second
// differences of each map's cells along speed and along pressure (a bilinear map is not penalised,
// so cells outside the data are extrapolated linearly instead of left undetermined), solved by
// SolvePenalised: the weight by REML, the statistics with the effective number of parameters
// and the Bayesian covariance.
FitResult FitSmoothedMap(const SlotProblem& problem, size_t n, const SlotFitRequest& request) {
  const std::vector<ParameterSpec>& specs = problem.specs;
  const AffineDesign a = AffineDesignOf(problem, n);
  const std::vector<size_t>& free = a.free;
  const Eigen::VectorXd &offset = a.offset, &y = a.y, &w = a.w;
  const Eigen::Index K = static_cast<Eigen::Index>(free.size());
  const Penalties penalties = MapPenalties(problem, a.position, K);
  const Eigen::VectorXd r0 = y - offset;
  const PenalisedFit pf = SolvePenalised(a.X, r0, w, penalties, request.smoothness);
  const Eigen::VectorXd& beta = pf.beta;
  const double edf = pf.edf, rss = pf.rss;
  const std::string& how = pf.how;
  const double wsum = w.sum();
  const double mean = w.dot(y) / wsum;
  const double tss = (y.array() - mean).square().matrix().dot(w);
  const double dof = static_cast<double>(n) - edf;
  const double s2 = dof > 0 ? rss / dof : std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd& cov_free = pf.covariance;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(specs.size()),
                                              static_cast<Eigen::Index>(specs.size()));
  std::vector<double> values = a.v0;
  for (Eigen::Index i = 0; i < K; ++i) {
    values[free[static_cast<size_t>(i)]] = beta(i);
    for (Eigen::Index j = 0; j < K; ++j) {
      cov(static_cast<Eigen::Index>(free[static_cast<size_t>(i)]),
          static_cast<Eigen::Index>(free[static_cast<size_t>(j)])) = cov_free(i, j);
    }
  }
  FitResult result;
  FillParameterTable(specs, values, cov, /*full_rank=*/true, dof, &result);
  FillSmoothedStatistics(n, edf, rss, s2, tss, &result.stats);
  result.rank = static_cast<int>(K);
  result.termination = FitTermination::kConverged;
  WarnIfWorseThanConstant(&result);
  result.solver_summary = fmt::format(
      "penalised least squares: second differences of the map cells weighted {:.3g} along "
      "speed and {:.3g} along pressure ({}), {:.1f} effective parameters of {}",
      pf.lambda[0], pf.lambda[1], how, edf, K);
  result.warnings.push_back(fmt::format(
      "map cells smoothed (weights {:.3g} and {:.3g}, {}): k, AICc and BIC use the {:.1f} "
      "effective parameters; intervals are conditional on the weights",
      pf.lambda[0], pf.lambda[1], how, edf));
  FillSmoothedResiduals(a, beta, cov_free, s2, edf, n, &result);
  return result;
}

// A form parameter's spec: held at the request's --fix value, or started at its --start one
// (within the limits), or at the form's own start.
ParameterSpec SpecOf(const Parameter& q, const SlotFitRequest& request) {
  ParameterSpec s{q.name, q.unit, q.value, q.lower, q.upper, false};
  if (auto it = request.fixed.find(q.name); it != request.fixed.end()) {
    s.fixed = true;
    s.start = it->second;
  }
  if (auto it = request.start.find(q.name); !s.fixed && it != request.start.end()) {
    s.start = std::min(std::max(it->second, s.lower), s.upper);
  }
  return s;
}

// A user form or a registered one; a map on the request's grid or the points' (kept alive
// by the problem; the registry's grid without either), or why the points give no grid.
Expected<const FormInfo*> ChosenForm(const std::shared_ptr<const FormInfo>& custom,
                                     const std::string& id, Slot slot,
                                     const SlotFitRequest& request,
                                     const std::vector<OperatingPoint>& points,
                                     const EngineSpec& engine, SlotProblem* problem) {
  const FormInfo& f = custom ? *custom : RequireForm(id, slot);
  if (f.slot != slot) {
    throw InputError(
        fmt::format("{} is a {} form, not a {} form", f.id, SlotName(f.slot), SlotName(slot)));
  }
  if (custom) problem->owners.push_back(custom);
  if (!f.is_map() || (request.map_grid.empty() && points.empty())) return &f;
  if (!request.map_grid.empty()) {
    problem->owners.push_back(MapFormOnGrid(f, request.map_grid));
    return problem->owners.back().get();
  }
  Expected<MapGrid> grid = TryMapGridOf(points, engine.map_grid);
  if (!grid.ok()) return grid.why();
  problem->owners.push_back(MapFormOnGrid(f, grid.value()));
  return problem->owners.back().get();
}

// The slot table's entry of a slot a form fit takes (one with terms), or the error naming
// those that are.
const SlotDescriptor& FormFitDescriptor(const std::string& slot) {
  const SlotDescriptor* d = FindSlotDescriptor(slot);
  if (d == nullptr || d->terms.empty()) {
    std::vector<std::string> names;
    for (const SlotDescriptor& s : SlotTable()) {
      if (!s.terms.empty()) names.push_back(s.name);
    }
    throw InputError(
        fmt::format("unknown slot '{}' for a form fit: expected {}", slot, fmt::join(names, ", ")));
  }
  return *d;
}

// The fuel power H_f m_f at a point: the logged fuel flow, or the air flow over lambda (1
// where not logged) times the stoichiometric ratio.
double FuelPowerAt(const OperatingPoint& p, const EngineSpec& engine, const SlotDescriptor& d) {
  double fuel = 0.0;
  if (p.mean.count("fuel_mass_flow") != 0) {
    fuel = p.mean.at("fuel_mass_flow");
  } else {
    const double lambda = p.mean.count("lambda") != 0 ? p.mean.at("lambda") : 1.0;
    fuel = NeedMean(p, "air_mass_flow", d.name) / (lambda * engine.fuel.stoichiometric_afr);
  }
  return fuel * engine.fuel.lower_heating_value;
}

// The id of the terms' forms together: ETA-F-P, F+P, or the one form's.
std::string FormIdOf(const std::vector<std::string>& ids) {
  if (ids.size() == 3) return FormParts::ThermalWithLosses(ids[0], ids[1], ids[2]).id();
  if (ids.size() == 2) return FormParts::Losses(ids[0], ids[1]).id();
  return ids[0];
}

// Every --fix names a parameter of the form.
void CheckFixedAreParameters(const SlotFitRequest& request, const std::vector<ParameterSpec>& specs,
                             const std::string& form_id) {
  for (const auto& fixed : request.fixed) {
    const std::string& name = fixed.first;
    if (std::none_of(specs.begin(), specs.end(),
                     [&](const ParameterSpec& s) { return s.name == name; })) {
      throw InputError(fmt::format("--fix: {} is not a parameter of {}", name, form_id));
    }
  }
}

}  // namespace

SlotProblem BuildSlotProblem(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                             const SlotFitRequest& request) {
  return TryBuildSlotProblem(points, engine, request).OrThrow();
}

Expected<SlotProblem> TryBuildSlotProblem(const std::vector<OperatingPoint>& points,
                                          const EngineSpec& engine, const SlotFitRequest& request) {
  SlotProblem problem;
  const Constants c = engine.FormConstants();
  std::vector<Term> terms;
  std::vector<ParameterSpec> specs;
  std::vector<double> response, fuel_power;
  auto add_term = [&](const FormInfo& f, double sign, bool fuel) {
    Term t{&f, specs.size(), sign, fuel, {}};
    problem.parts.push_back({&f, specs.size()});
    for (const OperatingPoint& p : points) t.inputs.push_back(InputsOf(f, p, engine));
    for (const Parameter& q : f.params) specs.push_back(SpecOf(q, request));
    terms.push_back(std::move(t));
  };
  std::string form_id;
  std::vector<const FormInfo*> terms_of;
  // The slot's terms, each a form of its family: the named one (or the user's) for the
  // slot's own family, the companions' for the losses, each family's default otherwise.
  const SlotDescriptor* d = &FormFitDescriptor(request.slot);
  std::vector<std::string> ids;
  for (const SlotTerm& term : d->terms) {
    const std::string& id = request.FormOf(term.family);
    Expected<const FormInfo*> f =
        ChosenForm(request.CustomOf(term.family), id.empty() ? DefaultFormId(term.family) : id,
                   term.family, request, points, engine, &problem);
    if (!f.ok()) return f.why();
    ids.push_back(f.value()->id);
    terms_of.push_back(f.value());
  }
  for (const FormInfo* f : terms_of) {
    if (std::optional<InputError> lacked = LackedInput(*f, points, engine, request.slot)) {
      return *std::move(lacked);
    }
  }
  for (size_t k = 0; k < d->terms.size(); ++k) {
    add_term(*terms_of[k], d->terms[k].sign, d->terms[k].times_fuel_power);
  }
  const bool fuelled = std::any_of(d->terms.begin(), d->terms.end(),
                                   [](const SlotTerm& t) { return t.times_fuel_power; });
  for (const OperatingPoint& p : points) {
    response.push_back(d->response_at(p, engine));
    if (!fuelled) continue;
    fuel_power.push_back(FuelPowerAt(p, engine, *d));
  }
  form_id = FormIdOf(ids);
  CheckFixedAreParameters(request, specs, form_id);
  fuel_power.resize(response.size(), 0.0);
  // The dyno's absorbed power is measured with a relative error: weight by 1 / P^2.
  std::vector<double> weights;
  if (d->relative) {
    for (double p : response) weights.push_back(1.0 / std::max(p * p, 1e-12));
  }
  auto model = std::make_unique<SumOfForms>(c, std::move(terms), std::move(response),
                                            std::move(fuel_power), specs.size());
  model->SetWeights(std::move(weights));
  problem.model = std::move(model);
  problem.specs = std::move(specs);
  problem.form_id = form_id;
  return problem;
}

namespace {

FitResult FitSlotOnGrid(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                        const SlotFitRequest& request) {
  Expected<SlotProblem> built = TryBuildSlotProblem(points, engine, request);
  if (!built.ok()) return NotFitted(built.why());
  const SlotProblem problem = std::move(built).value();
  const bool has_map = std::any_of(problem.parts.begin(), problem.parts.end(),
                                   [](const SlotProblem::Part& p) { return p.form->is_map(); });
  const bool affine =
      std::all_of(problem.parts.begin(), problem.parts.end(),
                  [](const SlotProblem::Part& p) { return p.form->linear_in_params; });
  const bool smoothed = has_map && affine && request.least_squares.loss == "none";
  // The data must determine what the fit leaves free: every free parameter, or, for a
  // smoothed map, what the penalty does not reach (the other parts' free parameters and the
  // bilinear surface of each map, 4 directions), so a map may have more cells than points.
  size_t free = 0;
  for (const ParameterSpec& s : problem.specs) free += s.fixed ? 0 : 1;
  size_t needed = free;
  if (smoothed) {
    needed = 0;
    for (const SlotProblem::Part& part : problem.parts) {
      if (part.form->is_map()) {
        needed += 4;
        continue;
      }
      for (size_t j = part.offset; j < part.offset + part.form->params.size(); ++j) {
        needed += problem.specs[j].fixed ? 0 : 1;
      }
    }
  }
  if (points.size() <= needed) {
    return NotFitted(fmt::format("the {} fit of {} needs more than {} operating points, got {}",
                                 request.slot, problem.form_id, needed, points.size()));
  }
  FitResult result = smoothed
                         ? FitSmoothedMap(problem, points.size(), request)
                         : FitLeastSquares(*problem.model, problem.specs, request.least_squares);
  result.slot = request.slot;
  result.form_id = problem.form_id;
  result.stats.relative = SlotDescriptorOf(request.slot, "fit").relative;  // the weights
  for (const SlotProblem::Part& part : problem.parts) {
    if (part.form->is_map()) result.grid = {part.form->axis_x, part.form->axis_y};
  }
  if (!result.points.empty()) {
    for (const OperatingPoint& p : points) result.points.where.push_back(p.where());
    if (const std::string flagged = FlaggedPointsWarning(result.points); !flagged.empty()) {
      result.warnings.push_back(flagged);
    }
  }
  return result;
}

}  // namespace

FitResult FitSlot(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                  const SlotFitRequest& request) {
  if (!request.map_grid.empty() || points.empty()) return FitSlotOnGrid(points, engine, request);
  const SlotProblem shape = BuildSlotProblem({}, engine, request);
  if (std::none_of(shape.parts.begin(), shape.parts.end(),
                   [](const SlotProblem::Part& p) { return p.form->is_map(); })) {
    return FitSlotOnGrid(points, engine, request);
  }
  const MapSpacingChoice choice = ChooseMapGrid(points, engine, request);
  SlotFitRequest on_grid = request;
  on_grid.map_grid = choice.grid;
  FitResult fit = FitSlotOnGrid(points, engine, on_grid);
  if (!choice.scores.empty()) fit.notes.insert(fit.notes.begin(), choice.Describe());
  return fit;
}

MapGrid MapGridOf(const std::vector<OperatingPoint>& points, const MapSpacing& spacing) {
  return TryMapGridOf(points, spacing).OrThrow();
}

Expected<MapGrid> TryMapGridOf(const std::vector<OperatingPoint>& points,
                               const MapSpacing& spacing) {
  if (points.empty()) return InputError("a map grid needs operating points");
  std::vector<double> speed, pressure;
  for (const OperatingPoint& p : points) {
    speed.push_back(MeanOr(p, "engine_speed", NAN));
    pressure.push_back(MeanOr(p, "manifold_pressure", NAN));
    if (!std::isfinite(speed.back()) || !std::isfinite(pressure.back())) {
      return InputError(
          fmt::format("a map grid needs finite speeds and pressures (line {})", p.first_line));
    }
  }
  std::sort(speed.begin(), speed.end());
  const double rpm = 2.0 * 3.14159265358979323846 / 60.0;  // rad/s
  MapGrid grid;
  // Speed levels: sorted speeds within 2 % or 30 rpm of their level's first (a sweep makes
  // many levels, not one wide one).
  std::vector<std::pair<double, int>> levels;  // sum, count
  double first = -1.0;
  for (double w : speed) {
    if (levels.empty() || w - first > std::max(0.02 * w, 30.0 * rpm)) {
      levels.push_back({0.0, 0});
      first = w;
    }
    levels.back().first += w;
    ++levels.back().second;
  }
  auto round_to = [](double v, double step) { return std::round(v / step) * step; };
  // Evenly at `step` from the step at or below the lowest value to the one at or above the
  // highest (two nodes at least); empty above 61 nodes, which `too_fine` says.
  auto stepped = [](double lo_value, double hi_value, double step) {
    const double lo = std::floor(lo_value / step + 1e-9) * step;
    const double hi = std::max(std::ceil(hi_value / step - 1e-9) * step, lo + step);
    std::vector<double> nodes;
    if ((hi - lo) / step > 60.0) return nodes;
    for (double x = lo; x <= hi + 1e-9 * step; x += step) nodes.push_back(x);
    return nodes;
  };
  auto too_fine = [](double lo_value, double hi_value, double step) {
    const double nodes = (std::ceil(hi_value / step - 1e-9) - std::floor(lo_value / step + 1e-9));
    return InputError(fmt::format(
        "engine.json's map_grid: a step of {:g} gives {:.0f} nodes over the data's range: at "
        "most 61 per axis (the penalised solve is dense in the cells)",
        step, nodes + 1));
  };
  if (spacing.speed_step > 0.0) {
    grid.speed = stepped(speed.front(), speed.back(), spacing.speed_step);
    if (grid.speed.empty()) return too_fine(speed.front(), speed.back(), spacing.speed_step);
  } else if (levels.size() >= 2 && levels.size() <= 12) {
    for (const auto& [sum, count] : levels) {
      grid.speed.push_back(round_to(sum / count / rpm, 10.0) * rpm);
    }
  } else {
    const double lo = std::floor(speed.front() / rpm / 100.0) * 100.0;
    const double hi = std::max(std::ceil(speed.back() / rpm / 100.0) * 100.0, lo + 100.0);
    const int n = levels.size() < 2 ? 2 : 10;
    for (int i = 0; i < n; ++i) grid.speed.push_back((lo + (hi - lo) * i / (n - 1)) * rpm);
  }
  const auto [pmin, pmax] = std::minmax_element(pressure.begin(), pressure.end());
  if (spacing.pressure_step > 0.0) {
    grid.pressure = stepped(*pmin, *pmax, spacing.pressure_step);
    if (grid.pressure.empty()) return too_fine(*pmin, *pmax, spacing.pressure_step);
    return grid;
  }
  const double lo = std::floor(*pmin * 1e-3), hi = std::max(std::ceil(*pmax * 1e-3), lo + 1.0);
  const int n = std::clamp(static_cast<int>(std::ceil((hi - lo) / 12.5)) + 1, 3, 10);
  for (int i = 0; i < n; ++i) {
    grid.pressure.push_back(round_to(lo + (hi - lo) * i / (n - 1), 0.1) * 1e3);
  }
  return grid;
}

std::vector<double> PredictSlot(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                                const SlotFitRequest& request, const std::vector<double>& values) {
  SlotFitRequest no_fixed = request;
  no_fixed.fixed.clear();  // values carry every parameter
  const SlotProblem problem = BuildSlotProblem(points, engine, no_fixed);
  if (values.size() != problem.specs.size()) {
    throw std::logic_error(fmt::format("PredictSlot: {} values for the {} parameters of {}",
                                       values.size(), problem.specs.size(), problem.form_id));
  }
  std::vector<double> out(points.size());
  problem.model->Predict(values.data(), 0, points.size(), out.data());
  return out;
}

}  // namespace mvemcal
