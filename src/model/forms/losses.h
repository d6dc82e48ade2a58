#pragma once
// Engine losses and dyno load (thesis 4.2.3.2, eqs 4.81-4.83). Hendricks writes them in kW
// with n in krpm and Pm in bar; inputs and outputs here are SI (rad/s, Pa, W).

#include "model/forms/form.h"
#include "model/forms/volumetric_efficiency.h"

namespace mvemcal {

// 4.81: P_friction = n (p1 + p2 n + p3 n^2).
struct HendricksFriction {
  static constexpr const char* kId = "friction.hendricks";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kFriction;
  static constexpr const char* kEquation = "4.81";
  static constexpr const char* kTitle = "Hendricks friction polynomial";
  static constexpr const char* kNote = "kW with n in krpm";
  static constexpr std::array<ParamSpec, 3> kParams{{{"p1", "kW/krpm", 1.673, -50.0, 50.0},
                                                     {"p2", "kW/krpm^2", 0.272, -20.0, 20.0},
                                                     {"p3", "kW/krpm^3", 0.0135, -5.0, 5.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kEngineSpeedInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"friction_power", "W", "kW", 0.0, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T n = x[0] * kRadPerSecToKrpm;
    y[0] = kKwToW * n * (p[0] + n * (p[1] + n * p[2]));
  }
};

// 4.82: P_pumping = n (p4 + p5 n) Pm. With the published p4 < 0 this is negative below
// n = -p4/p5 = 4.7 krpm; the plausibility checks report it.
struct HendricksPumping {
  static constexpr const char* kId = "pumping.hendricks";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kPumping;
  static constexpr const char* kEquation = "4.82";
  static constexpr const char* kTitle = "Hendricks pumping loss";
  static constexpr const char* kNote =
      "kW with n in krpm, Pm in bar; published p4 < 0 gives P < 0 below 4.7 krpm";
  static constexpr std::array<ParamSpec, 2> kParams{
      {{"p4", "kW/(krpm*bar)", -0.969, -50.0, 50.0},
       {"p5", "kW/(krpm^2*bar)", 0.206, -20.0, 20.0}}};
  static constexpr std::array<SignalSpec, 2> kInputs{{kEngineSpeedInput, kManifoldPressureInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"pumping_power", "W", "kW", 0.0, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T n = x[0] * kRadPerSecToKrpm;
    const T pm = x[1] * kPaToBar;
    y[0] = kKwToW * n * (p[0] + p[1] * n) * pm;
  }
};

// The gas-exchange pumping loss, with the physics' sign (not in the thesis; beside 4.82): the
// pumping work per cycle is (P_exh - Pm) V_d, one cycle per two revolutions, so
// P_pumping = (P_exh - Pm) V_d w / (4 pi), with the exhaust back pressure rising with the
// square of the exhaust flow, P_exh = P0 + b (m_e / 0.1 kg/s)^2 (b: the back pressure at
// 100 g/s). c scales the pressure difference (valve and port losses; 1 for the ideal cycle).
// Positive wherever Pm < P_exh, as it is below wide open throttle, and negative where a
// boosted engine's Pm exceeds its exhaust pressure (the charge does work on the piston), so
// its plausible range has no lower bound: c >= 0 and b >= 0 carry its physics. Linear in c
// and b.
struct GasExchangePumping {
  static constexpr const char* kId = "pumping.gas_exchange";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kPumping;
  static constexpr const char* kEquation = "gas exchange";
  static constexpr const char* kTitle = "gas-exchange pumping loss with exhaust back pressure";
  static constexpr const char* kNote =
      "(c (P0 - Pm) + b (m_e / 100 g/s)^2) V_d w / (4 pi); b in kPa";
  static constexpr std::array<ParamSpec, 2> kParams{
      {{"c", "-", 1.0, 0.0, 5.0}, {"b", "kPa", 10.0, 0.0, 200.0}}};
  static constexpr std::array<SignalSpec, 4> kInputs{
      {kEngineSpeedInput,
       kManifoldPressureInput,
       {"ambient_pressure", "Pa", "Pa", 95e3, 105e3},
       {"air_mass_flow", "kg/s", "kg/s", 1e-3, 0.12}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"pumping_power", "W", "kW", -kInf, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* p, const T* x, T* y) {
    const T m = x[3] / 0.1;
    const double vd = c.cylinders * c.DisplacementPerCylinder();
    y[0] = (p[0] * (x[2] - x[1]) + 1e3 * p[1] * m * m) * vd * x[0] /
           (4.0 * 3.14159265358979323846);
  }
};

// 4.83: P_load = p6 n^3. The thesis gives no value for p6; the default puts 13.5 kW of dyno
// load at 3000 rpm, the order of the seed's chapter-6 net power.
struct CubicLoad {
  static constexpr const char* kId = "load.cubic";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kLoad;
  static constexpr const char* kEquation = "4.83";
  static constexpr const char* kTitle = "dyno load p6 n^3";
  static constexpr const char* kNote = "kW with n in krpm; p6 not given in the seed";
  static constexpr std::array<ParamSpec, 1> kParams{{{"p6", "kW/krpm^3", 0.5, 0.0, 20.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kEngineSpeedInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"load_power", "W", "kW", 0.0, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T n = x[0] * kRadPerSecToKrpm;
    y[0] = kKwToW * p[0] * n * n * n;
  }
};

}  // namespace mvemcal
