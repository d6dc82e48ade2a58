#include "sim/steady_state.h"

#include <fmt/format.h>

#include <array>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace mvemcal {
namespace {

// The root of f on [lo, hi] (f(lo), f(hi) of opposite signs) to full double precision.
bool Root(const std::function<double(double)>& f, double lo, double hi, double* x) {
  const double flo = f(lo), fhi = f(hi);
  if (!std::isfinite(flo) || !std::isfinite(fhi)) return false;
  if (flo == 0.0) return *x = lo, true;
  if (fhi == 0.0) return *x = hi, true;
  if ((flo < 0) == (fhi < 0)) return false;
  boost::uintmax_t iterations = 200;
  const auto r = boost::math::tools::toms748_solve(
      f, lo, hi, flo, fhi, boost::math::tools::eps_tolerance<double>(52), iterations);
  *x = 0.5 * (r.first + r.second);
  return true;
}

}  // namespace

SteadyPoint SteadyStateAtAngle(const Mvem& model, double speed, double angle,
                               const MvemInputs& inputs) {
  SteadyPoint p;
  p.speed = speed;
  p.angle = angle;
  const double p0 = inputs.inlet_pressure();
  auto balance = [&](double pm) {
    const MvemSignals<double> s = SignalsAt(model, speed, angle, pm, inputs);
    return s.throttle_flow - s.engine_flow;
  };
  double pm = 0.0;
  if (!Root(balance, 1e-3 * p0, p0, &pm)) {
    p.why =
        fmt::format("no manifold pressure in (0, P0] balances the flows at {:.4g} deg, {:.5g} rpm",
                    angle * kRadToDeg, speed * kRadPerSecToRpm);
    return p;
  }
  p.manifold_pressure = pm;
  p.signals = SignalsAt(model, speed, angle, pm, inputs);
  p.ok = true;
  return p;
}

namespace {

// The steady state at speed whose brake power meets `demand` (the dyno load, or a measured
// brake power): the lowest such Pm, then the throttle angle that passes its flow.
SteadyPoint SteadyStateCarrying(const Mvem& model, double speed, const MvemInputs& inputs,
                                const std::function<double(const MvemSignals<double>&)>& demand) {
  SteadyPoint p;
  p.speed = speed;
  const double p0 = inputs.inlet_pressure();
  const double open = model.constants().open_angle;
  const double closed = model.constants().closed_angle;
  // Brake power minus the demand at Pm (the engine side does not depend on the throttle).
  auto surplus = [&](double pm) {
    const MvemSignals<double> s = SignalsAt(model, speed, open, pm, inputs);
    return s.brake_power - demand(s);
  };
  // The lowest manifold pressure that carries the load (brake power minus load need not be
  // monotone in Pm: a scan finds the first sign change, then TOMS 748 its root, so small
  // changes of the parameters never jump to another root).
  double pm = NAN;
  constexpr int kPmScan = 64;
  double pm_lo = 1e-3 * p0, f_lo = surplus(pm_lo);
  for (int i = 1; i <= kPmScan; ++i) {
    const double pm_hi = 1e-3 * p0 + (0.999 - 1e-3) * p0 * i / kPmScan;
    const double f_hi = surplus(pm_hi);
    if (f_lo <= 0.0 && f_hi >= 0.0 && Root(surplus, pm_lo, pm_hi, &pm)) break;
    pm_lo = pm_hi;
    f_lo = f_hi;
  }
  if (std::isnan(pm)) {
    p.why = fmt::format("the engine cannot carry the load at {:.5g} rpm below ambient pressure",
                        speed * kRadPerSecToRpm);
    return p;
  }
  const MvemSignals<double> engine_side = SignalsAt(model, speed, open, pm, inputs);
  auto passes = [&](double angle) {
    return model.ThrottleFlow(angle, pm, inputs) - engine_side.engine_flow;
  };
  // The first sign change from closed upwards (a PID opening from closed stops there).
  constexpr int kScan = 166;
  double lo = closed, angle = NAN;
  for (int i = 1; i <= kScan; ++i) {
    const double hi = closed + (open - closed) * i / kScan;
    if (passes(lo) <= 0.0 && passes(hi) >= 0.0) {
      if (Root(passes, lo, hi, &angle)) break;
    }
    lo = hi;
  }
  if (std::isnan(angle)) {
    p.why = fmt::format("no throttle angle passes {:.4g} kg/s at {:.4g} kPa",
                        engine_side.engine_flow, pm * 1e-3);
    return p;
  }
  p.angle = angle;
  p.manifold_pressure = pm;
  p.signals = SignalsAt(model, speed, angle, pm, inputs);
  p.ok = true;
  return p;
}

}  // namespace

SteadyPoint SolveSteady(const Mvem& model, const SteadyQuery& q) {
  switch (q.kind) {
    case SteadyQuery::Kind::kAtAngle:
      return SteadyStateAtAngle(model, q.speed, q.angle, q.inputs);
    case SteadyQuery::Kind::kAtLoad:
      return SteadyStateAtLoad(model, q.speed, q.inputs);
    case SteadyQuery::Kind::kAtBrakePower:
      return SteadyStateAtBrakePower(model, q.speed, q.brake_power, q.inputs);
  }
  throw std::logic_error("SolveSteady: unknown kind");
}

std::vector<FitJet> SteadySensitivity(const Mvem& seeded, const SteadyQuery& query,
                                      const SteadyPoint& point, const SteadyQuantitiesJet& q) {
  constexpr int kPmDirection = kSteadySeeds, kAngleDirection = kSteadySeeds + 1;
  const FitJet pm(point.manifold_pressure, kPmDirection);
  MvemSignals<FitJet> s = SignalsAt(seeded, point.speed, point.angle, pm, query.inputs);
  // The solved unknowns' derivatives: d = -(dF/dz)^-1 dF/dparameters, triangular.
  std::array<double, kSteadySeeds> d_pm{}, d_angle{};
  if (query.kind == SteadyQuery::Kind::kAtAngle) {
    const FitJet balance = s.throttle_flow - s.engine_flow;
    for (int k = 0; k < kSteadySeeds; ++k) d_pm[k] = -balance.v[k] / balance.v[kPmDirection];
  } else {
    const FitJet angle(point.angle, kAngleDirection);
    s.throttle_flow = seeded.ThrottleFlow(angle, pm, query.inputs);
    s.throttle_angle = angle;
    const FitJet surplus =
        s.brake_power -
        (query.kind == SteadyQuery::Kind::kAtLoad ? s.load_power : FitJet(query.brake_power));
    const FitJet passes = s.throttle_flow - s.engine_flow;
    for (int k = 0; k < kSteadySeeds; ++k) {
      d_pm[k] = -surplus.v[k] / surplus.v[kPmDirection];
      d_angle[k] = -(passes.v[k] + passes.v[kPmDirection] * d_pm[k]) / passes.v[kAngleDirection];
    }
  }
  std::vector<FitJet> out = q(s, pm);
  for (FitJet& y : out) {
    for (int k = 0; k < kSteadySeeds; ++k) {
      y.v[k] += y.v[kPmDirection] * d_pm[k] + y.v[kAngleDirection] * d_angle[k];
    }
    y.v[kPmDirection] = y.v[kAngleDirection] = 0.0;
  }
  return out;
}

SteadyPoint SteadyStateAtLoad(const Mvem& model, double speed, const MvemInputs& inputs) {
  return SteadyStateCarrying(model, speed, inputs,
                             [](const MvemSignals<double>& s) { return s.load_power; });
}

SteadyPoint SteadyStateAtBrakePower(const Mvem& model, double speed, double brake_power,
                                    const MvemInputs& inputs) {
  return SteadyStateCarrying(model, speed, inputs,
                             [brake_power](const MvemSignals<double>&) { return brake_power; });
}

}  // namespace mvemcal
