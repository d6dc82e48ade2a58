#include "model/units/quantities.h"

namespace mvemcal {

const std::vector<QuantityInfo>& CanonicalQuantities() {
  static const std::vector<QuantityInfo> quantities = {
      {"time", Dimension::kTime, "time stamp of a time-series log"},
      {"engine_speed", Dimension::kAngularSpeed, "crankshaft speed"},
      {"speed_setpoint", Dimension::kAngularSpeed, "the test cell's speed demand"},
      {"manifold_pressure", Dimension::kPressure, "intake manifold absolute pressure"},
      {"throttle_angle", Dimension::kAngle, "throttle plate angle (closed ~7 deg, open 90 deg)"},
      {"throttle_position", Dimension::kDimensionless,
       "throttle position, 0 = closed, 1 (100 %) = wide open"},
      {"air_mass_flow", Dimension::kMassFlow, "air mass flow (throttle / engine)"},
      {"manifold_temperature", Dimension::kTemperature, "intake manifold temperature"},
      {"ambient_pressure", Dimension::kPressure,
       "test-cell ambient pressure (the throttle's upstream one unless throttle_inlet_pressure "
       "is logged)"},
      {"ambient_temperature", Dimension::kTemperature,
       "test-cell ambient temperature (upstream of the throttle unless "
       "throttle_inlet_temperature is logged)"},
      {"throttle_inlet_pressure", Dimension::kPressure,
       "pressure upstream of the throttle (after the compressor and intercooler on a boosted "
       "engine)"},
      {"throttle_inlet_temperature", Dimension::kTemperature,
       "temperature upstream of the throttle (after the intercooler)"},
      {"intake_air_temperature", Dimension::kTemperature, "air temperature at the air filter"},
      {"exhaust_pressure", Dimension::kPressure, "exhaust back pressure (absolute)"},
      {"exhaust_temperature", Dimension::kTemperature, "exhaust gas temperature"},
      {"lambda", Dimension::kDimensionless, "normalised air-fuel ratio"},
      {"spark_advance", Dimension::kAngle, "ignition advance before TDC"},
      {"brake_torque", Dimension::kTorque, "brake torque at the dyno"},
      {"brake_power", Dimension::kPower, "brake power at the dyno"},
      {"load_power", Dimension::kPower, "power absorbed by the dyno"},
      {"fuel_mass_flow", Dimension::kMassFlow, "fuel mass flow"},
      {"injection_time", Dimension::kTime,
       "injector pulse width (fuel flow through engine.json's injector constants)"},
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
