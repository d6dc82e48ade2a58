#pragma once
// Engine power relations (thesis 4.2.3, eqs 4.55-4.59): fuel flow from air flow and lambda,
// fuel power, indicated power, brake power and mechanical efficiency. No fitted parameters:
// H_f and L_th come from the engine's fuel.

#include "model/forms/form.h"

namespace mvemcal {

struct EnginePower {
  static constexpr const char* kId = "power.engine";
  static constexpr Slot kSlot = Slot::kPower;
  static constexpr const char* kEquation = "4.55-4.59";
  static constexpr const char* kTitle = "fuel, indicated and brake power";
  static constexpr const char* kNote = "H_f, L_th from engine.json fuel";
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 5> kInputs{{
      {"engine_air_flow", "kg/s", "kg/s", 1e-3, 0.15},
      {"lambda", "-", "-", 0.8, 1.2},
      {"eta_i", "-", "-", 0.2, 0.45},
      {"friction_power", "W", "W", 500.0, 20e3},
      {"pumping_power", "W", "W", 0.0, 5e3},
  }};
  static constexpr std::array<SignalSpec, 5> kOutputs{{
      {"fuel_mass_flow", "kg/s", "kg/s", 0.0, kInf},    // 4.56
      {"fuel_power", "W", "W", 0.0, kInf},              // 4.55
      {"indicated_power", "W", "W", 0.0, kInf},         // 4.57
      {"brake_power", "W", "W", -kInf, kInf},           // 4.58
      {"mechanical_efficiency", "-", "-", -kInf, 1.0},  // 4.59
  }};

  template <typename T>
  static void Evaluate(const Constants& c, const T* /*p*/, const T* x, T* y) {
    const T fuel = x[0] / (x[1] * c.stoichiometric_afr);
    const T fuel_power = fuel * c.lower_heating_value;
    const T indicated = x[2] * fuel_power;
    const T brake = indicated - (x[3] + x[4]);
    y[0] = fuel;
    y[1] = fuel_power;
    y[2] = indicated;
    y[3] = brake;
    y[4] = brake / indicated;
  }
};

}  // namespace mvemcal
