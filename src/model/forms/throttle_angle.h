#pragma once
// Throttle angle functions g(phi) of m_thr = M_thr g(phi) f(Pm/P0) (thesis 4.2.1.4, eqs
// 4.13-4.19). phi enters in radians; the forms the literature writes in degrees (Cho-Hedrick,
// the polynomials) convert at the boundary. "Normalised" forms are meant to rise from ~0 at
// the closed angle to 1 wide open, so M_thr is the wide-open choked flow; the polynomials
// (4.17, 4.18) carry units of flow and the discharge coefficient in their coefficients and
// are not normalised: with them, M_thr and the scale of g are not separately identifiable.
//
// Corrections and readings of the printed equations:
// - 4.18 (Crossley-Cook) prints phi13 = +0.00063; the source (Crossley & Cook 1991, also the
//   widely used engine demo built on it) has -0.00063 deg^-3. We use the source's sign.
// - 4.14 (Hendricks) g = 1 - cos(phi) - phi1^2/2! is a constant offset of the 1 - cos form
//   (phi1 reads as a closed angle in radians, for which the offset zeroes g at closure);
//   the printed phi1 = 0.825 makes g negative below about 48 deg, which the plausibility
//   checks report.
// - 4.19 with the seed's own coefficients (eq 6.3) is not monotone on 7-90 deg and ends at
//   -1.147; kept as published so the plausibility checks can flag it.

#include "model/forms/form.h"

namespace mvemcal {

inline constexpr SignalSpec kThrottleAngleInput = {"throttle_angle", "rad", "rad",
                                                   0.12217304763960307, 1.5707963267948966};
inline constexpr SignalSpec kThrottleAngleInputDeg = {"throttle_angle", "rad", "deg",
                                                      0.12217304763960307, 1.5707963267948966};
inline constexpr SignalSpec kNormalisedGOutput = {"g", "-", "-", 0.0, 1.0};
inline constexpr SignalSpec kUnnormalisedGOutput = {"g", "-", "-", 0.0, kInf};

struct OneMinusCosAngle {
  static constexpr const char* kId = "g.one_minus_cos";
  static constexpr Slot kSlot = Slot::kThrottleAngle;
  static constexpr const char* kEquation = "4.13";
  static constexpr const char* kTitle = "Harrington-Bolt 1 - cos(phi)";
  static constexpr const char* kNote = "";
  static constexpr bool kNormalised = true;
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 1> kInputs{{kThrottleAngleInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kNormalisedGOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* /*p*/, const T* x, T* y) {
    using std::cos;
    y[0] = 1.0 - cos(x[0]);
  }
};

struct HendricksAngle {
  static constexpr const char* kId = "g.hendricks";
  static constexpr Slot kSlot = Slot::kThrottleAngle;
  static constexpr const char* kEquation = "4.14";
  static constexpr const char* kTitle = "Hendricks 1 - cos(phi) - phi1^2/2";
  static constexpr const char* kNote = "printed phi1 = 0.825 makes g < 0 below ~48 deg";
  static constexpr bool kNormalised = true;
  static constexpr std::array<ParamSpec, 1> kParams{{{"phi1", "rad", 0.825, 0.0, 1.5}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kThrottleAngleInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kNormalisedGOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::cos;
    y[0] = 1.0 - cos(x[0]) - p[0] * p[0] / 2.0;
  }
};

struct HendricksCos2Angle {
  static constexpr const char* kId = "g.hendricks_cos2";
  static constexpr bool kLinearInParams = true;  // affine: 1 + linear
  static constexpr Slot kSlot = Slot::kThrottleAngle;
  static constexpr const char* kEquation = "4.15";
  static constexpr const char* kTitle = "Hendricks 1 - phi2 cos + phi3 cos^2";
  static constexpr const char* kNote = "";
  static constexpr bool kNormalised = true;
  static constexpr std::array<ParamSpec, 2> kParams{
      {{"phi2", "-", 1.4073, 0.0, 3.0}, {"phi3", "-", 0.4087, -1.0, 2.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kThrottleAngleInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kNormalisedGOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::cos;
    const T cp = cos(x[0]);
    y[0] = 1.0 - p[0] * cp + p[1] * cp * cp;
  }
};

// 4.16 in degrees: 1 - cos(phi4 * phi - phi5) below phi6, 1 above.
struct ChoHedrickAngle {
  static constexpr const char* kId = "g.cho_hedrick";
  static constexpr Slot kSlot = Slot::kThrottleAngle;
  static constexpr const char* kEquation = "4.16";
  static constexpr const char* kTitle = "Cho-Hedrick piecewise";
  static constexpr const char* kNote = "angles in degrees";
  static constexpr bool kNormalised = true;
  static constexpr std::array<ParamSpec, 3> kParams{{{"phi4", "-", 1.14459, 0.5, 2.0},
                                                     {"phi5", "deg", 1.06, -30.0, 30.0},
                                                     {"phi6", "deg", 79.46, 30.0, 90.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kThrottleAngleInputDeg}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kNormalisedGOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::cos;
    const T phi_deg = x[0] * kRadToDeg;
    if (ScalarPart(phi_deg) > ScalarPart(p[2])) {
      y[0] = T(0.0 * phi_deg + 0.0 * p[2] + 1.0);
    } else {
      y[0] = 1.0 - cos((p[0] * phi_deg - p[1]) * kDegToRad);
    }
  }
};

// 4.17, Powell-Cook, phi in degrees; not normalised.
struct Poly2Angle {
  static constexpr const char* kId = "g.poly2";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kThrottleAngle;
  static constexpr const char* kEquation = "4.17";
  static constexpr const char* kTitle = "Powell-Cook 2nd-degree polynomial";
  static constexpr const char* kNote = "not normalised; phi in degrees";
  static constexpr bool kNormalised = false;
  static constexpr std::array<ParamSpec, 3> kParams{{{"phi7", "-", 2.0, -1e3, 1e3},
                                                     {"phi8", "1/deg", 1.8, -1e2, 1e2},
                                                     {"phi9", "1/deg^2", 0.2, -10.0, 10.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kThrottleAngleInputDeg}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kUnnormalisedGOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T phi = x[0] * kRadToDeg;
    y[0] = p[0] + phi * (p[1] + phi * p[2]);
  }
};

// 4.18, Crossley-Cook, phi in degrees; not normalised (phi13 sign corrected, see above).
struct Poly3Angle {
  static constexpr const char* kId = "g.poly3";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kThrottleAngle;
  static constexpr const char* kEquation = "4.18";
  static constexpr const char* kTitle = "Crossley-Cook 3rd-degree polynomial";
  static constexpr const char* kNote =
      "not normalised; phi in degrees; phi13 = -0.00063 as in the source";
  static constexpr bool kNormalised = false;
  static constexpr std::array<ParamSpec, 4> kParams{{{"phi10", "-", 2.821, -1e3, 1e3},
                                                     {"phi11", "1/deg", -0.05231, -1e2, 1e2},
                                                     {"phi12", "1/deg^2", 0.10299, -10.0, 10.0},
                                                     {"phi13", "1/deg^3", -0.00063, -1.0, 1.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kThrottleAngleInputDeg}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kUnnormalisedGOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    const T phi = x[0] * kRadToDeg;
    y[0] = p[0] + phi * (p[1] + phi * (p[2] + phi * p[3]));
  }
};

// 4.19, the seed's choice: a cubic in cos(phi).
struct Cos3Angle {
  static constexpr const char* kId = "g.cos3";
  static constexpr bool kLinearInParams = true;
  static constexpr Slot kSlot = Slot::kThrottleAngle;
  static constexpr const char* kEquation = "4.19";
  static constexpr const char* kTitle = "3rd-degree cosine polynomial";
  static constexpr const char* kNote = "published coefficients (6.3) are not monotone on 7-90 deg";
  static constexpr bool kNormalised = true;
  static constexpr std::array<ParamSpec, 4> kParams{{{"phi14", "-", -1.147, -20.0, 20.0},
                                                     {"phi15", "-", 3.667, -20.0, 20.0},
                                                     {"phi16", "-", -3.594, -20.0, 20.0},
                                                     {"phi17", "-", 1.093, -20.0, 20.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{kThrottleAngleInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kNormalisedGOutput}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::cos;
    const T cp = cos(x[0]);
    y[0] = p[0] + cp * (p[1] + cp * (p[2] + cp * p[3]));
  }
};

}  // namespace mvemcal
