#pragma once
// Intake manifold right-hand sides and the engine's air flow (thesis 4.2.2, eqs 4.22,
// 4.32-4.37). The manifold volume is a parameter (it can be fitted from throttle steps);
// R and gamma come from the engine.

#include "model/forms/form.h"
#include "model/forms/volumetric_efficiency.h"

namespace mvemcal {

inline constexpr ParamSpec kManifoldVolumeParam = {"manifold_volume", "m^3", 0.004, 1e-4, 0.05};
inline constexpr SignalSpec kThrottleFlowInput = {"throttle_air_flow", "kg/s", "kg/s", 1e-3, 0.12};
inline constexpr SignalSpec kEngineFlowInput = {"engine_air_flow", "kg/s", "kg/s", 1e-3, 0.12};
inline constexpr SignalSpec kEgrFlowInput = {"egr_flow", "kg/s", "kg/s", 0.0, 0.01};
inline constexpr SignalSpec kManifoldTemperatureInput = {"manifold_temperature", "K", "K", 280.0,
                                                         340.0};
inline constexpr SignalSpec kPressureRateOutput = {"d_manifold_pressure", "Pa/s", "Pa/s", -kInf,
                                                   kInf};

// 4.36: dPm/dt = R Tm / Vm (m_thr - m_e).
struct IsothermalManifold {
  static constexpr const char* kId = "manifold.isothermal";
  static constexpr Slot kSlot = Slot::kManifold;
  static constexpr const char* kEquation = "4.36";
  static constexpr const char* kTitle = "isothermal manifold";
  static constexpr const char* kNote = "";
  static constexpr std::array<ParamSpec, 1> kParams{{kManifoldVolumeParam}};
  static constexpr std::array<SignalSpec, 3> kInputs{
      {kThrottleFlowInput, kEngineFlowInput, kManifoldTemperatureInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kPressureRateOutput}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* p, const T* x, T* y) {
    y[0] = c.gas_constant * x[2] / p[0] * (x[0] - x[1]);
  }
};

// 4.22 with 4.34: the isothermal manifold with an EGR inflow.
struct IsothermalEgrManifold {
  static constexpr const char* kId = "manifold.isothermal_egr";
  static constexpr Slot kSlot = Slot::kManifold;
  static constexpr const char* kEquation = "4.22, 4.34";
  static constexpr const char* kTitle = "isothermal manifold with EGR";
  static constexpr const char* kNote = "";
  static constexpr std::array<ParamSpec, 1> kParams{{kManifoldVolumeParam}};
  static constexpr std::array<SignalSpec, 4> kInputs{
      {kThrottleFlowInput, kEgrFlowInput, kEngineFlowInput, kManifoldTemperatureInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kPressureRateOutput}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* p, const T* x, T* y) {
    y[0] = c.gas_constant * x[3] / p[0] * (x[0] + x[1] - x[2]);
  }
};

// 4.32-4.33 (with the EGR terms of 4.22): pressure and temperature states, no heat transfer.
struct AdiabaticManifold {
  static constexpr const char* kId = "manifold.adiabatic";
  static constexpr Slot kSlot = Slot::kManifold;
  static constexpr const char* kEquation = "4.22, 4.32-4.33";
  static constexpr const char* kTitle = "adiabatic manifold (with EGR inflow)";
  static constexpr const char* kNote = "set egr_flow = 0 for no EGR";
  static constexpr std::array<ParamSpec, 1> kParams{{kManifoldVolumeParam}};
  static constexpr std::array<SignalSpec, 7> kInputs{{
      kThrottleFlowInput,
      kEgrFlowInput,
      kEngineFlowInput,
      {"manifold_pressure", "Pa", "Pa", 20e3, 105e3},
      kManifoldTemperatureInput,
      {"throttle_temperature", "K", "K", 280.0, 320.0},
      {"egr_temperature", "K", "K", 300.0, 600.0},
  }};
  static constexpr std::array<SignalSpec, 2> kOutputs{
      {kPressureRateOutput, {"d_manifold_temperature", "K/s", "K/s", -kInf, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* p, const T* x, T* y) {
    const double R = c.gas_constant;
    const double g = c.gamma;
    const T& m_thr = x[0];
    const T& m_egr = x[1];
    const T& m_e = x[2];
    const T& pm = x[3];
    const T& tm = x[4];
    const T& t_thr = x[5];
    const T& t_egr = x[6];
    const T& vm = p[0];
    y[0] = R * g / vm * (m_thr * t_thr + m_egr * t_egr - m_e * tm);  // 4.32
    y[1] = R * tm / (pm * vm) *
           (m_thr * (g * t_thr - tm) + m_egr * (g * t_egr - tm) - m_e * (g - 1.0) * tm);  // 4.33
  }
};

// 4.37: m_e = eta_v N_cyl V_d n Pm / (120 R Tm), n in rpm (speed-density).
struct SpeedDensityEngineFlow {
  static constexpr const char* kId = "engine_flow.speed_density";
  static constexpr Slot kSlot = Slot::kEngineFlow;
  static constexpr const char* kEquation = "4.37";
  static constexpr const char* kTitle = "speed-density engine air flow";
  static constexpr const char* kNote = "four-stroke: one intake per cylinder every 2 revolutions";
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 4> kInputs{{
      {"eta_v", "-", "-", 0.5, 1.0},
      kEngineSpeedInputRpm,
      {"manifold_pressure", "Pa", "Pa", 20e3, 105e3},
      kManifoldTemperatureInput,
  }};
  static constexpr std::array<SignalSpec, 1> kOutputs{
      {{"engine_air_flow", "kg/s", "kg/s", 0.0, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* /*p*/, const T* x, T* y) {
    const T n_rpm = x[1] * kRadPerSecToRpm;
    y[0] = x[0] * (c.cylinders * c.DisplacementPerCylinder()) * n_rpm * x[2] /
           (120.0 * c.gas_constant * x[3]);
  }
};

}  // namespace mvemcal
