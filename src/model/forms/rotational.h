#pragma once
// Crankshaft rotational dynamics (thesis 4.2.3.2, eqs 4.76-4.80):
//   I w dw/dt = P_b - P_load,  w = 2 pi n / 60,  P = T w.
// The power form is singular at w = 0; below 1 rad/s (10 rpm) the speed in the denominator
// is held at 1 rad/s, which keeps a stalled engine finite without touching any running point.

#include "model/forms/form.h"
#include "model/forms/volumetric_efficiency.h"

namespace mvemcal {

inline constexpr double kMinRotationalSpeed = 1.0;  // rad/s

struct CrankshaftDynamics {
  static constexpr const char* kId = "rotational.crankshaft";
  static constexpr Slot kSlot = Slot::kRotational;
  static constexpr const char* kEquation = "4.76-4.80";
  static constexpr const char* kTitle = "crankshaft power balance";
  static constexpr const char* kNote = "speed floor 1 rad/s in the denominator";
  static constexpr std::array<ParamSpec, 1> kParams{{{"inertia", "kg*m^2", 0.2, 0.01, 20.0}}};
  static constexpr std::array<SignalSpec, 3> kInputs{{
      {"engine_speed", "rad/s", "rad/s", 83.77580409572782, 680.678408277788},
      {"brake_power", "W", "W", -5e3, 80e3},
      {"load_power", "W", "W", 0.0, 80e3},
  }};
  static constexpr std::array<SignalSpec, 2> kOutputs{
      {{"d_engine_speed", "rad/s^2", "rad/s^2", -kInf, kInf},
       {"brake_torque", "N*m", "N*m", -kInf, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T w = ScalarPart(x[0]) < kMinRotationalSpeed ? T(0.0 * x[0] + kMinRotationalSpeed) : x[0];
    y[0] = (x[1] - x[2]) / (p[0] * w);  // 4.76
    y[1] = x[1] / w;                    // 4.80
  }
};

}  // namespace mvemcal
