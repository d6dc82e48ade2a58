#pragma once
// Fuel film (wall-wetting) dynamics (thesis 4.2.2.3, eqs 4.44-4.54). Each form returns the
// derivative of its film state, the fuel flow reaching the cylinders, and its wall fraction
// x and time constant tau (so the plausibility checks can see them).
//
// Corrections and readings of the printed equations:
// - 4.45 prints x = m_fv / m_fi, which contradicts 4.46 (m_fv = (1 - x) m_fi); x is the
//   fraction of the injected fuel that goes to the wall, as in 4.44.
// - 4.49 says x is linear in "crank angle"; a crank angle has no mean value, so we read it as
//   the throttle angle in degrees (the MVEM input it can depend on).
// - The thesis uses the name f11 twice (4.53 and 4.54); the x coefficients of 4.54 are named
//   f12, f13, f14 here.

#include "model/forms/form.h"
#include "model/forms/volumetric_efficiency.h"

namespace mvemcal {

// Outputs: d(state)/dt, fuel flow to the cylinders, wall fraction x, time constant tau.
inline constexpr SignalSpec kFuelToCylinders = {"fuel_mass_flow", "kg/s", "kg/s", -kInf, kInf};
inline constexpr SignalSpec kWallFraction = {"wall_fraction", "-", "-", 0.0, 1.0};
inline constexpr SignalSpec kFilmTimeConstant = {"time_constant", "s", "s", 0.0, kInf};

// 4.44-4.49: state m_fw, the film mass [kg].
struct AquinoFuelFilm {
  static constexpr const char* kId = "fuel_film.aquino";
  static constexpr Slot kSlot = Slot::kFuelFilm;
  static constexpr const char* kEquation = "4.44-4.49";
  static constexpr const char* kTitle = "Aquino film mass model";
  static constexpr const char* kNote =
      "x linear in throttle angle (deg); T in K; state = film mass";
  static constexpr std::array<ParamSpec, 4> kParams{{{"f1", "s", 5e6, 1.0, 1e9},
                                                     {"f2", "1/K", 0.0473, 0.0, 0.2},
                                                     {"f3", "deg", 46.0, 1.0, 1000.0},
                                                     {"f4", "-", -0.106, -1.0, 1.0}}};
  static constexpr std::array<SignalSpec, 4> kInputs{{
      {"film_mass", "kg", "kg", 0.0, 5e-4},
      {"injected_fuel_flow", "kg/s", "kg/s", 1e-4, 8e-3},
      {"manifold_temperature", "K", "K", 290.0, 340.0},
      {"throttle_angle", "rad", "deg", 0.12217304763960307, 0.8},
  }};
  static constexpr std::array<SignalSpec, 4> kOutputs{{{"d_film_mass", "kg/s", "kg/s", -kInf, kInf},
                                                       kFuelToCylinders,
                                                       kWallFraction,
                                                       kFilmTimeConstant}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::exp;
    const T tau = p[0] * exp(-p[1] * x[2]);         // 4.48
    const T wall = x[3] * kRadToDeg / p[2] + p[3];  // 4.49
    y[0] = -x[0] / tau + wall * x[1];               // 4.44
    y[1] = (1.0 - wall) * x[1] + x[0] / tau;        // 4.46-4.47
    y[2] = wall;
    y[3] = tau;
  }
};

// 4.50-4.54: state m_fw-dot, the fuel flow leaving the film [kg/s]; n in krpm, Pm in bar.
struct HendricksSorensonFuelFilm {
  static constexpr const char* kId = "fuel_film.hendricks_sorenson";
  static constexpr Slot kSlot = Slot::kFuelFilm;
  static constexpr const char* kEquation = "4.50-4.54";
  static constexpr const char* kTitle = "Hendricks-Sorenson film flow model";
  static constexpr const char* kNote =
      "n in krpm, Pm in bar; state = film flow; 4.54 coefficients renamed f12-f14";
  static constexpr std::array<ParamSpec, 10> kParams{{
      {"f5", "s/bar^2", 1.35, -10.0, 10.0},
      {"f6", "1/krpm", -0.672, -10.0, 10.0},
      {"f7", "-", 1.68, -10.0, 10.0},
      {"f8", "bar", -0.852, -2.0, 2.0},
      {"f9", "s/krpm", -0.06, -5.0, 5.0},
      {"f10", "s", 0.15, -5.0, 5.0},
      {"f11", "s", 0.56, -5.0, 5.0},
      {"f12", "1/bar", -0.277, -2.0, 2.0},
      {"f13", "1/krpm", -0.055, -1.0, 1.0},
      {"f14", "-", 0.68, -1.0, 2.0},
  }};
  static constexpr std::array<SignalSpec, 4> kInputs{{
      {"film_flow", "kg/s", "kg/s", 0.0, 4e-3},
      {"injected_fuel_flow", "kg/s", "kg/s", 1e-4, 8e-3},
      kEngineSpeedInput,
      kManifoldPressureInput,
  }};
  static constexpr std::array<SignalSpec, 4> kOutputs{
      {{"d_film_flow", "kg/s^2", "kg/s^2", -kInf, kInf},
       kFuelToCylinders,
       kWallFraction,
       kFilmTimeConstant}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T n = x[2] * kRadPerSecToKrpm;
    const T pm = x[3] * kPaToBar;
    const T dp = pm + p[3];
    const T tau = p[0] * (p[1] * n + p[2]) * dp * dp + (p[4] * n + p[5]) + p[6];  // 4.53
    const T wall = p[7] * pm + p[8] * n + p[9];                                   // 4.54
    y[0] = (wall * x[1] - x[0]) / tau;                                            // 4.50
    y[1] = (1.0 - wall) * x[1] + x[0];                                            // 4.51-4.52
    y[2] = wall;
    y[3] = tau;
  }
};

}  // namespace mvemcal
