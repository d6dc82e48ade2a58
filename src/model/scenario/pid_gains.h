#pragma once
// The gains of the PID speed controller (sim/pid.h), as a scenario sets them.

namespace mvemcal {

struct PidGains {
  double kp = 0.03;                // deg/rpm
  double ki = 0.03;                // deg/(rpm*s)
  double kd = 0.001;               // deg*s/rpm
  double derivative_filter = 0.2;  // s
  double tracking = 0.5;           // s, anti-windup time constant
  double closed_angle_deg = 7.0;
  double open_angle_deg = 90.0;
};

}  // namespace mvemcal
