#include "fitters/dynamic/manifold_fit.h"

#include <fmt/format.h>

#include <boost/math/tools/minima.hpp>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <fstream>

#include "common/error.h"
#include "fitters/core/least_squares.h"
#include "tables/lookup_table.h"

namespace mvemcal {

std::vector<double> SimulateManifoldPressure(const DynoLog& log, const Mvem& model, double volume) {
  for (const char* q : {"time", "throttle_angle", "engine_speed", "manifold_pressure"}) {
    if (!log.has(q)) {
      throw InputError(log.path, 0, 0, fmt::format("the manifold fit needs {} in the log", q));
    }
  }
  const Column& t = log.at("time");
  const Column& phi = log.at("throttle_angle");
  const Column& n = log.at("engine_speed");
  const Column& pm = log.at("manifold_pressure");
  const bool has_tm = log.has("manifold_temperature");
  const double tm0 = model.engine().manifold_temperature;
  const int rows = static_cast<int>(t.size());
  MvemInputs u;
  u.ambient_pressure = model.engine().ambient_pressure;
  u.ambient_temperature = model.engine().ambient_temperature;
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
    double sig[kSimSignals] = {};
    sig[static_cast<int>(SimSignal::kEngineSpeed)] = speed;
    sig[static_cast<int>(SimSignal::kManifoldPressure)] = p;
    sig[static_cast<int>(SimSignal::kManifoldTemperature)] = tm;
    const double eta_v = model.ve()(c, sig);
    const double me = eta_v * c.cylinders * c.DisplacementPerCylinder() * speed * kRadPerSecToRpm *
                      p / (120.0 * r * tm);
    dx[0] = 1e-3 * r * tm / volume * (model.ThrottleFlow(angle, p, u) - me);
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

FitResult FitManifoldVolume(const DynoLog& log, const Mvem& model) {
  const Column& pm = log.at("manifold_pressure");
  auto residuals = [&](double v) {
    const std::vector<double> sim = SimulateManifoldPressure(log, model, v);
    Eigen::VectorXd r(static_cast<Eigen::Index>(sim.size()));
    for (size_t i = 0; i < sim.size(); ++i)
      r(static_cast<Eigen::Index>(i)) = (pm[i] - sim[i]) * 1e-3;
    return r;
  };
  auto rss = [&](double log_v) { return residuals(std::exp(log_v)).squaredNorm(); };
  const auto best = boost::math::tools::brent_find_minima(rss, std::log(1e-4), std::log(0.05), 24);
  const double v = std::exp(best.first);
  const Eigen::VectorXd r = residuals(v);
  const double h = 1e-3 * v;
  Eigen::MatrixXd J(r.size(), 1);
  // d(sim)/dV in kPa per m^3: the residual is measured - simulated.
  J.col(0) = (residuals(v - h) - residuals(v + h)) / (2.0 * h);
  std::vector<double> observed(pm.begin(), pm.end());
  for (double& o : observed) o *= 1e-3;
  const std::vector<double> weights(observed.size(), 1.0);
  const std::vector<ParameterSpec> specs = {{"manifold_volume", "m^3", v, 1e-4, 0.05, false}};
  FitResult result;
  StatisticsFromJacobian(J, r, observed, weights, specs, {v}, LeastSquaresOptions{}, &result);
  result.slot = "manifold";
  result.form_id = "manifold.isothermal";
  result.converged = true;
  result.solver_summary = fmt::format(
      "Brent on log V over [0.1 L, 50 L]: RSS {:.4g} kPa^2 at {:.4g} L; throttle {}, ve {}",
      r.squaredNorm(), v * 1e3, model.throttle().id, model.ve().id());
  result.residuals.assign(r.data(), r.data() + r.size());
  for (double& e : result.residuals) e *= 1e3;  // Pa
  if (std::ifstream(log.path).good()) result.inputs.push_back({log.path, Sha256OfFile(log.path)});
  result.warnings.push_back("residuals and RMSE in kPa of manifold pressure");
  return result;
}

}  // namespace mvemcal
