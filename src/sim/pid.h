#pragma once
// The PID speed controller on the throttle angle (thesis chapter 6), a component of its own:
// u = kp e + I + D with e = n_ref - n [rpm] and u in degrees, saturated between the closed
// and open angles. The derivative acts on the measured speed through a first-order filter
// (time constant tf), so a reference step gives no derivative kick; the integral term I
// [deg] has back-calculation anti-windup: dI/dt = ki e + (sat(u) - u) / tt, so it stops
// growing while the throttle is pinned. Stateless: I and the filter state live in the
// simulator's state vector.

#include <algorithm>

#include "model/forms/form.h"
#include "model/scenario/pid_gains.h"

namespace mvemcal {

class PidController {
 public:
  PidController() = default;
  explicit PidController(PidGains gains) : gains_(gains) {}
  const PidGains& gains() const { return gains_; }
  PidGains& gains() { return gains_; }

  // The saturated output [deg]; *raw the unsaturated one; the state derivatives.
  template <typename T>
  T Output(const T& reference_rpm, const T& speed_rpm, const T& integral, const T& filtered_rpm,
           T* raw, T* d_integral, T* d_filter) const {
    const T error = reference_rpm - speed_rpm;
    *d_filter = (speed_rpm - filtered_rpm) / gains_.derivative_filter;
    const T derivative = -gains_.kd * *d_filter;
    *raw = gains_.kp * error + integral + derivative;
    T out = *raw;
    if (ScalarPart(out) < gains_.closed_angle_deg) out = T(0.0 * out + gains_.closed_angle_deg);
    if (ScalarPart(out) > gains_.open_angle_deg) out = T(0.0 * out + gains_.open_angle_deg);
    *d_integral = gains_.ki * error + (out - *raw) / gains_.tracking;
    return out;
  }

 private:
  PidGains gains_;
};

}  // namespace mvemcal
