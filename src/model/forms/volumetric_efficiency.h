#pragma once
// Volumetric efficiency eta_v (thesis 4.2.2.2, eqs 4.39-4.42). The 2-D map over (speed,
// manifold pressure) is in forms/maps.h.
//
// Corrections to the printed equations:
// - 4.39 (Taylor) is printed (gamma-1)/gamma - (r - Pm/P0)/(gamma (r-1)), which is -0.43 at
//   Pm = P0. Taylor's ideal-cycle volumetric efficiency is
//   (gamma-1)/gamma + (r - Pe/Pi)/(gamma (r-1)) with Pe/Pi the exhaust-to-intake pressure
//   ratio (= 1 gives exactly 1). For a naturally aspirated engine exhausting to ambient
//   Pe/Pi = P0/Pm. Taylor multiplies this ideal value by correction factors; we keep one
//   factor, `correction` (1 = the ideal cycle), as the form's parameter.

#include "model/forms/form.h"

namespace mvemcal {

inline constexpr SignalSpec kEngineSpeedInput = {"engine_speed", "rad/s", "krpm", 83.77580409572782,
                                                 680.678408277788};
inline constexpr SignalSpec kEngineSpeedInputRpm = {"engine_speed", "rad/s", "rpm",
                                                    83.77580409572782, 680.678408277788};
inline constexpr SignalSpec kManifoldPressureInput = {"manifold_pressure", "Pa", "bar", 20e3,
                                                      105e3};
inline constexpr SignalSpec kManifoldPressureInputKpa = {"manifold_pressure", "Pa", "kPa", 20e3,
                                                         105e3};
inline constexpr SignalSpec kVolumetricEfficiencyOutput = {"eta_v", "-", "-", 0.2, 1.3};

struct TaylorVolumetricEfficiency {
  static constexpr const char* kId = "ve.taylor";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kVolumetricEfficiency;
  static constexpr const char* kEquation = "4.39";
  static constexpr const char* kTitle = "Taylor ideal-cycle volumetric efficiency";
  static constexpr const char* kNote =
      "sign and pressure ratio corrected: (g-1)/g + (r - P_exh/Pm)/(g(r-1)); one correction "
      "factor; P_exh the logged exhaust pressure, else the ambient";
  static constexpr std::array<ParamSpec, 1> kParams{{{"correction", "-", 1.0, 0.3, 1.5}}};
  static constexpr std::array<SignalSpec, 2> kInputs{
      {{"manifold_pressure", "Pa", "Pa", 20e3, 105e3},
       {"exhaust_pressure", "Pa", "Pa", 95e3, 105e3}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kVolumetricEfficiencyOutput}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* p, const T* x, T* y) {
    const double g = c.gamma;
    const double r = c.compression_ratio;
    const T exhaust_to_intake = x[1] / x[0];
    y[0] = p[0] * ((g - 1.0) / g + (r - exhaust_to_intake) / (g * (r - 1.0)));
  }
};

// 4.40: e1 + e2 Pm + e3 n + e4 n^2, Pm in bar, n in krpm.
struct HendricksLinearVolumetricEfficiency {
  static constexpr const char* kId = "ve.hendricks_linear";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kVolumetricEfficiency;
  static constexpr const char* kEquation = "4.40";
  static constexpr const char* kTitle = "Hendricks regression in speed and pressure";
  static constexpr const char* kNote = "Pm in bar, n in krpm";
  static constexpr std::array<ParamSpec, 4> kParams{{{"e1", "-", 0.696, -2.0, 3.0},
                                                     {"e2", "1/bar", 0.16, -3.0, 3.0},
                                                     {"e3", "1/krpm", -0.0262, -1.0, 1.0},
                                                     {"e4", "1/krpm^2", -0.00643, -0.5, 0.5}}};
  static constexpr std::array<SignalSpec, 2> kInputs{{kEngineSpeedInput, kManifoldPressureInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kVolumetricEfficiencyOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T n = x[0] * kRadPerSecToKrpm;
    const T pm = x[1] * kPaToBar;
    y[0] = p[0] + p[1] * pm + n * (p[2] + p[3] * n);
  }
};

// 4.41: e5 + e6 / Pm, Pm in bar (eta_v Pm linear in Pm, 4.42).
struct HendricksInverseVolumetricEfficiency {
  static constexpr const char* kId = "ve.hendricks_inverse";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kVolumetricEfficiency;
  static constexpr const char* kEquation = "4.41-4.42";
  static constexpr const char* kTitle = "Hendricks e5 + e6/Pm";
  static constexpr const char* kNote = "Pm in bar";
  static constexpr std::array<ParamSpec, 2> kParams{
      {{"e5", "-", 0.952, -2.0, 3.0}, {"e6", "bar", -0.0793, -1.0, 1.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kManifoldPressureInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kVolumetricEfficiencyOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    y[0] = p[0] + p[1] / (x[0] * kPaToBar);
  }
};

}  // namespace mvemcal
