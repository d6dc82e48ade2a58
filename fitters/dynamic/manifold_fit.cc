#include "fitters/dynamic/manifold_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <optional>

#include "fitters/core/least_squares.h"
#include "fitters/dynamic/one_parameter.h"
#include "model/common/demand.h"
#include "model/common/error.h"
#include "model/common/quantile.h"
#include "model/tables/lookup_table.h"

namespace mvemcal {

namespace {

// "the FIT fit needs Q in the log", of the log's file, for the first of `needed` it lacks.
std::optional<InputError> Lacked(const DynoLog& log, std::initializer_list<const char*> needed,
                                  const char* fit) {
  for (const char* q : needed) {
    if (!log.has(q)) {
      return InputError(log.path, 0, 0, fmt::format("the {} fit needs {} in the log", fit, q));
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<InputError> WhyNoManifoldFit(const DynoLog& log) {
  return Lacked(log, {"time", "throttle_angle", "engine_speed", "manifold_pressure"}, "manifold");
}

std::optional<InputError> WhyNoCrankshaftFit(const DynoLog& log) {
  return Lacked(log, {"time", "engine_speed", "brake_torque", "load_power"}, "crankshaft");
}

std::vector<double> SimulateManifoldPressure(const DynoLog& log, const Mvem& model, double volume) {
  if (std::optional<InputError> why = WhyNoManifoldFit(log)) throw *why;
  const Column& t = log.at("time");
  const Column& phi = log.at("throttle_angle");
  const Column& n = log.at("engine_speed");
  const Column& pm = log.at("manifold_pressure");
  const bool has_tm = log.has("manifold_temperature");
  const double tm0 = model.engine().manifold_temperature;
  const int rows = static_cast<int>(t.size());
  // The inputs the log has (kInputQuantities), time-varying: a boosted engine's inlet
  // pressure follows the turbocharger; the others at their defaults, the engine's ambient.
  const MvemInputs u = InputsFrom(model.engine().ambient_pressure,
                                  model.engine().ambient_temperature,
                                  [](const char*) { return NAN; });
  std::vector<std::pair<const Column*, double MvemInputs::*>> logged;
  for (const InputQuantity& q : kInputQuantities) {
    if (log.has(q.quantity)) logged.emplace_back(&log.at(q.quantity), q.member);
  }
  const double r = model.engine().gas_constant;
  const Constants& c = model.constants();
  auto at = [&](const Column& col, double time) {
    return Interpolate1D(t.data(), rows, col.data(), time);
  };
  using State = std::array<double, 1>;
  auto rhs = [&](const State& x, State& dx, double time) {
    const double p = x[0] * 1e3;
    const double angle = at(phi, time), speed = at(n, time);
    const double tm = has_tm ? at(log.at("manifold_temperature"), time) : tm0;
    MvemInputs ut = u;
    for (const auto& [column, member] : logged) ut.*member = at(*column, time);
    double sig[kSimSignals] = {};
    sig[static_cast<int>(SimSignal::kEngineSpeed)] = speed;
    sig[static_cast<int>(SimSignal::kManifoldPressure)] = p;
    sig[static_cast<int>(SimSignal::kManifoldTemperature)] = tm;
    sig[static_cast<int>(SimSignal::kLambda)] = ut.lambda;
    sig[static_cast<int>(SimSignal::kAmbientPressure)] = ut.ambient_pressure;
    sig[static_cast<int>(SimSignal::kAmbientTemperature)] = ut.ambient_temperature;
    sig[static_cast<int>(SimSignal::kThrottleInletPressure)] = ut.inlet_pressure();
    sig[static_cast<int>(SimSignal::kThrottleInletTemperature)] = ut.inlet_temperature();
    sig[static_cast<int>(SimSignal::kExhaustPressure)] = ut.back_pressure();
    const double eta_v = model.ve()(c, sig);
    const double me = eta_v * c.cylinders * c.DisplacementPerCylinder() * speed * kRadPerSecToRpm *
                      p / (120.0 * r * tm);
    dx[0] = 1e-3 * r * tm / volume * (model.ThrottleFlow(angle, p, ut) - me);
  };
  namespace odeint = boost::numeric::odeint;
  State x = {pm[0] * 1e-3};
  std::vector<double> out;
  out.reserve(t.size());
  std::vector<double> times(t.begin(), t.end());
  odeint::integrate_times(
      odeint::make_dense_output(1e-7, 1e-7, odeint::runge_kutta_dopri5<State>()), rhs, x,
      times.begin(), times.end(), 1e-3, [&](const State& s, double) { out.push_back(s[0] * 1e3); });
  return out;
}

FitResult FitManifoldVolume(const std::vector<DynoLog>& logs, const Mvem& model) {
  MVEMCAL_DEMAND(!logs.empty());
  if (model.throttle().kind == ThrottleSubmodel::Kind::kAbsent || model.ve().empty()) {
    return NotFitted(
        "the manifold fit integrates the fitted throttle and ve: the parameter set lacks " +
        std::string(model.ve().empty() ? "its ve slot" : "its throttle slot"));
  }
  for (const DynoLog& log : logs) {
    if (std::optional<InputError> why = WhyNoManifoldFit(log)) return NotFitted(*why);
  }
  // Every log integrated from its own first sample, the residuals of all of them together.
  auto residuals = [&](double v) {
    std::vector<double> r;
    for (const DynoLog& log : logs) {
      const std::vector<double> sim = SimulateManifoldPressure(log, model, v);
      const Column& pm = log.at("manifold_pressure");
      for (size_t i = 0; i < sim.size(); ++i) r.push_back((pm[i] - sim[i]) * 1e-3);
    }
    return Eigen::VectorXd(
        Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())));
  };
  std::vector<double> observed;
  for (const DynoLog& log : logs) {
    for (double p : log.at("manifold_pressure")) observed.push_back(p * 1e-3);
  }
  FitResult result =
      FitOneParameter(residuals, observed, {"manifold_volume", "m^3", 0.004, 1e-4, 0.05, false});
  result.slot = "manifold";
  result.form_id = "manifold.isothermal";
  result.solver_summary = fmt::format(
      "Brent on log V over [0.1 L, 50 L]: RSS {:.4g} kPa^2 at {:.4g} L over {} log{}; throttle "
      "{}, ve {}",
      result.stats.rss, result.params[0].value * 1e3, logs.size(), logs.size() == 1 ? "" : "s",
      model.throttle().id, model.ve().id());
  for (double& e : result.residuals) e *= 1e3;  // Pa
  for (const DynoLog& log : logs) {
    if (std::ifstream(log.path).good()) result.inputs.push_back({log.path, Sha256OfFile(log.path)});
  }
  result.warnings.push_back("residuals and RMSE in kPa of manifold pressure");
  return result;
}

FitResult FitManifoldVolume(const DynoLog& log, const Mvem& model) {
  return FitManifoldVolume(std::vector<DynoLog>{log}, model);
}

// The crankshaft: I dw/dt = T_b - P_load / w (4.76). Integrating it open loop over a whole
// log would turn any small bias of the measured torques into a drift of the speed, so the
// balance is taken window by window: over windows of 0.5 s, the measured change of speed
// against the integral of (T_b - P_load / w) (trapezoids on the measured signals),
//   dw_k = x_k / I + c L,
// a straight line whose slope is 1 / I and whose intercept absorbs a constant torque bias
// (c = bias / I). Ordinary least squares, then I = 1 / slope by the delta method.
namespace {

// T_b - P_load / w + bias at every sample of a load-step log.
std::vector<double> NetTorque(const DynoLog& log, double bias) {
  if (std::optional<InputError> why = WhyNoCrankshaftFit(log)) throw *why;
  const Column& w = log.at("engine_speed");
  const Column& tq = log.at("brake_torque");
  const Column& load = log.at("load_power");
  std::vector<double> net(w.size());
  for (size_t i = 0; i < w.size(); ++i) net[i] = tq[i] - load[i] / std::max(w[i], 1.0) + bias;
  return net;
}

// A step of the net torque between two samples (a load step of the dyno, a torque step)
// leaves the integral over that interval undetermined by the data (the trapezoid puts the
// jump halfway): a change larger than ten times the median sample-to-sample change and 10 %
// of the net torque's range is one.
double NetTorqueJump(const std::vector<double>& net) {
  if (net.size() < 2) return INFINITY;
  std::vector<double> change(net.size() - 1);
  for (size_t i = 1; i < net.size(); ++i) change[i - 1] = std::abs(net[i] - net[i - 1]);
  const auto [lo, hi] = std::minmax_element(net.begin(), net.end());
  const double range = *hi - *lo;
  return std::max(10.0 * Quantile(std::move(change), 0.5), 0.1 * range);
}

// The windows of one log: x the integral of the net torque, y the speed change; windows
// holding a torque step counted in *jumps.
void CrankshaftWindows(const DynoLog& log, double window, std::vector<double>* x,
                       std::vector<double>* y, size_t* jumps) {
  const std::vector<double> net = NetTorque(log, 0.0);  // checks the columns
  const Column& t = log.at("time");
  const Column& w = log.at("engine_speed");
  // Windows do not share a sample: consecutive speed changes sharing an endpoint would have
  // errors correlated at -1/2 (their sum telescopes), and OLS would overstate the error of
  // the slope (coverage 100 % instead of 95 % in the test). Windows holding a step of the net
  // torque (NetTorqueJump) are left out (a bias of 1 % in I on the test's synthetic steps
  // otherwise).
  const double jump = NetTorqueJump(net);
  size_t start = 0;
  double integral = 0.0;
  bool has_jump = false;
  for (size_t i = 1; i < t.size(); ++i) {
    if (i == start) continue;
    integral += 0.5 * (net[i - 1] + net[i]) * (t[i] - t[i - 1]);
    has_jump = has_jump || std::abs(net[i] - net[i - 1]) > jump;
    if (t[i] - t[start] >= window - 1e-9) {
      if (has_jump) {
        ++*jumps;
      } else {
        x->push_back(integral);
        y->push_back(w[i] - w[start]);
      }
      start = i + 1;
      integral = 0.0;
      has_jump = false;
    }
  }
}

}  // namespace

std::vector<double> IntegrateCrankshaftSpeed(const DynoLog& log, double inertia, double bias) {
  const std::vector<double> net = NetTorque(log, bias);
  const double jump = NetTorqueJump(net);
  const Column& t = log.at("time");
  const Column& w = log.at("engine_speed");
  std::vector<double> out;
  if (t.size() == 0) return out;
  out.push_back(w[0]);
  for (size_t i = 1; i < t.size(); ++i) {
    // Across a step of the net torque the data do not give the integral: the fit leaves such
    // windows out, and the integration restarts from the measured speed after it.
    out.push_back(std::abs(net[i] - net[i - 1]) > jump
                      ? w[i]
                      : out.back() + 0.5 * (net[i - 1] + net[i]) * (t[i] - t[i - 1]) / inertia);
  }
  return out;
}

FitResult FitCrankshaftInertia(const DynoLog& log) {
  return FitCrankshaftInertia(std::vector<DynoLog>{log});
}

FitResult FitCrankshaftInertia(const std::vector<DynoLog>& logs) {
  MVEMCAL_DEMAND(!logs.empty());
  for (const DynoLog& log : logs) {
    if (std::optional<InputError> why = WhyNoCrankshaftFit(log)) return NotFitted(*why);
  }
  constexpr double kWindow = 0.5;
  std::vector<double> x, y;
  size_t jumps = 0;
  for (const DynoLog& log : logs) CrankshaftWindows(log, kWindow, &x, &y, &jumps);
  const DynoLog& log = logs.front();  // for messages
  const Eigen::Index n = static_cast<Eigen::Index>(x.size());
  if (n < 4) {
    return NotFitted(InputError(log.path, 0, 0, "the crankshaft fit needs at least 2 s of log"));
  }
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd Y(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    X(k, 0) = x[static_cast<size_t>(k)];
    X(k, 1) = 1.0;
    Y(k) = y[static_cast<size_t>(k)];
  }
  const Eigen::VectorXd beta = X.colPivHouseholderQr().solve(Y);
  const Eigen::VectorXd r = Y - X * beta;
  const double dof = static_cast<double>(n) - 2.0;
  const double s2 = r.squaredNorm() / dof;
  const Eigen::Matrix2d cov_beta = s2 * (X.transpose() * X).inverse();
  const double slope = beta(0);
  if (!(slope > 0.0)) {
    return NotFitted(InputError(
        log.path, 0, 0, "the speed does not follow the torque balance (slope <= 0): no load steps?"));
  }
  const double inertia = 1.0 / slope, bias = beta(1) * inertia / kWindow;
  // Delta method: (I, b) = (1/s, c I / L).
  Eigen::Matrix2d G;
  G << -1.0 / (slope * slope), 0.0, -beta(1) / (slope * slope) / kWindow, inertia / kWindow;
  const Eigen::MatrixXd cov = G * cov_beta * G.transpose();
  const std::vector<ParameterSpec> specs = {
      {"inertia", "kg*m^2", inertia, 0.0, INFINITY, false},
      {"torque_bias", "N*m", bias, -INFINITY, INFINITY, false}};
  FitResult result;
  FillParameterTable(specs, {inertia, bias}, cov, true, dof, &result);
  FitStatistics& st = result.stats;
  st.n = static_cast<size_t>(n);
  st.k = 2;
  st.rss = r.squaredNorm();
  st.s2 = s2;
  st.rmse = std::sqrt(st.rss / static_cast<double>(n));
  const double mean = Y.mean();
  const double tss = (Y.array() - mean).square().sum();
  st.r2 = tss > 0 ? 1.0 - st.rss / tss : NAN;
  const double nn = static_cast<double>(n);
  st.aicc = nn * std::log(std::max(st.rss, 1e-300) / nn) + 4.0 + 12.0 / (nn - 3.0);
  st.bic = nn * std::log(std::max(st.rss, 1e-300) / nn) + 2.0 * std::log(nn);
  result.rank = 2;
  result.slot = "rotational";
  result.form_id = "rotational.crankshaft";
  result.termination = FitTermination::kConverged;
  WarnIfWorseThanConstant(&result);
  result.solver_summary = fmt::format(
      "least squares over {} windows of {:g} s from {} log{}: speed change against the integral "
      "of T_b - P_load / w; {} windows with a torque step between samples left out",
      n, kWindow, logs.size(), logs.size() == 1 ? "" : "s", jumps);
  result.residuals.assign(r.data(), r.data() + r.size());
  for (const DynoLog& l : logs) {
    if (std::ifstream(l.path).good()) result.inputs.push_back({l.path, Sha256OfFile(l.path)});
  }
  result.warnings.push_back("residuals and RMSE in rad/s of speed change per window");
  return result;
}

}  // namespace mvemcal
