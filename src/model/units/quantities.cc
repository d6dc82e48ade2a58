#include "model/units/quantities.h"

namespace mvemcal {
namespace {

QuantityLimits AbsolutePressure() {
  QuantityLimits l;
  l.lower = 0.0;
  l.strict_lower = true;
  l.expected = "an absolute pressure above 0";
  l.plausible_lower = 1e3;
  l.plausible_upper = 1e6;
  l.plausible = "1 kPa to 1 MPa";
  l.typical = 100e3;
  l.alternatives = {"Pa", "kPa", "bar", "mbar", "MPa", "psi"};
  return l;
}

QuantityLimits AbsoluteTemperature() {
  QuantityLimits l;
  l.lower = 0.0;
  l.strict_lower = true;
  l.expected = "an absolute temperature above 0 K";
  l.plausible_lower = 180.0;
  l.plausible_upper = 1600.0;
  l.plausible = "180 to 1600 K";
  l.typical = 300.0;
  l.alternatives = {"K", "degC", "degF"};
  return l;
}

QuantityLimits Speed() {
  QuantityLimits l;
  l.lower = 0.0;
  l.expected = "a speed of at least 0";
  l.plausible_upper = 25000.0 * 2.0 * 3.14159265358979323846 / 60.0;
  l.plausible = "0 to 25000 rpm";
  l.typical = 300.0;
  l.alternatives = {"rpm", "rad/s", "rev/s"};
  return l;
}

QuantityLimits MassFlow() {
  QuantityLimits l;
  l.lower = 0.0;
  l.expected = "a mass flow of at least 0";
  return l;
}

QuantityLimits Range(double lower, double upper, const char* expected) {
  QuantityLimits l;
  l.lower = lower;
  l.upper = upper;
  l.expected = expected;
  return l;
}

QuantityLimits Positive(const char* expected) {
  QuantityLimits l;
  l.lower = 0.0;
  l.strict_lower = true;
  l.expected = expected;
  return l;
}

}  // namespace

const std::vector<QuantityInfo>& CanonicalQuantities() {
  static const std::vector<QuantityInfo> quantities = {
      {"time", Dimension::kTime, "time stamp of a time-series log", {}},
      {"engine_speed", Dimension::kAngularSpeed, "crankshaft speed", Speed()},
      {"speed_setpoint", Dimension::kAngularSpeed, "the test cell's speed demand", Speed()},
      {"manifold_pressure", Dimension::kPressure, "intake manifold absolute pressure",
       AbsolutePressure()},
      // Its limits are the engine's closed and open angles (the reader's, from engine.json).
      {"throttle_angle", Dimension::kAngle, "throttle plate angle (closed ~7 deg, open 90 deg)",
       {}},
      {"throttle_position", Dimension::kDimensionless,
       "throttle position, 0 = closed, 1 (100 %) = wide open",
       Range(-0.005, 1.005, "a throttle position between 0 and 100 %")},
      {"air_mass_flow", Dimension::kMassFlow, "air mass flow (throttle / engine)", MassFlow()},
      {"manifold_temperature", Dimension::kTemperature, "intake manifold temperature",
       AbsoluteTemperature()},
      {"ambient_pressure", Dimension::kPressure,
       "test-cell ambient pressure (the throttle's upstream one unless throttle_inlet_pressure "
       "is logged)",
       AbsolutePressure()},
      {"ambient_temperature", Dimension::kTemperature,
       "test-cell ambient temperature (upstream of the throttle unless "
       "throttle_inlet_temperature is logged)",
       AbsoluteTemperature()},
      {"throttle_inlet_pressure", Dimension::kPressure,
       "pressure upstream of the throttle (after the compressor and intercooler on a boosted "
       "engine)",
       AbsolutePressure(), "ambient_pressure"},
      {"throttle_inlet_temperature", Dimension::kTemperature,
       "temperature upstream of the throttle (after the intercooler)", AbsoluteTemperature(),
       "ambient_temperature"},
      {"intake_air_temperature", Dimension::kTemperature, "air temperature at the air filter",
       AbsoluteTemperature()},
      {"exhaust_pressure", Dimension::kPressure, "exhaust back pressure (absolute)",
       AbsolutePressure(), "ambient_pressure"},
      {"exhaust_temperature", Dimension::kTemperature, "exhaust gas temperature",
       AbsoluteTemperature()},
      {"lambda", Dimension::kDimensionless, "normalised air-fuel ratio",
       Positive("a lambda above 0"), nullptr, 1.0},
      {"spark_advance", Dimension::kAngle, "ignition advance before TDC", {}},
      {"brake_torque", Dimension::kTorque, "brake torque at the dyno", {}},
      {"brake_power", Dimension::kPower, "brake power at the dyno", {}},
      {"load_power", Dimension::kPower, "power absorbed by the dyno", {}},
      {"fuel_mass_flow", Dimension::kMassFlow, "fuel mass flow", MassFlow()},
      {"injection_time", Dimension::kTime,
       "injector pulse width (fuel flow through engine.json's injector constants)",
       Range(0.0, 0.1, "an injection time from 0 to 100 ms")},
  };
  return quantities;
}

const QuantityInfo* FindQuantity(std::string_view name) {
  for (const QuantityInfo& q : CanonicalQuantities()) {
    if (name == q.name) return &q;
  }
  return nullptr;
}

}  // namespace mvemcal
