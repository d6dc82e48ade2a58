#pragma once
// The synthetic campaigns' test cell, shared by the files that write them (campaign.cc, the
// bundled engine's; boosted_engine.cc, the turbocharged one's): the sensors' noise, the cell's
// commands and its speed controller, the engine simulated on the dyno (the truth's physics,
// reference_engine.h) and the log text it is written as. Internal to data/synth.

#include <array>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "data/synth/reference_engine.h"

namespace mvemcal::synth {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDeg = kPi / 180.0;
inline constexpr double kRpm = 2.0 * kPi / 60.0;

inline double Krpm(double speed) { return speed / kRpm / 1000.0; }

// K standard normal draws for the K noisy fields of one row, the last field's first: the order
// the bundled campaigns were generated in. A row's fields once drew their noise as the
// arguments of one call, whose order C++ leaves unspecified (GCC took them right to left,
// clang left to right, so the campaign depended on the compiler).
template <size_t K>
std::array<double, K> RowNoise(Random& rng) {
  std::array<double, K> z{};
  for (size_t i = K; i-- > 0;) z[i] = rng.Normal();
  return z;
}

// Sensor noise of the campaign (one standard deviation).
struct Noise {
  double flow_rel = 0.01;
  double pressure = 300.0;    // Pa
  double speed = 5.0 * kRpm;  // rad/s
  double torque = 0.4;        // N*m
  double lambda = 0.005;
  double spark = 0.2 * kDeg;
  double throttle = 0.05 * kDeg;
  double temperature = 0.3;     // K
  double outlier_rate = 0.004;  // fraction of flow samples with a gross error
  double outlier_size = 0.15;   // relative
};

// What the cell commands at time t.
struct Command {
  double speed = 0.0;     // dyno speed setpoint (speed-controlled mode)
  double throttle = 0.0;  // rad
  double lambda = 1.0;
  double spark_offset = 0.0;
  double extra_load_torque = 0.0;  // road-load mode
  double extra_load_power = 0.0;   // road-load mode, W (a dyno load step)
};

// The test cell's own PI speed controller on the throttle (not the model's, sim/pid.h): the
// throttle command [rad] from the speed setpoint and the measured speed, clamped to the
// throttle's range, with conditional integration as anti-windup.
class CellSpeedController {
 public:
  CellSpeedController(double kp_deg_per_rpm, double ki_deg_per_rpm_s, double closed, double open,
                      double initial)
      : kp_(kp_deg_per_rpm),
        ki_(ki_deg_per_rpm_s),
        closed_(closed),
        open_(open),
        integral_(initial / kDeg) {}
  double Step(double setpoint, double speed, double dt) {
    const double e = (setpoint - speed) / kRpm;
    const double u = kp_ * e + integral_;
    const double clamped = std::min(std::max(u * kDeg, closed_), open_);
    if (clamped == u * kDeg || (u * kDeg > open_ && e < 0) || (u * kDeg < closed_ && e > 0)) {
      integral_ += ki_ * e * dt;
    }
    return clamped;
  }

 private:
  double kp_, ki_, closed_, open_, integral_;
};

struct Sample {
  double t, speed, throttle, pm, flow, tm, lambda, spark, torque, fuel, load_power;
  double inlet_pressure, inlet_temperature, exhaust_pressure;  // measured where boosted
};

// The generator line of the turbocharged campaign's logs.
inline constexpr const char* kBoostedGenerator =
    "generator: mvemcal generate-dataset --engine boosted (truth in truth.json)";

double MeasuredFlow(double flow, const Noise& noise, Random* rng);

// Simulates the engine on the dyno: manifold filling (4.36 with the truth's flows) by
// backward Euler at 2 ms, a 30 ms throttle actuator lag, a 0.25 s flow-meter lag, and either a
// speed-controlled dyno (speed follows the command exactly) or a road-load dyno (P_load = p6 n^3
// plus an extra torque, crankshaft 4.76). Samples at `rate` Hz with sensor noise.
// With `controller`, the throttle command comes from the cell's speed controller on the
// command's speed setpoint instead (road-load mode).
std::vector<Sample> Simulate(const TruthModel& truth, double duration, double rate,
                             const std::function<Command(double)>& command, bool road_load,
                             bool fired, const Noise& noise, Random* rng,
                             CellSpeedController* controller = nullptr);

// Setpoints held in turn, each reached by a linear ramp.
std::function<Command(double)> HoldProfile(const std::vector<Command>& points, double transition,
                                           double hold);

std::string Header(const std::vector<std::string>& comments, const std::string& columns);

// The throttle angle at which the fired engine (lambda 1, MBT) carries the road load p6 n^3 at
// speed w (bisection between the closed and the open angle).
double RoadLoadAngle(const TruthModel& truth, double w);

// The speed at which a road-load dyno (p6 n^3) balances the fired engine at a throttle angle,
// lambda 1 and MBT spark (bisection between 600 and 7000 rpm).
double RoadLoadSpeed(const TruthModel& truth, double angle);

double Position(const EngineSpec& e, double angle);

// The throttle angle at a position (a fraction of the travel): Position's inverse.
double AngleAt(const EngineSpec& e, double position);

// A validation run on the road-load dyno under the cell's speed controller, 10 Hz, as log
// text: the header's comments, then every sample (with the speed setpoint as its second
// column when `log_setpoint`).
std::string ControlledRunText(const TruthModel& truth, double duration,
                              const std::function<Command(double)>& profile, bool log_setpoint,
                              const std::vector<std::string>& comments, Random* rng);

// What the campaign writers write a file through (name, text).
using Writer = std::function<void(const std::string& name, const std::string& text)>;

}  // namespace mvemcal::synth
