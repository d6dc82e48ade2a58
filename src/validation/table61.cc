// Table 6.1: the steady end of each scenario phase, the fitted model against the measured run
// or the lookup-table model; and the scenarios' transient errors.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "model/common/quantile.h"
#include "validation/validation.h"
#include "validation/validation_steps.h"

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

template <typename T>
std::vector<T> Quantities(const MvemSignals<T>& s, const T& pm) {
  return {s.throttle_flow,      s.eta_v,   s.eta_i,
          s.brake_power * 1e-3, pm * 1e-3, s.throttle_angle * kRadToDeg,
          s.brake_torque};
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

std::vector<FitJet> Table61QuantitiesJet(const MvemSignals<FitJet>& s, const FitJet& pm) {
  return Quantities(s, pm);
}

std::vector<double> SteadyQuantities(const Mvem& model, double speed, const MvemInputs& inputs) {
  const SteadyPoint p = SteadyStateAtLoad(model, speed, inputs);
  if (!p.ok) return std::vector<double>(Table61Quantities().size(), NAN);
  return Quantities(p.signals, p.manifold_pressure);
}

namespace validation {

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

void AddTransientErrors(const ValidationOptions& options, ValidationResult* result_out) {
  ValidationResult& result = *result_out;
  for (size_t k = 0; k < options.scenarios.size(); ++k) {
    if (result.measured[k] == nullptr) continue;
    const std::vector<TransientError> e =
        TransientErrors(options.scenarios[k].name, *result.measured[k], result.simulation[k], 0.0);
    result.transient.insert(result.transient.end(), e.begin(), e.end());
  }
}

}  // namespace validation

}  // namespace mvemcal
