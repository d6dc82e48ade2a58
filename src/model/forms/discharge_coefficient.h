#pragma once
// Throttle discharge coefficient C_d (thesis 4.2.1.1 and eq 3.36). m_thr = C_d A_thr f.

#include "model/forms/form.h"

namespace mvemcal {

// C_d constant over the angle (the seed's choice in chapter 5).
struct ConstantDischarge {
  static constexpr const char* kId = "cd.constant";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kDischarge;
  static constexpr const char* kEquation = "5.1";
  static constexpr const char* kTitle = "constant discharge coefficient";
  static constexpr const char* kNote = "";
  static constexpr std::array<ParamSpec, 1> kParams{{{"cd", "-", 0.8, 0.05, 1.2}}};
  static constexpr std::array<SignalSpec, 1> kInputs{
      {{"throttle_angle", "rad", "rad", 0.12217304763960307, 1.5707963267948966}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{
      {{"discharge_coefficient", "-", "-", 0.0, 1.0}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    y[0] = p[0] + 0.0 * x[0];
  }
};

// C_d = cd_max * sin(pi/180 * theta), theta the throttle angle in degrees (3.36, the Modelica
// "Simple Car"); cd_max = 1 is the published form.
struct SineDischarge {
  static constexpr const char* kId = "cd.sin";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kDischarge;
  static constexpr const char* kEquation = "3.36";
  static constexpr const char* kTitle = "sin(theta) discharge coefficient";
  static constexpr const char* kNote = "scale cd_max added (1 = as published)";
  static constexpr std::array<ParamSpec, 1> kParams{{{"cd_max", "-", 1.0, 0.05, 1.2}}};
  static constexpr std::array<SignalSpec, 1> kInputs{
      {{"throttle_angle", "rad", "deg", 0.12217304763960307, 1.5707963267948966}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{
      {{"discharge_coefficient", "-", "-", 0.0, 1.0}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::sin;
    y[0] = p[0] * sin(x[0]);  // sin(pi/180 * theta_deg) = sin(theta_rad)
  }
};

}  // namespace mvemcal
