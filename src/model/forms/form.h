#pragma once
// What every sub-model form declares, once, statically (COLMAP's camera models, Drake's
// parameter tables): its slot, id, the seed's equation number, a parameter table (name,
// unit, literature default, bounds), its inputs and outputs (SI unit, the unit the
// literature form takes the value in, a plausible envelope), and one templated
//
//   template <typename T>
//   static void Evaluate(const Constants& c, const T* params, const T* inputs, T* outputs);
//
// that serves the simulator (double), the fitters (ceres::Jet) and the reports. Inputs and
// outputs are SI; a form that the literature writes in krpm, bar or kW converts at its own
// boundary, inside Evaluate, and nowhere else.

#include <ceres/jet.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "model/forms/constants.h"

namespace mvemcal {

// The slot a form fills. Several slots compose one MVEM component (throttle = discharge x
// area x pressure function, or M_thr x throttle_angle x pressure function).
enum class Slot {
  kThrottleArea,
  kDischarge,
  kThrottleAngle,
  kPressure,
  kVolumetricEfficiency,
  kThermalEfficiency,
  kFriction,
  kPumping,
  kLoad,
  kPower,
  kFuelFilm,
  kManifold,
  kEngineFlow,
  kRotational,
  kSpark,  // the last (kNumSlots)
};

// Every family, in the enum's order (kSpark is the last).
inline constexpr size_t kNumSlots = static_cast<size_t>(Slot::kSpark) + 1;
inline constexpr std::array<Slot, kNumSlots> kAllSlots = [] {
  std::array<Slot, kNumSlots> all{};
  for (size_t i = 0; i < kNumSlots; ++i) all[i] = static_cast<Slot>(i);
  return all;
}();

// The name used on the command line and in JSON ("throttle_angle", "ve", "thermal", ...).
const char* SlotName(Slot slot);
// The MVEM component a slot belongs to ("throttle", "manifold", "engine").
const char* SlotGroup(Slot slot);

// One row of a form's parameter table. `unit` is the unit of the literature value, which is
// the unit the form's arithmetic uses (e.g. kW/krpm for Hendricks' friction coefficients).
struct ParamSpec {
  const char* name;
  const char* unit;
  double value;  // literature default
  double lower;
  double upper;
};

// An input or output signal. Values cross the form boundary in `si_unit`; `form_unit` is
// the unit the literature equation is written in. [lower, upper] is the plausible envelope
// in SI: inputs are sampled there by the plausibility checks, the Jacobian tests and the
// benchmarks; outputs outside it are flagged by the plausibility checks.
struct SignalSpec {
  const char* name;
  const char* si_unit;
  const char* form_unit;
  double lower;
  double upper;
};

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kPi = 3.14159265358979323846;

// Unit conversions at the form boundary (SI in, literature unit out).
inline constexpr double kRadPerSecToRpm = 60.0 / (2.0 * kPi);
inline constexpr double kRadPerSecToKrpm = kRadPerSecToRpm / 1000.0;
inline constexpr double kPaToBar = 1e-5;
inline constexpr double kPaToKpa = 1e-3;
inline constexpr double kKwToW = 1e3;
inline constexpr double kRadToDeg = 180.0 / kPi;
inline constexpr double kDegToRad = kPi / 180.0;

// The Jet the fitters differentiate forms with (parameters seeded in chunks of 8; a form with
// more parameters is differentiated in several passes).
using FitJet = ceres::Jet<double, 8>;

// The scalar part of a double or a (nested) ceres::Jet: for branching on a value.
inline double ScalarPart(double v) { return v; }
template <typename U, int N>
double ScalarPart(const ceres::Jet<U, N>& j) {
  return ScalarPart(j.a);
}

}  // namespace mvemcal
