#include "data/synth/test_cell.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvemcal::synth {

double MeasuredFlow(double flow, const Noise& noise, Random* rng) {
  double m = flow * (1.0 + noise.flow_rel * rng->Normal());
  if (rng->Uniform() < noise.outlier_rate)
    m *= 1.0 + (rng->Uniform() < 0.5 ? -1 : 1) * noise.outlier_size;
  return std::max(0.0, m);
}

// Simulates the engine on the dyno: manifold filling (4.36 with the truth's flows) by
// backward Euler at 2 ms, a 30 ms throttle actuator lag, a 0.25 s flow-meter lag, and either a
// speed-controlled dyno (speed follows the command exactly) or a road-load dyno (P_load = p6 n^3
// plus an extra torque, crankshaft 4.76). Samples at `rate` Hz with sensor noise.
// With `controller`, the throttle command comes from the cell's speed controller on the
// command's speed setpoint instead (road-load mode).
std::vector<Sample> Simulate(const TruthModel& truth, double duration, double rate,
                             const std::function<Command(double)>& command, bool road_load,
                             bool fired, const Noise& noise, Random* rng,
                             CellSpeedController* controller) {
  const double dt = 2e-3;
  const double R = truth.engine.gas_constant;
  const double vm = truth.engine.manifold_volume;
  const double tm = truth.manifold_temperature;
  Command c0 = command(0.0);
  double speed = c0.speed;
  double throttle = c0.throttle;
  double pm = truth.SteadyManifoldPressure(throttle, speed);
  // The throttle's flow from its upstream state at the present opening and speed.
  auto throttle_flow = [&](double angle, double w, double p) {
    return truth.ThrottleFlowFrom(angle, p, truth.InletPressure(angle, w),
                                  truth.InletTemperature(angle, w));
  };
  double flow_sensor = throttle_flow(throttle, speed, pm);
  std::vector<Sample> samples;
  const long steps = static_cast<long>(std::llround(duration / dt));
  const long every = static_cast<long>(std::llround(1.0 / (rate * dt)));
  auto spark_of = [&](const Command& c, double w, double p) {
    return truth.MbtAdvance(w, p) + c.spark_offset;
  };
  double commanded = throttle;
  for (long k = 0; k <= steps; ++k) {
    const double t = k * dt;
    Command c = command(t);
    if (controller != nullptr) c.throttle = commanded;
    if (k % every == 0) {
      Sample s;
      s.t = t;
      s.speed = speed + noise.speed * rng->Normal();
      s.throttle = throttle + noise.throttle * rng->Normal();
      s.pm = pm + noise.pressure * rng->Normal();
      s.flow = MeasuredFlow(flow_sensor, noise, rng);
      s.tm = tm + noise.temperature * rng->Normal();
      s.lambda = c.lambda + noise.lambda * rng->Normal();
      const double spark = spark_of(c, speed, pm);
      s.spark = spark + noise.spark * rng->Normal();
      const double brake = truth.BrakePower(speed, pm, c.lambda, spark, fired);
      s.torque = brake / speed + noise.torque * rng->Normal();
      s.fuel = fired ? truth.FuelFlow(speed, pm, c.lambda) * (1.0 + 0.005 * rng->Normal()) : 0.0;
      const double load =
          road_load ? truth.RoadLoad(speed) + c.extra_load_torque * speed + c.extra_load_power
                    : brake;
      s.load_power = load * (1.0 + 0.005 * rng->Normal());
      s.inlet_pressure = truth.InletPressure(throttle, speed);
      s.inlet_temperature = truth.InletTemperature(throttle, speed);
      s.exhaust_pressure = truth.ExhaustPressure(speed, pm);
      if (truth.boost_pa > 0.0) {  // (the naturally aspirated campaigns draw no more noise)
        s.inlet_pressure += noise.pressure * rng->Normal();
        s.inlet_temperature += noise.temperature * rng->Normal();
        s.exhaust_pressure += 3.0 * noise.pressure * rng->Normal();
      }
      samples.push_back(s);
    }
    // Actuator and sensor lags (explicit Euler is accurate enough at 2 ms against 30, 250 ms).
    throttle += dt / 0.030 * (c.throttle - throttle);
    const double m_thr = throttle_flow(throttle, speed, pm);
    flow_sensor += dt / 0.25 * (m_thr - flow_sensor);
    // Manifold pressure by backward Euler (throttle and speed frozen over the step): the
    // filling is stiff near Pm = P0, where the throttle flow's slope is unbounded, so an
    // explicit step would oscillate. g(P) = P - pm - dt f(P) is increasing in P; Newton with a
    // bracket finds its root.
    auto f = [&](double p) {
      return R * tm / vm * (throttle_flow(throttle, speed, p) - truth.EngineFlow(speed, p));
    };
    {
      double lo = 1.0, hi = truth.InletPressure(throttle, speed) * 1.5;
      double p = pm;
      for (int it = 0; it < 60; ++it) {
        const double g = p - pm - dt * f(p);
        if (std::abs(g) < 1e-6) break;
        (g > 0 ? hi : lo) = p;
        const double h = 1.0;
        const double slope = 1.0 - dt * (f(p + h) - f(p)) / h;
        double next = p - g / slope;
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        p = next;
      }
      pm = p;
    }
    if (road_load) {
      const double spark = spark_of(c, speed, pm);
      const double brake = truth.BrakePower(speed, pm, c.lambda, spark, fired);
      const double load = truth.RoadLoad(speed) + c.extra_load_torque * speed + c.extra_load_power;
      speed += dt * (brake - load) / (truth.inertia * speed);  // 4.76
      if (controller != nullptr) commanded = controller->Step(c.speed, speed, dt);
    } else {
      speed = c.speed;
    }
  }
  return samples;
}

// Setpoints held in turn, each reached by a linear ramp.
std::function<Command(double)> HoldProfile(const std::vector<Command>& points, double transition,
                                           double hold) {
  return [points, transition, hold](double t) {
    const double period = transition + hold;
    const size_t k = std::min(points.size() - 1, static_cast<size_t>(t / period));
    const double local = t - k * period;
    const Command& to = points[k];
    const Command& from = k == 0 ? points[0] : points[k - 1];
    if (local >= transition) return to;
    const double w = local / transition;
    Command c;
    c.speed = from.speed + w * (to.speed - from.speed);
    c.throttle = from.throttle + w * (to.throttle - from.throttle);
    c.lambda = from.lambda + w * (to.lambda - from.lambda);
    c.spark_offset = from.spark_offset + w * (to.spark_offset - from.spark_offset);
    return c;
  };
}

std::string Header(const std::vector<std::string>& comments, const std::string& columns) {
  std::string out;
  for (const std::string& c : comments) out += "# " + c + "\n";
  return out + columns + "\n";
}

// The throttle angle at which the fired engine (lambda 1, MBT) carries the road load p6 n^3 at
// speed w (bisection between the closed and the open angle).
double RoadLoadAngle(const TruthModel& truth, double w) {
  double lo = truth.engine.throttle.closed_angle, hi = truth.engine.throttle.open_angle;
  const double load = truth.RoadLoad(w);
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double p = truth.SteadyManifoldPressure(mid, w);
    (truth.BrakePower(w, p, 1.0, truth.MbtAdvance(w, p), true) < load ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The speed at which a road-load dyno (p6 n^3) balances the fired engine at a throttle angle,
// lambda 1 and MBT spark (bisection between 600 and 7000 rpm).
double RoadLoadSpeed(const TruthModel& truth, double angle) {
  double lo = 600 * kRpm, hi = 7000 * kRpm;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double p = truth.SteadyManifoldPressure(angle, mid);
    const double net =
        truth.BrakePower(mid, p, 1.0, truth.MbtAdvance(mid, p), true) - truth.RoadLoad(mid);
    (net > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double Position(const EngineSpec& e, double angle) {
  return (angle - e.throttle.closed_angle) / (e.throttle.open_angle - e.throttle.closed_angle);
}

// The throttle angle at a position (a fraction of the travel): Position's inverse.
double AngleAt(const EngineSpec& e, double position) {
  return e.throttle.closed_angle + position * (e.throttle.open_angle - e.throttle.closed_angle);
}

GeneratedLog GenerateMapTimeSeries(const TruthModel& truth, const std::vector<MapPoint>& points,
                                   double transition, double hold, double rate, bool fired,
                                   Random* rng, const std::string& file_name) {
  std::vector<Command> commands;
  for (const MapPoint& p : points) {
    Command c;
    c.speed = p.speed;
    c.throttle = p.throttle_angle;
    c.lambda = p.lambda;
    c.spark_offset = p.spark_offset;
    commands.push_back(c);
  }
  const double duration = points.size() * (transition + hold) - 1.0 / rate;
  const std::vector<Sample> samples = Simulate(
      truth, duration, rate, HoldProfile(commands, transition, hold), false, fired, Noise{}, rng);
  GeneratedLog log;
  log.file_name = file_name;
  for (size_t k = 0; k < points.size(); ++k) {
    const double start = k * (transition + hold);
    log.holds.push_back({k == 0 ? 0.0 : start + transition, start + transition + hold});
  }
  if (fired) {
    log.text = Header({"synthetic speed x load map, raw 10 Hz time series; holds need "
                       "steady-state detection",
                       "generator: mvemcal generate-dataset (truth in truth.json)"},
                      "time[s],engine_speed[rpm],throttle_position[%],manifold_pressure[kPa],"
                      "air_mass_flow[kg/h],manifold_temperature[degC],lambda[-],"
                      "spark_advance[deg],brake_torque[N*m],fuel_mass_flow[g/s]");
    for (const Sample& s : samples) {
      log.text += fmt::format(
          "{:.2f},{:.1f},{:.3f},{:.3f},{:.3f},{:.2f},{:.4f},{:.2f},{:.2f},{:.4f}\n", s.t,
          s.speed / kRpm, 100.0 * Position(truth.engine, s.throttle), s.pm * 1e-3, s.flow * 3600.0,
          s.tm - 273.15, s.lambda, s.spark / kDeg, s.torque, s.fuel * 1e3);
    }
  } else {
    log.text = Header({"mode: motoring (fuel cut); raw 10 Hz time series",
                       "generator: mvemcal generate-dataset (truth in truth.json)"},
                      "time[s],engine_speed[rpm],throttle_angle[deg],manifold_pressure[kPa],"
                      "air_mass_flow[g/s],manifold_temperature[K],brake_torque[N*m],"
                      "fuel_mass_flow[g/s]");
    for (const Sample& s : samples) {
      log.text +=
          fmt::format("{:.2f},{:.1f},{:.3f},{:.3f},{:.4f},{:.2f},{:.2f},0\n", s.t, s.speed / kRpm,
                      s.throttle / kDeg, s.pm * 1e-3, s.flow * 1e3, s.tm, s.torque);
    }
  }
  return log;
}

// A validation run on the road-load dyno under the cell's speed controller, 10 Hz, as log
// text: the header's comments, then every sample (with the speed setpoint as its second
// column when `log_setpoint`).
std::string ControlledRunText(const TruthModel& truth, double duration,
                              const std::function<Command(double)>& profile, bool log_setpoint,
                              const std::vector<std::string>& comments, Random* rng) {
  const EngineSpec& e = truth.engine;
  CellSpeedController controller(0.03, 0.03, e.throttle.closed_angle, e.throttle.open_angle,
                                 profile(0.0).throttle);
  const std::vector<Sample> samples =
      Simulate(truth, duration, 10.0, profile, true, true, Noise{}, rng, &controller);
  std::string text = Header(
      comments, std::string("time[s],") + (log_setpoint ? "speed_setpoint[rpm]," : "") +
                    "engine_speed[rpm],throttle_angle[deg],manifold_pressure[kPa],"
                    "air_mass_flow[g/s],manifold_temperature[K],lambda[-],spark_advance[deg],"
                    "brake_torque[N*m],fuel_mass_flow[g/s],load_power[kW]");
  for (const Sample& x : samples) {
    text += fmt::format("{:.1f},", x.t);
    if (log_setpoint) text += fmt::format("{:.1f},", profile(x.t).speed / kRpm);
    text += fmt::format("{:.1f},{:.3f},{:.3f},{:.4f},{:.2f},{:.4f},{:.2f},{:.2f},{:.5f},{:.4f}\n",
                        x.speed / kRpm, x.throttle / kDeg, x.pm * 1e-3, x.flow * 1e3, x.tm,
                        x.lambda, x.spark / kDeg, x.torque, x.fuel * 1e3, x.load_power * 1e-3);
  }
  return text;
}

}  // namespace mvemcal::synth
