// Closure: the fitted model's steady states at the measured steady points against what was
// measured, by region of the map; the points outside a map's or table's grid.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/steady_state.h"
#include "model/common/quantile.h"
#include "validation/validation.h"
#include "validation/validation_steps.h"

namespace mvemcal {
namespace {

// The point's logged inputs (a boosted engine's throttle inlet and exhaust among them).
MvemInputs InputsAt(const Mvem& m, const OperatingPoint& p) {
  return InputsFrom(m.engine().ambient_pressure, m.engine().ambient_temperature,
                    [&p](const char* q) { return MeanOr(p, q, NAN); });
}

// The campaign's fired steady points with a throttle angle and a brake torque: the thermal
// slot's logs', else the ve slot's.
std::vector<OperatingPoint> ClosureOperatingPoints(const Campaign& campaign) {
  const Dataset& dataset = campaign.dataset();
  std::vector<OperatingPoint> points;
  for (const char* slot : {"thermal", "ve"}) {
    for (OperatingPoint& p : campaign.PointsOf(dataset.LogsFor(slot), LogKind::kFired)) {
      if (p.mean.count("throttle_angle") == 0 || p.mean.count("brake_torque") == 0) continue;
      points.push_back(std::move(p));
    }
    if (!points.empty()) break;
  }
  return points;
}

// The fitted model's steady state at each point's throttle angle and speed: its manifold
// pressure, engine flow and brake torque, three values a point (NaN where it has none); with
// options.uncertainty their delta-method standard deviations in `u`.
std::vector<double> AngleDrivenValues(const ParameterSet& params, const Mvem& fitted,
                                      const std::vector<OperatingPoint>& points,
                                      const ValidationOptions& options, DeltaMethodResult* u) {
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
  if (options.uncertainty) {
    *u = SteadyDeltaMethod(params, at_angle, closure_quantities, &model_values);
  } else {
    for (const SteadyQuery& q : at_angle) {
      const SteadyPoint s = SolveSteady(fitted, q);
      model_values.insert(model_values.end(),
                          {s.ok ? s.manifold_pressure : NAN, s.ok ? s.signals.engine_flow : NAN,
                           s.ok ? s.signals.brake_torque : NAN});
    }
  }
  return model_values;
}

// Closure point i: measured, angle-driven (AngleDrivenValues' and their +/-) and load-driven
// (the fitted model's steady state at the measured speed and brake power).
ClosurePoint MakeClosurePoint(const ParameterSet& params, const Mvem& fitted,
                              const OperatingPoint& p, size_t i,
                              const std::vector<double>& model_values,
                              const DeltaMethodResult& u_closure) {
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
  return c;
}

// The closure's summaries, quantity by quantity and region by region ("all" first), and a
// note of the points without a steady state.
void AddClosureSummaries(const std::vector<std::string>& regions, ValidationResult* result_out) {
  ValidationResult& result = *result_out;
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

namespace validation {

void AddClosure(const ParameterSet& params, const Mvem& fitted, const Campaign& campaign,
                const ValidationOptions& options, ValidationResult* result_out) {
  ValidationResult& result = *result_out;
  const std::vector<OperatingPoint> points = ClosureOperatingPoints(campaign);
  DeltaMethodResult u_closure;
  const std::vector<double> model_values =
      AngleDrivenValues(params, fitted, points, options, &u_closure);
  for (size_t i = 0; i < points.size(); ++i) {
    result.closure_points.push_back(
        MakeClosurePoint(params, fitted, points[i], i, model_values, u_closure));
  }
  std::vector<std::string> regions = {"all"};
  for (std::string& r : AssignRegions(&result.closure_points)) regions.push_back(std::move(r));
  AddClosureSummaries(regions, &result);
}

}  // namespace validation

}  // namespace mvemcal
