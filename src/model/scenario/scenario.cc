#include "model/scenario/scenario.h"

#include <fmt/format.h>

#include <algorithm>

#include "model/common/error.h"
#include "model/tables/lookup_table.h"

namespace mvemcal {

std::vector<double> Scenario::Breakpoints() const {
  std::vector<double> t;
  for (const SpeedChange& s : speed) {
    t.push_back(s.at);
    if (s.ramp > 0) t.push_back(s.at + s.ramp);
  }
  for (const LoadStep& l : load_steps) t.push_back(l.at);
  t.erase(std::remove_if(t.begin(), t.end(), [&](double x) { return x <= 0 || x >= end_time; }),
          t.end());
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  return t;
}

std::vector<std::pair<double, double>> Scenario::Phases() const {
  std::vector<double> starts = {0.0};
  for (const SpeedChange& s : speed) starts.push_back(s.at);
  for (const LoadStep& l : load_steps) starts.push_back(l.at);
  std::sort(starts.begin(), starts.end());
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
  std::vector<std::pair<double, double>> phases;
  for (size_t i = 0; i < starts.size(); ++i) {
    if (starts[i] >= end_time) break;
    phases.push_back(
        {starts[i], i + 1 < starts.size() ? std::min(starts[i + 1], end_time) : end_time});
  }
  return phases;
}

double Scenario::SpeedReference(double t, double segment_start) const {
  if (!trace_speed.empty()) {
    return Interpolate1D(trace_time.data(), static_cast<int>(trace_time.size()), trace_speed.data(),
                         t);
  }
  double ref = initial_speed;
  for (const SpeedChange& s : speed) {
    if (s.at > segment_start) break;
    const double from = ref;
    if (s.ramp <= 0 || segment_start >= s.at + s.ramp) {
      ref = s.to;
    } else {
      // Inside the ramp's segment: its linear law, also past the segment's end.
      return from + (s.to - from) * (t - s.at) / s.ramp;
    }
  }
  return ref;
}

double Scenario::LoadStepPower(double /*t*/, double segment_start) const {
  double p = 0.0;
  for (const LoadStep& l : load_steps) {
    if (l.at <= segment_start) p += l.power;
  }
  return p;
}

double Scenario::ThrottleTrace(double t) const {
  if (trace_throttle.empty()) return NAN;
  return Interpolate1D(trace_time.data(), static_cast<int>(trace_time.size()),
                       trace_throttle.data(), t);
}

double Scenario::LoadTrace(double t) const {
  if (trace_load.empty()) return NAN;
  return Interpolate1D(trace_time.data(), static_cast<int>(trace_time.size()), trace_load.data(),
                       t);
}

namespace {

double HeldOrTraced(const std::vector<double>& time, const std::vector<double>& trace, double held,
                    double t) {
  if (trace.empty()) return held;
  return Interpolate1D(time.data(), static_cast<int>(time.size()), trace.data(), t);
}

}  // namespace

double Scenario::InletPressure(double t) const {
  return HeldOrTraced(trace_time, trace_inlet_pressure, inlet_pressure, t);
}
double Scenario::InletTemperature(double t) const {
  return HeldOrTraced(trace_time, trace_inlet_temperature, inlet_temperature, t);
}
double Scenario::ExhaustPressure(double t) const {
  return HeldOrTraced(trace_time, trace_exhaust_pressure, exhaust_pressure, t);
}

std::vector<Scenario> DefaultScenarios() {
  std::vector<Scenario> out;
  for (double rpm : {3000.0, 3500.0, 4000.0, 5000.0}) {
    Scenario s;
    s.name = fmt::format("{:g} rpm", rpm);
    s.speed = {{60.0, 0.0, rpm * 3.14159265358979323846 / 30.0}};  // a step
    s.load_steps = {{100.0, 5000.0}};
    out.push_back(s);
  }
  return out;
}

const char* StepperName(Stepper s) { return s == Stepper::kRosenbrock4 ? "rosenbrock4" : "dopri5"; }

}  // namespace mvemcal
