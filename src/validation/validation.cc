#include "validation/validation.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <filesystem>
#include <map>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/steady_state.h"
#include "model/common/error.h"
#include "model/common/quantile.h"

namespace mvemcal {
namespace {

// The median of a log's column over the samples with time in [t0, t1]; NaN when none.
double WindowMedian(const DynoLog& log, const std::string& q, double t0, double t1) {
  if (!log.has(q)) return NAN;
  const Column& t = log.at("time");
  const Column& v = log.at(q);
  std::vector<double> w;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= t0 && t[i] <= t1) w.push_back(v[i]);
  }
  return w.empty() ? NAN : Quantile(w, 0.5);
}

// The table-6.1 quantities of a measured run over [t0, t1], in the table's order. eta_v from
// the measured flow by speed density (4.37); eta_i is not measured on a dyno (NaN).
std::vector<double> MeasuredQuantities(const DynoLog& log, const EngineSpec& e, double t0,
                                       double t1) {
  const double flow = WindowMedian(log, "air_mass_flow", t0, t1);
  const double w = WindowMedian(log, "engine_speed", t0, t1);
  const double pm = WindowMedian(log, "manifold_pressure", t0, t1);
  double tm = WindowMedian(log, "manifold_temperature", t0, t1);
  if (std::isnan(tm)) tm = e.manifold_temperature;
  const double torque = WindowMedian(log, "brake_torque", t0, t1);
  const double eta_v = flow * 4.0 * kPi * e.gas_constant * tm / (e.DisplacedVolume() * w * pm);
  return {flow,      eta_v,
          NAN,       torque * w * 1e-3,
          pm * 1e-3, WindowMedian(log, "throttle_angle", t0, t1) * kRadToDeg,
          torque};
}

MvemInputs InputsAt(const Mvem& m, const OperatingPoint& p) {
  MvemInputs u;
  u.lambda = MeanOr(p, "lambda", 1.0);
  u.spark_advance = MeanOr(p, "spark_advance", NAN);
  u.ambient_pressure = MeanOr(p, "ambient_pressure", m.engine().ambient_pressure);
  u.ambient_temperature = MeanOr(p, "ambient_temperature", m.engine().ambient_temperature);
  // A boosted engine's throttle inlet and the exhaust, where logged (NaN: the ambient).
  u.throttle_inlet_pressure = MeanOr(p, "throttle_inlet_pressure", NAN);
  u.throttle_inlet_temperature = MeanOr(p, "throttle_inlet_temperature", NAN);
  u.exhaust_pressure = MeanOr(p, "exhaust_pressure", NAN);
  return u;
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& Table61Quantities() {
  static const std::vector<std::pair<std::string, std::string>> q = {
      {"throttle air mass flow", "kg/s"},
      {"volumetric efficiency", "-"},
      {"thermal efficiency", "-"},
      {"net (brake) power", "kW"},
      {"manifold pressure", "kPa"},
      {"throttle angle", "deg"},
      {"brake torque", "N*m"}};
  return q;
}

namespace {

template <typename T>
std::vector<T> Quantities(const MvemSignals<T>& s, const T& pm) {
  return {s.throttle_flow,      s.eta_v,   s.eta_i,
          s.brake_power * 1e-3, pm * 1e-3, s.throttle_angle * kRadToDeg,
          s.brake_torque};
}

}  // namespace

std::vector<FitJet> Table61QuantitiesJet(const MvemSignals<FitJet>& s, const FitJet& pm) {
  return Quantities(s, pm);
}

std::vector<double> SteadyQuantities(const Mvem& model, double speed, const MvemInputs& inputs) {
  const SteadyPoint p = SteadyStateAtLoad(model, speed, inputs);
  if (!p.ok) return std::vector<double>(Table61Quantities().size(), NAN);
  return Quantities(p.signals, p.manifold_pressure);
}

namespace {

// "slot: a b; slot2: c": the undetermined parameters a value moves with, by slot.
std::string DependsNote(const std::map<std::string, std::vector<std::string>>& depends) {
  std::string note;
  for (const auto& [slot, names] : depends) {
    note += fmt::format("{}{}: {}", note.empty() ? "" : "; ", slot, fmt::join(names, " "));
  }
  return note;
}

}  // namespace

DeltaMethodResult DeltaMethod(const ParameterSet& params,
                              const std::function<std::vector<double>(const Mvem&)>& f) {
  const std::vector<double> base = f(Mvem::FromParameterSet(params));
  std::vector<double> var(base.size(), 0.0);
  std::vector<std::map<std::string, std::vector<std::string>>> depends(base.size());
  auto perturbed = [&](const std::string& name, size_t j, double h) {
    ParameterSet plus = params, minus = params;
    plus.slots[name].values[j] += h;
    minus.slots[name].values[j] -= h;
    return std::make_pair(f(Mvem::FromParameterSet(plus)), f(Mvem::FromParameterSet(minus)));
  };
  for (const auto& [name, slot] : params.slots) {
    const Eigen::Index k = static_cast<Eigen::Index>(slot.values.size());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(base.size()), k);
    bool any = false;
    for (Eigen::Index j = 0; j < k; ++j) {
      const size_t uj = static_cast<size_t>(j);
      const double sd = std::sqrt(std::max(0.0, slot.covariance(j, j)));
      const bool undetermined = std::find(slot.undetermined.begin(), slot.undetermined.end(),
                                          slot.names[uj]) != slot.undetermined.end();
      if (undetermined) {
        // Which quantities move with it (a relative step): their variance is not known.
        const double h = 1e-6 * std::max(std::abs(slot.values[uj]), 1e-3);
        const auto [yp, ym] = perturbed(name, uj, h);
        for (size_t i = 0; i < base.size(); ++i) {
          if (std::abs(yp[i] - ym[i]) > 1e-9 * std::max(std::abs(base[i]), 1e-300)) {
            depends[i][name].push_back(slot.names[uj]);
          }
        }
      }
      if (sd <= 0.0) continue;
      any = true;
      const double h = 1e-2 * sd;
      const auto [yp, ym] = perturbed(name, uj, h);
      for (size_t i = 0; i < base.size(); ++i) {
        J(static_cast<Eigen::Index>(i), j) = (yp[i] - ym[i]) / (2.0 * h);
      }
    }
    if (!any) continue;
    const Eigen::MatrixXd V = J * slot.covariance * J.transpose();
    for (size_t i = 0; i < base.size(); ++i)
      var[i] += V(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i));
  }
  DeltaMethodResult out;
  for (size_t i = 0; i < base.size(); ++i) {
    const std::string note = DependsNote(depends[i]);
    out.std.push_back(note.empty() ? std::sqrt(std::max(0.0, var[i])) : NAN);
    out.undetermined.push_back(note.empty() ? note : "rank deficient: " + note);
  }
  return out;
}

DeltaMethodResult JetDeltaMethod(const ParameterSet& params, const ValuesJet& f,
                                 std::vector<double>* values) {
  // The slots the set has (a single fit's bands too); f reads only those.
  Mvem model = Mvem::FromPartialParameterSet(params);
  // Every parameter of the set, slot by slot: the columns of the Jacobian.
  std::vector<std::pair<std::string, size_t>> columns;
  for (const auto& [name, slot] : params.slots) {
    // The model's functions know their slot by SlotParameters::slot (Mvem::SeedParameters).
    if (slot.slot != name) {
      throw std::logic_error(
          fmt::format("JetDeltaMethod: slot entry '{}' names itself '{}'", name, slot.slot));
    }
    for (size_t j = 0; j < slot.values.size(); ++j) columns.push_back({name, j});
  }
  std::vector<double> value;
  for (const FitJet& y : f(model)) value.push_back(y.a);
  const Eigen::Index rows = static_cast<Eigen::Index>(value.size());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(columns.size()));
  for (size_t first = 0; first < columns.size(); first += kSteadySeeds) {
    const size_t last = std::min(columns.size(), first + kSteadySeeds);
    model.SeedParameters([&](const std::string& slot, size_t j) {
      for (size_t c = first; c < last; ++c) {
        if (columns[c].first == slot && columns[c].second == j) return static_cast<int>(c - first);
      }
      return -1;
    });
    const std::vector<FitJet> y = f(model);
    if (y.size() != value.size()) {
      throw std::logic_error("JetDeltaMethod: f returned another number of values when seeded");
    }
    for (Eigen::Index r = 0; r < rows; ++r) {
      for (size_t c = first; c < last; ++c) {
        J(r, static_cast<Eigen::Index>(c)) = y[static_cast<size_t>(r)].v[static_cast<int>(c - first)];
      }
    }
  }
  std::vector<double> var(value.size(), 0.0);
  std::vector<std::map<std::string, std::vector<std::string>>> depends(value.size()),
      bounded(value.size());
  Eigen::Index col = 0;
  for (const auto& entry : params.slots) {
    // Named, not bound: the lambda below captures them (C++17 cannot capture a binding).
    const std::string& name = entry.first;
    const auto& slot = entry.second;
    const Eigen::Index k = static_cast<Eigen::Index>(slot.values.size());
    const Eigen::MatrixXd Js = J.middleCols(col, k);
    const Eigen::VectorXd v = (Js * slot.covariance).cwiseProduct(Js).rowwise().sum();
    for (Eigen::Index r = 0; r < rows; ++r) var[static_cast<size_t>(r)] += v(r);
    // The values each of `names` moves by more than 1e-9 of them over a relative step of 1e-6.
    auto moving = [&](const std::vector<std::string>& names, auto* by_value) {
      for (const std::string& u : names) {
        const size_t j = static_cast<size_t>(std::find(slot.names.begin(), slot.names.end(), u) -
                                             slot.names.begin());
        if (j >= slot.values.size()) continue;
        const double step = 1e-6 * std::max(std::abs(slot.values[j]), 1e-3);
        for (Eigen::Index r = 0; r < rows; ++r) {
          const double y = value[static_cast<size_t>(r)];
          if (std::abs(Js(r, static_cast<Eigen::Index>(j))) * 2.0 * step >
              1e-9 * std::max(std::abs(y), 1e-300)) {
            (*by_value)[static_cast<size_t>(r)][name].push_back(u);
          }
        }
      }
    };
    moving(slot.undetermined, &depends);
    moving(slot.at_bound, &bounded);
    col += k;
  }
  DeltaMethodResult out;
  for (size_t r = 0; r < value.size(); ++r) {
    const std::string note = DependsNote(depends[r]);
    out.std.push_back(note.empty() && std::isfinite(value[r]) ? std::sqrt(std::max(0.0, var[r]))
                                                              : NAN);
    out.undetermined.push_back(note.empty() ? note : "rank deficient: " + note);
    out.at_bound.push_back(DependsNote(bounded[r]));
  }
  if (values != nullptr) *values = std::move(value);
  return out;
}

DeltaMethodResult SteadyDeltaMethod(const ParameterSet& params,
                                    const std::vector<SteadyQuery>& queries,
                                    const SteadyQuantitiesJet& q, std::vector<double>* values) {
  // The steady states are solved once, unseeded; the seeded passes differentiate them.
  const Mvem unseeded = Mvem::FromParameterSet(params);
  std::vector<SteadyPoint> points;
  for (const SteadyQuery& query : queries) points.push_back(SolveSteady(unseeded, query));
  const size_t width = q(MvemSignals<FitJet>{}, FitJet(0.0)).size();
  return JetDeltaMethod(
      params,
      [&](const Mvem& seeded) {
        std::vector<FitJet> y(width * points.size(), FitJet(NAN));
        for (size_t i = 0; i < points.size(); ++i) {
          if (!points[i].ok) continue;
          const std::vector<FitJet> yi = SteadySensitivity(seeded, queries[i], points[i], q);
          std::copy(yi.begin(), yi.end(), y.begin() + static_cast<std::ptrdiff_t>(i * width));
        }
        return y;
      },
      values);
}

std::vector<double> MonteCarloStd(const ParameterSet& params,
                                  const std::function<std::vector<double>(const Mvem&)>& f,
                                  int samples, unsigned long seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  // A square root of each slot's covariance (eigen-decomposition: semi-definite is fine).
  std::map<std::string, Eigen::MatrixXd> root;
  for (const auto& [name, slot] : params.slots) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(slot.covariance);
    root[name] = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  }
  std::vector<double> sum, sum2;
  int used = 0;
  for (int s = 0; s < samples; ++s) {
    ParameterSet draw = params;
    for (auto& [name, slot] : draw.slots) {
      const Eigen::Index k = static_cast<Eigen::Index>(slot.values.size());
      Eigen::VectorXd z(k);
      for (Eigen::Index j = 0; j < k; ++j) z(j) = normal(rng);
      const Eigen::VectorXd d = root[name] * z;
      for (Eigen::Index j = 0; j < k; ++j) slot.values[static_cast<size_t>(j)] += d(j);
    }
    const std::vector<double> y = f(Mvem::FromParameterSet(draw));
    if (std::any_of(y.begin(), y.end(), [](double v) { return !std::isfinite(v); })) continue;
    sum.resize(y.size(), 0.0);
    sum2.resize(y.size(), 0.0);
    for (size_t i = 0; i < y.size(); ++i) {
      sum[i] += y[i];
      sum2[i] += y[i] * y[i];
    }
    ++used;
  }
  std::vector<double> sd(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) {
    const double mean = sum[i] / used;
    sd[i] = std::sqrt(std::max(0.0, (sum2[i] - used * mean * mean) / (used - 1)));
  }
  return sd;
}

namespace {

// Table 6.1: every scenario run on both models, the steady end of each phase against the
// measured run (or the lookup-table model), with the delta-method +/-.
void AddTable61(const ParameterSet& params, const Mvem& fitted, const Mvem* table,
                const Dataset& dataset, const ValidationOptions& options,
                ValidationResult* result_out) {
  ValidationResult& result = *result_out;
  struct PhaseEnd {
    std::string scenario, phase;
    double time, segment_start;
    size_t trace;
  };
  std::vector<PhaseEnd> ends;
  for (size_t k = 0; k < options.scenarios.size(); ++k) {
    const Scenario& s = options.scenarios[k];
    result.simulation.push_back(Simulate(fitted, s, options.simulation));
    ThrowIfStalled(result.simulation.back());  // table 6.1 needs every phase end
    result.experimental.push_back(table != nullptr ? Simulate(*table, s, options.simulation)
                                                   : Trace{s.name, {}});
    ThrowIfStalled(result.experimental.back());
    result.measured.push_back(MeasuredRunFor(dataset, s.name));
    // Without the lookup-table model only a measured run is a reference.
    if (table == nullptr && result.measured.back() == nullptr) continue;
    for (const auto& [begin, end] : s.Phases()) {
      const double ref = s.SpeedReference(end, begin);
      const double step = s.LoadStepPower(end, begin);
      std::string phase = fmt::format("{:.0f} rpm", ref * kRadPerSecToRpm);
      if (step != 0.0) phase += fmt::format(" + {:g} kW load", step * 1e-3);
      // The common first phase is reported once.
      if (k > 0 && begin == 0.0 && !ends.empty() && ends.front().phase == phase) continue;
      ends.push_back({s.name, phase, end, begin, k});
    }
  }
  std::vector<SteadyQuery> steady;
  for (const PhaseEnd& pe : ends) {
    SteadyQuery q;
    q.inputs = ScenarioInputs(fitted, options.scenarios[pe.trace], pe.time, pe.segment_start);
    q.speed = q.inputs.speed_reference;
    steady.push_back(q);
  }
  DeltaMethodResult u_sim;
  if (options.uncertainty) u_sim = SteadyDeltaMethod(params, steady, Table61QuantitiesJet);
  const size_t nq = Table61Quantities().size();
  for (size_t e = 0; e < ends.size(); ++e) {
    const PhaseEnd& pe = ends[e];
    const TraceSample& a = result.simulation[pe.trace].At(pe.time);
    const std::vector<double> qs = Quantities(a.signals, a.state[kPm]);
    std::vector<double> ql(qs.size(), NAN);
    if (table != nullptr) {
      const TraceSample& b = result.experimental[pe.trace].At(pe.time);
      ql = Quantities(b.signals, b.state[kPm]);
    }
    const DynoLog* run = result.measured[pe.trace];
    const std::vector<double> qe =
        run != nullptr ? MeasuredQuantities(*run, dataset.engine, pe.time - 5.0, pe.time) : ql;
    for (size_t q = 0; q < nq; ++q) {
      Table61Row row;
      row.quantity = Table61Quantities()[q].first;
      row.unit = Table61Quantities()[q].second;
      row.scenario = pe.scenario;
      row.phase = pe.phase;
      row.time = pe.time;
      row.simulation = qs[q];
      row.experimental = qe[q];
      row.error_pct = ErrorPercent(qs[q], qe[q]);
      row.experimental_source = run != nullptr ? "measured run" : "lookup-table model";
      if (run != nullptr) {
        row.lookup_model = ql[q];
        row.lookup_error_pct = ErrorPercent(ql[q], qe[q]);
      }
      if (!u_sim.std.empty()) {
        row.simulation_u95 = 1.96 * u_sim.std[e * nq + q];
        row.error_u95 = 100.0 * std::abs(qe[q]) / (qs[q] * qs[q]) * row.simulation_u95;
        row.u95_note = u_sim.undetermined[e * nq + q];
        row.u95_caveat = u_sim.at_bound[e * nq + q];
      }
      result.table61.push_back(row);
    }
  }
  std::stable_sort(
      result.table61.begin(), result.table61.end(), [](const Table61Row& x, const Table61Row& y) {
        const auto& q = Table61Quantities();
        auto idx = [&](const std::string& n) {
          return std::find_if(q.begin(), q.end(), [&](const auto& p) { return p.first == n; }) -
                 q.begin();
        };
        return idx(x.quantity) < idx(y.quantity);
      });
}

// The fitted model against each measured run of a scenario over the whole run.
void AddTransientErrors(const ValidationOptions& options, ValidationResult* result_out) {
  ValidationResult& result = *result_out;
  for (size_t k = 0; k < options.scenarios.size(); ++k) {
    if (result.measured[k] == nullptr) continue;
    const std::vector<TransientError> e =
        TransientErrors(options.scenarios[k].name, *result.measured[k], result.simulation[k], 0.0);
    result.transient.insert(result.transient.end(), e.begin(), e.end());
  }
}

// The dataset's validation logs that name no scenario, replayed (data/scenario/replay.h).
void AddReplays(const Mvem& fitted, const Dataset& dataset, const ValidationOptions& options,
                ValidationResult* result) {
  const auto it = dataset.by_slot.find("validation");
  if (it == dataset.by_slot.end()) return;
  for (size_t i : it->second) {
    const DynoLog& log = dataset.logs[i];
    if (!ScenarioNameOf(log).empty()) continue;
    ReplayMode mode = ReplayMode::kSpeed;
    for (const std::string& m : log.metadata) {
      if (m.find("replay: throttle") != std::string::npos) mode = ReplayMode::kThrottle;
      if (m.find("replay: dyno") != std::string::npos) mode = ReplayMode::kDyno;
    }
    const std::string name = std::filesystem::path(log.path).stem().string();
    try {
      AddReplay(fitted, log, mode, name, options.simulation, result);
    } catch (const InputError& e) {  // a log the dataset lists but that cannot be replayed
      result->notes.push_back(fmt::format("{}: not replayed: {}", name, e.what()));
    }
  }
}

// Closure: angle-driven and load-driven steady states at the measured fired points, by map
// region, with the delta-method +/- of the angle-driven ones.
void AddClosure(const ParameterSet& params, const Mvem& fitted, const Campaign& campaign,
                const ValidationOptions& options, ValidationResult* result_out) {
  const Dataset& dataset = campaign.dataset();
  ValidationResult& result = *result_out;
  std::vector<OperatingPoint> points;
  for (const char* slot : {"thermal", "ve"}) {
    for (OperatingPoint& p : campaign.PointsOf(dataset.LogsFor(slot), LogKind::kFired)) {
      if (p.mean.count("throttle_angle") == 0 || p.mean.count("brake_torque") == 0) continue;
      points.push_back(std::move(p));
    }
    if (!points.empty()) break;
  }
  std::vector<SteadyQuery> at_angle;
  for (const OperatingPoint& p : points) {
    SteadyQuery q;
    q.kind = SteadyQuery::Kind::kAtAngle;
    q.speed = p.mean.at("engine_speed");
    q.angle = p.mean.at("throttle_angle");
    q.inputs = InputsAt(fitted, p);
    at_angle.push_back(q);
  }
  auto closure_quantities = [](const MvemSignals<FitJet>& s, const FitJet& pm) {
    return std::vector<FitJet>{pm, s.engine_flow, s.brake_torque};
  };
  std::vector<double> model_values;
  DeltaMethodResult u_closure;
  if (options.uncertainty) {
    u_closure = SteadyDeltaMethod(params, at_angle, closure_quantities, &model_values);
  } else {
    for (const SteadyQuery& q : at_angle) {
      const SteadyPoint s = SolveSteady(fitted, q);
      model_values.insert(model_values.end(),
                          {s.ok ? s.manifold_pressure : NAN, s.ok ? s.signals.engine_flow : NAN,
                           s.ok ? s.signals.brake_torque : NAN});
    }
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const OperatingPoint& p = points[i];
    ClosurePoint c;
    c.line = p.first_line;
    c.speed_rpm = p.mean.at("engine_speed") * kRadPerSecToRpm;
    c.angle_deg = p.mean.at("throttle_angle") * kRadToDeg;
    c.measured_pm = p.mean.at("manifold_pressure") * 1e-3;
    c.measured_flow = MeanOr(p, "air_mass_flow", NAN);
    c.measured_torque = p.mean.at("brake_torque");
    c.model_pm = model_values[3 * i] * 1e-3;
    c.model_flow = model_values[3 * i + 1];
    c.model_torque = model_values[3 * i + 2];
    c.ok = std::isfinite(c.model_pm);
    if (!c.ok) c.why = "no steady state at this angle and speed";
    const double w = p.mean.at("engine_speed");
    const SteadyPoint at_load =
        SteadyStateAtBrakePower(fitted, w, c.measured_torque * w, InputsAt(fitted, p));
    c.load_ok = at_load.ok;
    if (at_load.ok) {
      c.load_angle_deg = at_load.angle * kRadToDeg;
      c.load_pm = at_load.manifold_pressure * 1e-3;
      c.load_flow = at_load.signals.engine_flow;
    }
    if (!u_closure.std.empty()) {
      c.pm_u95 = 1.96 * u_closure.std[3 * i] * 1e-3;
      c.flow_u95 = 1.96 * u_closure.std[3 * i + 1];
      c.torque_u95 = 1.96 * u_closure.std[3 * i + 2];
    }
    const double p0 = MeanOr(p, "ambient_pressure", params.engine.ambient_pressure);
    c.pressure_ratio = p.mean.at("manifold_pressure") / p0;
    c.throttle_pressure_ratio =
        p.mean.at("manifold_pressure") / MeanOr(p, "throttle_inlet_pressure", p0);
    result.closure_points.push_back(c);
  }
  std::vector<std::string> regions = {"all"};
  for (std::string& r : AssignRegions(&result.closure_points)) regions.push_back(std::move(r));
  struct Q {
    const char* name;
    double ClosurePoint::*measured;
    double ClosurePoint::*model;
    double ClosurePoint::*u95;  // null: none computed
    bool load_driven = false;
  };
  const Q qs[] = {{"manifold pressure", &ClosurePoint::measured_pm, &ClosurePoint::model_pm,
                   &ClosurePoint::pm_u95},
                  {"air mass flow", &ClosurePoint::measured_flow, &ClosurePoint::model_flow,
                   &ClosurePoint::flow_u95},
                  {"brake torque", &ClosurePoint::measured_torque, &ClosurePoint::model_torque,
                   &ClosurePoint::torque_u95},
                  {"load-driven: throttle angle", &ClosurePoint::angle_deg,
                   &ClosurePoint::load_angle_deg, nullptr, true},
                  {"load-driven: manifold pressure", &ClosurePoint::measured_pm,
                   &ClosurePoint::load_pm, nullptr, true},
                  {"load-driven: air mass flow", &ClosurePoint::measured_flow,
                   &ClosurePoint::load_flow, nullptr, true}};
  for (const Q& q : qs) {
    for (const std::string& region : regions) {
      std::vector<double> abs_err, u;
      double worst = 0.0;
      for (const ClosurePoint& c : result.closure_points) {
        if (!(q.load_driven ? c.load_ok : c.ok) || (region != "all" && c.region != region)) {
          continue;
        }
        const double m = c.*(q.measured);
        if (!std::isfinite(m) || m == 0.0) continue;
        const double e = (c.*(q.model) - m) / m * 100.0;
        abs_err.push_back(std::abs(e));
        if (q.u95 != nullptr && std::isfinite(c.*(q.u95))) {
          u.push_back(std::abs(c.*(q.u95) / m) * 100.0);
        }
        if (std::abs(e) > std::abs(worst)) worst = e;
      }
      if (abs_err.empty()) continue;
      result.closure.push_back({q.name, region, abs_err.size(), Quantile(abs_err, 0.5),
                                Quantile(abs_err, 0.95), worst, u.empty() ? NAN : Quantile(u, 0.5),
                                q.u95 != nullptr});
    }
  }
  const size_t failed =
      static_cast<size_t>(std::count_if(result.closure_points.begin(), result.closure_points.end(),
                                        [](const ClosurePoint& c) { return !c.ok; }));
  if (failed > 0) {
    result.notes.push_back(fmt::format("closure: no steady state for {} of {} points", failed,
                                       result.closure_points.size()));
  }
}

// The value of a table axis' signal at a closure point (SI), NaN for a signal it lacks.
double ClosureSignal(const ClosurePoint& c, const std::string& signal) {
  if (signal == "engine_speed") return c.speed_rpm / kRadPerSecToRpm;
  if (signal == "manifold_pressure") return c.measured_pm * 1e3;
  if (signal == "throttle_angle") return c.angle_deg / kRadToDeg;
  if (signal == "pressure_ratio") return c.throttle_pressure_ratio;
  return NAN;
}

}  // namespace

std::vector<std::string> OutsideGridNotes(const ParameterSet& params,
                                          const std::vector<ClosurePoint>& points,
                                          const std::string& model) {
  std::vector<std::string> notes;
  struct Axis {
    std::string signal;
    const std::vector<double>* nodes;
  };
  for (const auto& [name, slot] : params.slots) {
    std::vector<Axis> axes;
    if (!slot.grid.empty()) {
      axes = {{"engine_speed", &slot.grid.speed}, {"manifold_pressure", &slot.grid.pressure}};
    } else if (!slot.table.empty()) {
      axes.push_back({slot.table.x, &slot.table.x_nodes});
      if (!slot.table.y.empty()) axes.push_back({slot.table.y, &slot.table.y_nodes});
    }
    if (axes.empty()) continue;
    size_t outside = 0;
    for (const ClosurePoint& c : points) {
      bool out = false;
      for (const Axis& a : axes) {
        const double v = ClosureSignal(c, a.signal);
        const double lo = a.nodes->front(), hi = a.nodes->back();
        const double tol = 1e-3 * std::max(std::abs(lo), std::abs(hi));
        out = out || v < lo - tol || v > hi + tol;
      }
      outside += out ? 1 : 0;
    }
    if (outside == 0) continue;
    std::string range;
    for (const Axis& a : axes) {
      // Shown in the units of the logs' canonical headers.
      const double to = a.signal == "engine_speed"        ? kRadPerSecToRpm
                        : a.signal == "manifold_pressure" ? 1e-3
                        : a.signal == "throttle_angle"    ? kRadToDeg
                                                          : 1.0;
      const char* unit = a.signal == "engine_speed"        ? " rpm"
                         : a.signal == "manifold_pressure" ? " kPa"
                         : a.signal == "throttle_angle"    ? " deg"
                                                           : "";
      range += fmt::format("{}{} {:.4g}-{:.4g}{}", range.empty() ? "" : " x ", a.signal,
                           a.nodes->front() * to, a.nodes->back() * to, unit);
    }
    notes.push_back(fmt::format(
        "{}: {} of {} closure points lie outside the {} slot's grid ({}), where it holds its "
        "edge value",
        model, outside, points.size(), name, range));
  }
  return notes;
}

std::vector<std::string> AssignRegions(std::vector<ClosurePoint>* points) {
  if (points->empty()) return {};
  double lo = points->front().speed_rpm, hi = lo;
  for (const ClosurePoint& c : *points) {
    lo = std::min(lo, c.speed_rpm);
    hi = std::max(hi, c.speed_rpm);
  }
  const double edges[4] = {lo, lo + (hi - lo) / 3.0, lo + 2.0 * (hi - lo) / 3.0, hi};
  const char* const bands[3] = {"low speed", "mid speed", "high speed"};
  const char* const loads[3] = {"part load", "high load", "boost"};
  auto r100 = [](double rpm) { return 100.0 * std::round(rpm / 100.0); };
  std::vector<bool> present(9, false);
  for (ClosurePoint& c : *points) {
    const int band = c.speed_rpm < edges[1] ? 0 : c.speed_rpm < edges[2] ? 1 : 2;
    const int load = c.pressure_ratio < 0.6 ? 0 : c.pressure_ratio <= 1.05 ? 1 : 2;
    present[static_cast<size_t>(3 * band + load)] = true;
    c.region = fmt::format("{} ({:.0f}-{:.0f} rpm), {}", bands[band], r100(edges[band]),
                           r100(edges[band + 1]), loads[load]);
  }
  // Low to high speed, then part load, high load, boost.
  std::vector<std::string> regions;
  for (int band = 0; band < 3; ++band) {
    for (int load = 0; load < 3; ++load) {
      if (!present[static_cast<size_t>(3 * band + load)]) continue;
      regions.push_back(fmt::format("{} ({:.0f}-{:.0f} rpm), {}", bands[band], r100(edges[band]),
                                    r100(edges[band + 1]), loads[load]));
    }
  }
  return regions;
}

ValidationResult Validate(const ParameterSet& params, const ParameterSet& reference,
                          const Campaign& campaign, const ValidationOptions& options) {
  const Dataset& dataset = campaign.dataset();
  ValidationResult result;
  const Mvem fitted = Mvem::FromParameterSet(params);
  // The reference model takes the parameter set's dynamics (manifold volume, inertia), so
  // the two differ by the static sub-models only.
  std::optional<Mvem> table;
  if (!reference.slots.empty()) {
    table = Mvem::FromParameterSet(reference);
    table->set_manifold_volume(fitted.manifold_volume());
    table->set_inertia(fitted.inertia());
  }
  for (const auto& [name, slot] : params.slots) {
    if (!slot.undetermined.empty()) {
      result.notes.push_back(fmt::format(
          "{}: {} of {} parameters have no standard error (the fit is rank deficient); every "
          "+/- of a value that depends on them reads \"not determined\", not a number",
          name, slot.undetermined.size(), slot.values.size()));
    }
  }

  if (params.has("load")) {
    AddTable61(params, fitted, table ? &*table : nullptr, dataset, options, &result);
    AddTransientErrors(options, &result);
  } else {
    result.notes.push_back(
        "table 6.1 and figures 6.1-6.6 not computed: no log feeds the load slot, so the "
        "chapter-6 scenarios (a PI speed controller against the dyno's road load) cannot be "
        "driven");
  }
  AddReplays(fitted, dataset, options, &result);
  AddClosure(params, fitted, campaign, options, &result);
  for (const ParameterSet* set : {&params, &reference}) {
    for (std::string& note : OutsideGridNotes(*set, result.closure_points,
                                              set == &params ? "fitted model" : "lookup-table model")) {
      result.notes.push_back(std::move(note));
    }
  }
  return result;
}

std::vector<TransientError> TransientErrors(const std::string& name, const DynoLog& run,
                                            const Trace& simulation, double time_offset) {
  struct Q {
    const char* quantity;
    const char* unit;
    const char* column;  // the log's, and the trace's (TraceValueOf)
    double scale;        // SI -> unit
  };
  static const Q qs[] = {{"manifold pressure", "kPa", "manifold_pressure", 1e-3},
                         {"engine speed", "rpm", "engine_speed", kRadPerSecToRpm},
                         {"throttle angle", "deg", "throttle_angle", kRadToDeg},
                         {"throttle air mass flow", "kg/s", "air_mass_flow", 1.0},
                         {"brake torque", "N*m", "brake_torque", 1.0}};
  std::vector<TransientError> out;
  if (simulation.samples.empty()) return out;
  const Column& t = run.at("time");
  const double end = simulation.samples.back().time;
  for (const Q& q : qs) {
    if (!run.has(q.column)) continue;
    const Column& v = run.at(q.column);
    const TraceGetter get = TraceValueOf(q.column);
    TransientError e{name, q.quantity, q.unit, 0, 0.0, 0.0, 0.0};
    double sum2 = 0.0, mean = 0.0;
    for (size_t i = 0; i < t.size(); ++i) {
      const double ts = t[i] - time_offset;
      if (ts < 1.0 || ts > end + 1e-9) continue;
      const double d = (get(simulation.At(ts)) - v[i]) * q.scale;
      sum2 += d * d;
      mean += v[i] * q.scale;
      e.max_abs = std::max(e.max_abs, std::abs(d));
      ++e.samples;
    }
    if (e.samples == 0) continue;
    e.rms = std::sqrt(sum2 / static_cast<double>(e.samples));
    e.rms_pct = 100.0 * e.rms / std::abs(mean / static_cast<double>(e.samples));
    out.push_back(e);
  }
  return out;
}

ReplayResult ReplayRun(const Mvem& fitted, const DynoLog& run, ReplayMode mode,
                       const std::string& name, const SimulationOptions& simulation) {
  ReplayResult r;
  r.name = name;
  r.mode = mode;
  r.run = &run;
  Scenario s = ReplayScenario(run, mode, name);
  // Samples at the log's own rate (its median step), at most 20000 of them.
  const Column& t = run.at("time");
  std::vector<double> dt;
  for (size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  s.output_interval = std::max(Quantile(dt, 0.5), s.end_time / 20000.0);
  SimulationOptions o = simulation;
  o.record = true;
  r.simulation = Simulate(fitted, s, o);
  ThrowIfStalled(r.simulation);  // a replay that stops short is no replay
  r.errors = TransientErrors(name, run, r.simulation, t.front());
  // An input of the replay is not a result: the throttle angle in open loop, the speed when
  // the measured speed itself is the setpoint.
  std::vector<std::string> inputs;
  if (mode != ReplayMode::kSpeed) inputs.push_back("throttle angle");
  if (mode == ReplayMode::kDyno || (mode == ReplayMode::kSpeed && !run.has("speed_setpoint"))) {
    inputs.push_back("engine speed");
  }
  r.errors.erase(std::remove_if(r.errors.begin(), r.errors.end(),
                                [&](const TransientError& e) {
                                  return std::find(inputs.begin(), inputs.end(), e.quantity) !=
                                         inputs.end();
                                }),
                 r.errors.end());
  return r;
}

void AddReplay(const Mvem& fitted, const DynoLog& run, ReplayMode mode, const std::string& name,
               const SimulationOptions& simulation, ValidationResult* result) {
  result->replays.push_back(ReplayRun(fitted, run, mode, name, simulation));
  const std::vector<TransientError>& e = result->replays.back().errors;
  result->transient.insert(result->transient.end(), e.begin(), e.end());
}

std::string ScenarioNameOf(const DynoLog& log) {
  for (const std::string& m : log.metadata) {
    const size_t at = m.find("scenario:");
    if (at == std::string::npos) continue;
    std::string name = m.substr(at + 9);
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(" \r") + 1);
    return name;
  }
  return "";
}

const DynoLog* MeasuredRunFor(const Dataset& dataset, const std::string& scenario_name) {
  const auto it = dataset.by_slot.find("validation");
  if (it == dataset.by_slot.end()) return nullptr;
  for (size_t i : it->second) {
    const DynoLog& log = dataset.logs[i];
    if (ScenarioNameOf(log) == scenario_name && log.has("time")) return &log;
  }
  return nullptr;
}

}  // namespace mvemcal
