#pragma once
// Throttle plate effective area A_thr(phi) (thesis 4.2.1.2, eqs 4.3-4.7). The angle phi is
// the absolute plate angle (closed at phi_0 = engine closed_angle, wide open at 90 deg).
//
// Corrections to the printed equations:
// - 4.3 (Harrington-Bolt) as printed ends in "+ D^2/2 arcsin(a)", which leaves A = D^2 arcsin(a)
//   at the closed angle; the source (Harrington & Bolt, also Heywood eq 7.x) has "- D^2/2
//   arcsin(a)", which gives A(phi_0) = 0. We use the minus sign. With it, 4.3 and 4.4 are the
//   same function written two ways (arcsin(sqrt(1-u^2)) = pi/2 - arcsin(u)); the tests check it.
// - 4.5 as printed, phi >= arccos(a cos phi_0) - phi_0, is for an angle measured from the
//   closed position. In the absolute angle used here (and in the thesis' own Modelica listing,
//   appendix B) the plate stops uncovering area at phi_sat = arccos(a cos phi_0); beyond it
//   A_thr is the constant 4.6.
// - Below the closed angle the formulas go negative; the area is taken as 0 there.
// The small-angle correction 4.7 replaces phi_0 (in degrees) by phi_0* = 0.91 phi_0 - 2.59 in
// the formulas, which leaves a leakage area at the mechanical closed angle.

#include "model/forms/form.h"

namespace mvemcal {
namespace throttle_area_internal {

// phi_0 used in the area formulas, with or without the correction 4.7.
inline double EffectiveClosedAngle(const Constants& c, bool small_angle_correction) {
  if (!small_angle_correction) return c.closed_angle;
  return (0.91 * (c.closed_angle * kRadToDeg) - 2.59) * kDegToRad;
}

// 4.6: the area of the fully uncovered bore, pi D^2/4 minus the pin's projection.
inline double SaturatedArea(double D, double d) {
  const double a = d / D;
  return D * D / 2.0 * std::asin(std::sqrt(1.0 - a * a)) - d * D / 2.0 * std::sqrt(1.0 - a * a);
}

}  // namespace throttle_area_internal

template <bool kSmallAngleCorrection>
struct HarringtonBoltArea {
  static constexpr const char* kId =
      kSmallAngleCorrection ? "area.harrington_bolt_corrected" : "area.harrington_bolt";
  static constexpr Slot kSlot = Slot::kThrottleArea;
  static constexpr const char* kEquation = kSmallAngleCorrection ? "4.3, 4.5-4.7" : "4.3, 4.5-4.6";
  static constexpr const char* kTitle = kSmallAngleCorrection
                                            ? "Harrington-Bolt area, small-angle correction"
                                            : "Harrington-Bolt throttle area";
  static constexpr const char* kNote =
      "sign of the last arcsin term corrected (A(phi_0) = 0); saturation at "
      "arccos(a cos phi_0) in the absolute angle";
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 1> kInputs{
      {{"throttle_angle", "rad", "rad", 0.12217304763960307, 1.5707963267948966}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"throttle_area", "m^2", "m^2", 0.0, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* /*p*/, const T* x, T* y) {
    using std::asin;
    using std::cos;
    using std::sqrt;
    const double D = c.throttle_bore;
    const double d = c.pin_diameter;
    const double a = d / D;
    const double phi0 = throttle_area_internal::EffectiveClosedAngle(c, kSmallAngleCorrection);
    const double phi_sat = std::acos(a * std::cos(phi0));
    const T& phi = x[0];
    if (ScalarPart(phi) <= phi0) {
      y[0] = T(0.0 * phi);
    } else if (ScalarPart(phi) >= phi_sat) {
      y[0] = T(0.0 * phi + throttle_area_internal::SaturatedArea(D, d));
    } else {
      const double c0 = std::cos(phi0);
      const T cp = cos(phi);
      y[0] = kPi * D * D / 4.0 * (1.0 - cp / c0) +
             d / (2.0 * cp) * sqrt(D * D * cp * cp - d * d * c0 * c0) +
             D * D * cp / (2.0 * c0) * asin(a * c0 / cp) - d / 2.0 * std::sqrt(D * D - d * d) -
             D * D / 2.0 * std::asin(a);
    }
  }
};

template <bool kSmallAngleCorrection>
struct MoskwaArea {
  static constexpr const char* kId =
      kSmallAngleCorrection ? "area.moskwa_corrected" : "area.moskwa";
  static constexpr Slot kSlot = Slot::kThrottleArea;
  static constexpr const char* kEquation = kSmallAngleCorrection ? "4.4-4.7" : "4.4-4.6";
  static constexpr const char* kTitle =
      kSmallAngleCorrection ? "Moskwa area, small-angle correction" : "Moskwa throttle area";
  static constexpr const char* kNote =
      "saturation at arccos(a cos phi_0) in the absolute angle (4.5 as printed is relative)";
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 1> kInputs{
      {{"throttle_angle", "rad", "rad", 0.12217304763960307, 1.5707963267948966}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"throttle_area", "m^2", "m^2", 0.0, kInf}}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* /*p*/, const T* x, T* y) {
    using std::asin;
    using std::cos;
    using std::sqrt;
    const double D = c.throttle_bore;
    const double d = c.pin_diameter;
    const double a = d / D;
    const double phi0 = throttle_area_internal::EffectiveClosedAngle(c, kSmallAngleCorrection);
    const double phi_sat = std::acos(a * std::cos(phi0));
    const T& phi = x[0];
    if (ScalarPart(phi) <= phi0) {
      y[0] = T(0.0 * phi);
    } else if (ScalarPart(phi) >= phi_sat) {
      y[0] = T(0.0 * phi + throttle_area_internal::SaturatedArea(D, d));
    } else {
      const double c0 = std::cos(phi0);
      const T k = cos(phi) / c0;  // cos(phi) / cos(phi_0)
      const T u = a / k;          // a cos(phi_0) / cos(phi), in (a, 1)
      const T s = sqrt(1.0 - u * u);
      y[0] = -d * D / 2.0 * std::sqrt(1.0 - a * a) + d * D / 2.0 * s +
             D * D / 2.0 * std::asin(std::sqrt(1.0 - a * a)) - D * D / 2.0 * k * asin(s);
    }
  }
};

}  // namespace mvemcal
