#pragma once
// Indicated (thermal) efficiency eta_i (thesis 4.2.3.1, eqs 4.62-4.75). The 2-D map over
// (speed, manifold pressure) is in forms/maps.h.
//
// Corrections and readings of the printed equations:
// - Hendricks spark factor (4.74): the printed parabola 0.7 + 0.024 d - 0.00048 d^2 with
//   d = theta - theta_mbt has its vertex (value 1.0) at d = +25 deg, i.e. the efficiency would
//   peak 25 deg away from the maximum-brake-torque advance, which contradicts the definition
//   of MBT. We keep the same parabola with its vertex at MBT: h13 = 1.0, h14 = 0, h15 = -0.00048
//   (h14 stays a parameter so a fit can move the vertex).
// - h22 = 45 is listed in 4.74 without a use; we read it as the upper limit of theta_mbt in
//   degrees: theta_mbt = min(theta_1, theta_2, h22).
// - Lambda branches of 4.73: the first (h7..h9) for lambda < 1, the second (h10..h12) for
//   lambda >= 1, as in the Modelica listing; the listing's constants d4..d6 (+0.0205, 1.714,
//   +0.754) differ in sign and digits from 4.73 and give 2.49 at lambda = 1; we use 4.73.
// - Chang (4.62-4.70): the sub-models are in percent, with eta_thi of 4.63 in percent too,
//   Pm in kPa, n in rpm and V_d the swept volume of one cylinder in cm^3 (the reading under
//   which all six sub-models lie near 37 % at a mid-size engine's design point). 4.64 is an
//   enrichment schedule lambda(Pm); the form takes the measured lambda instead, and the
//   schedule is ChangLambdaSchedule() for logs without lambda.

#include "model/forms/form.h"
#include "model/forms/volumetric_efficiency.h"

namespace mvemcal {

inline constexpr SignalSpec kLambdaInput = {"lambda", "-", "-", 0.8, 1.2};
inline constexpr SignalSpec kSparkAdvanceInput = {"spark_advance", "rad", "deg",
                                                  0.17453292519943295, 0.6981317007977318};
inline constexpr SignalSpec kThermalEfficiencyOutput = {"eta_i", "-", "-", 0.0, 0.5};

// 4.62: the Otto air-standard limit 1 - r^(1 - gamma).
inline double OttoEfficiency(double compression_ratio, double gamma) {
  return 1.0 - std::pow(compression_ratio, 1.0 - gamma);
}

struct OttoThermalEfficiency {
  static constexpr const char* kId = "eta_i.otto";
  static constexpr Slot kSlot = Slot::kThermalEfficiency;
  static constexpr const char* kEquation = "4.62";
  static constexpr const char* kTitle = "Otto air-standard limit";
  static constexpr const char* kNote = "upper bound, from r and gamma of the engine";
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 0> kInputs{};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"eta_i", "-", "-", 0.0, 1.0}}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* /*p*/, const T* /*x*/, T* y) {
    y[0] = T(OttoEfficiency(c.compression_ratio, c.gamma));
  }
};

// 4.71-4.75: eta = eta_n(n) * eta_Pm(Pm) * eta_lambda(lambda) * eta_theta(theta - theta_mbt).
struct HendricksThermalEfficiency {
  static constexpr const char* kId = "eta_i.hendricks";
  static constexpr Slot kSlot = Slot::kThermalEfficiency;
  static constexpr const char* kEquation = "4.71-4.75";
  static constexpr const char* kTitle = "Hendricks product model";
  static constexpr const char* kNote =
      "n in krpm, Pm in bar, spark in deg; spark parabola vertex moved to MBT; h22 caps theta_mbt";
  static constexpr std::array<ParamSpec, 22> kParams{{
      {"h1", "-", 0.558, 0.1, 1.0},
      {"h2", "-", -0.392, -2.0, 1.0},
      {"h3", "-", -0.360, -3.0, 0.0},
      {"h4", "-", 0.9301, 0.0, 2.0},
      {"h5", "1/bar", 0.2154, -2.0, 2.0},
      {"h6", "1/bar^2", -0.1657, -2.0, 2.0},
      {"h7", "-", -1.299, -10.0, 10.0},
      {"h8", "-", 3.599, -10.0, 10.0},
      {"h9", "-", -1.332, -10.0, 10.0},
      {"h10", "-", -0.0205, -10.0, 10.0},
      {"h11", "-", 1.741, -10.0, 10.0},
      {"h12", "-", -0.745, -10.0, 10.0},
      {"h13", "-", 1.0, 0.0, 1.5},
      {"h14", "1/deg", 0.0, -0.1, 0.1},
      {"h15", "1/deg^2", -0.00048, -0.01, 0.0},
      {"h16", "deg/krpm", 4.7, 0.0, 20.0},
      {"h17", "krpm", 4.8, 0.5, 10.0},
      {"h18", "deg/bar", 47.31, -200.0, 200.0},
      {"h19", "deg", 2.6214, -100.0, 100.0},
      {"h20", "deg/bar", -56.55, -200.0, 200.0},
      {"h21", "deg", 57.34, -100.0, 200.0},
      {"h22", "deg", 45.0, 0.0, 90.0},
  }};
  static constexpr std::array<SignalSpec, 4> kInputs{
      {kEngineSpeedInput, kManifoldPressureInput, kLambdaInput, kSparkAdvanceInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kThermalEfficiencyOutput}};

  // theta_mbt in degrees: the schedule of 4.74, the reference the spark factor's d is taken
  // from. Not the model's MBT once a fit moves the vertex with h14: that is BestSparkDeg.
  template <typename T>
  static T MbtAdvanceDeg(const T* h, const T& n_krpm, const T& pm_bar) {
    const T n47 = ScalarPart(n_krpm) < ScalarPart(h[16]) ? T(h[15] * n_krpm) : T(h[15] * h[16]);
    const T theta1 = h[17] * pm_bar + h[18] + n47;
    const T theta2 = h[19] * pm_bar + h[20] + n47;
    T mbt = ScalarPart(theta1) < ScalarPart(theta2) ? theta1 : theta2;
    if (ScalarPart(h[21]) < ScalarPart(mbt)) mbt = h[21] + 0.0 * mbt;
    return mbt;
  }

  // The model's own MBT in degrees: the spark advance where the spark factor h13 + h14 d +
  // h15 d^2 peaks, theta_mbt - h14 / (2 h15). One definition for the simulator ("mbt"
  // spark), the reports and the checks. Without curvature (h15 = 0) there is no vertex and
  // the 4.74 schedule is returned.
  template <typename T>
  static T BestSparkDeg(const T* h, const T& n_krpm, const T& pm_bar) {
    const T schedule = MbtAdvanceDeg(h, n_krpm, pm_bar);
    if (!(ScalarPart(h[14]) < 0.0)) return schedule;
    return schedule - h[13] / (2.0 * h[14]);
  }

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* h, const T* x, T* y) {
    using std::pow;
    const T n = x[0] * kRadPerSecToKrpm;
    const T pm = x[1] * kPaToBar;
    const T& lambda = x[2];
    const T theta = x[3] * kRadToDeg;
    const T eta_n = h[0] * (1.0 + h[1] * pow(n, h[2]));
    const T eta_pm = h[3] + pm * (h[4] + h[5] * pm);
    const T eta_lambda = ScalarPart(lambda) < 1.0 ? T(h[6] + lambda * (h[7] + h[8] * lambda))
                                                  : T(h[9] + lambda * (h[10] + h[11] * lambda));
    const T d = theta - MbtAdvanceDeg(h, n, pm);
    const T eta_theta = h[12] + d * (h[13] + h[14] * d);
    y[0] = eta_n * eta_pm * eta_lambda * eta_theta;
  }
};

// A reduced member of the Hendricks family, evaluated as 4.71-4.75 with the 22 parameters its
// Expand gives.
template <typename Reduced, typename T>
void EvaluateExpandedHendricks(const Constants& c, const T* p, const T* x, T* y) {
  T h[22];
  Reduced::Expand(p, h);
  HendricksThermalEfficiency::Evaluate(c, h, x, y);
}

// 4.71-4.75 with each factor normalised: eta_Pm(0) = 1 (h4 = 1), eta_lambda(1) = 1 on both
// branches, each written about lambda = 1 as 1 + l1 (lambda - 1) + l2 (lambda - 1)^2 (h7..h9
// and h10..h12 follow: on data near lambda 1 the printed h8 and h9 are nearly collinear, and
// a fit ran h8 to its bound without converging in 1000 iterations on one replica of the
// bundled campaign; slope and curvature at 1 are not), the spark factor 1 at its vertex and the
// vertex at theta_mbt (h13 = 1, h14 = 0), and one linear MBT schedule theta_mbt = h16 n +
// h18 Pm + h19 (no speed breakpoint h17, no second branch h20, h21, no cap h22: a fit leaves
// a breakpoint, a branch or a cap wherever the data never reach it, a direction without
// gradient; the full model keeps them). The printed model has one
// overall scale in four places (h1, h4, the lambda branches, h13) and the vertex twice (h14
// against h19/h21): directions no data determine, whatever they are. Without them the
// product model can be of full rank; its predictions are the same family's.
struct NormalisedHendricksThermalEfficiency {
  static constexpr const char* kId = "eta_i.hendricks_normalised";
  static constexpr Slot kSlot = Slot::kThermalEfficiency;
  static constexpr const char* kEquation = "4.71-4.75";
  static constexpr const char* kTitle = "Hendricks product model, factors normalised";
  static constexpr const char* kNote =
      "h4 = 1, eta_lambda = 1 + l1 (lambda - 1) + l2 (lambda - 1)^2 per branch, h13 = 1, "
      "h14 = 0; theta_mbt = h16 n + h18 Pm + h19, no cap";
  static constexpr double kNoSpeedBreakKrpm = 20.0;    // h17: beyond any engine's speed
  static constexpr double kNoSecondBranchDeg = 500.0;  // h21 (h20 = 0) and the cap h22: never
                                                       // the minimum
  static constexpr std::array<ParamSpec, 13> kParams{{
      {"h1", "-", 0.519, 0.1, 1.0},
      {"h2", "-", -0.392, -2.0, 1.0},
      {"h3", "-", -0.360, -3.0, 0.0},
      {"h5", "1/bar", 0.2316, -2.0, 2.0},
      {"h6", "1/bar^2", -0.1782, -2.0, 2.0},
      // The printed branches' slope h8 + 2 h9 and curvature h9 at lambda = 1.
      {"l1_rich", "-", 0.935, -20.0, 20.0},
      {"l2_rich", "-", -1.332, -100.0, 100.0},
      {"l1_lean", "-", 0.251, -20.0, 20.0},
      {"l2_lean", "-", -0.745, -100.0, 100.0},
      {"h15", "1/deg^2", -0.00048, -0.01, 0.0},
      {"h16", "deg/krpm", 4.7, 0.0, 20.0},
      // One line through the printed two branches: theta_1 at 0.3 bar, theta_2 at 0.9 bar.
      {"h18", "deg/bar", -17.3, -200.0, 200.0},
      {"h19", "deg", 22.0, -100.0, 100.0},
  }};
  static constexpr std::array<SignalSpec, 4> kInputs = HendricksThermalEfficiency::kInputs;
  static constexpr std::array<SignalSpec, 1> kOutputs = HendricksThermalEfficiency::kOutputs;

  // The 22 parameters of 4.71-4.75 these stand for.
  template <typename T>
  static void Expand(const T* p, T* h) {
    h[0] = p[0], h[1] = p[1], h[2] = p[2], h[3] = T(1.0), h[4] = p[3], h[5] = p[4];
    // 1 + a (l - 1) + b (l - 1)^2 = (1 - a + b) + (a - 2 b) l + b l^2.
    h[6] = 1.0 - p[5] + p[6], h[7] = p[5] - 2.0 * p[6], h[8] = p[6];
    h[9] = 1.0 - p[7] + p[8], h[10] = p[7] - 2.0 * p[8], h[11] = p[8];
    h[12] = T(1.0), h[13] = T(0.0), h[14] = p[9];
    h[15] = p[10], h[16] = T(kNoSpeedBreakKrpm), h[17] = p[11], h[18] = p[12];
    h[19] = T(0.0), h[20] = T(kNoSecondBranchDeg), h[21] = T(kNoSecondBranchDeg);
  }

  template <typename T>
  static void Evaluate(const Constants& c, const T* p, const T* x, T* y) {
    EvaluateExpandedHendricks<NormalisedHendricksThermalEfficiency>(c, p, x, y);
  }
};

// The Willans line (after Willans; Guzzella and Onder, Introduction to Modeling and Control of
// Internal Combustion Engine Systems, 2010, 2.6): indicated power proportional to fuel power,
// P_i = e_w P_fuel, the losses its intercept (fitted with it in the thermal problem), so
// eta_i = e_w at best spark and lambda 1; with the normalised Hendricks factors for lambda
// (one slope, 1 at lambda = 1) and spark (1 + s d^2 about theta_mbt = m_n n + m_p Pm + m_0).
// Six parameters: a reduced candidate for data that cannot carry the product model's speed
// and load shapes. It is NormalisedHendricks with h2 = h3 = h5 = h6 = 0, no lambda curvature and
// one lambda slope for both branches (Expand), so it shares that model's MBT (BestSparkDeg).
struct WillansThermalEfficiency {
  static constexpr const char* kId = "eta_i.willans";
  static constexpr Slot kSlot = Slot::kThermalEfficiency;
  static constexpr const char* kEquation = "Willans";
  static constexpr const char* kTitle = "Willans line: constant marginal efficiency";
  static constexpr const char* kNote =
      "eta_i = e_w (1 + l (lambda - 1)) (1 + s d^2), d = theta - (m_n n + m_p Pm + m_0); n in "
      "krpm, Pm in bar, spark in deg";
  static constexpr std::array<ParamSpec, 6> kParams{{
      {"e_w", "-", 0.36, 0.05, 0.7},
      {"l", "-", 0.3, -5.0, 5.0},
      {"s", "1/deg^2", -0.00048, -0.01, 0.0},
      {"m_n", "deg/krpm", 4.7, 0.0, 20.0},
      {"m_p", "deg/bar", -17.3, -200.0, 200.0},
      {"m_0", "deg", 22.0, -100.0, 100.0},
  }};
  static constexpr std::array<SignalSpec, 4> kInputs = HendricksThermalEfficiency::kInputs;
  static constexpr std::array<SignalSpec, 1> kOutputs = HendricksThermalEfficiency::kOutputs;

  // The 22 parameters of 4.71-4.75 these stand for.
  template <typename T>
  static void Expand(const T* p, T* h) {
    // h2 = 0 and h3 = 0: no speed factor, and no 0 * pow(0, h3) at standstill.
    const T normalised[13] = {p[0], T(0.0), T(0.0), T(0.0), T(0.0), p[1], T(0.0),
                              p[1], T(0.0), p[2],   p[3],   p[4],   p[5]};
    NormalisedHendricksThermalEfficiency::Expand(normalised, h);
  }

  template <typename T>
  static void Evaluate(const Constants& c, const T* p, const T* x, T* y) {
    EvaluateExpandedHendricks<WillansThermalEfficiency>(c, p, x, y);
  }
};

// 4.64: Chang's enrichment schedule, lambda = 1 up to 85 kPa, then 1/(1 + (e3 (Pm - 85))^2).
inline double ChangLambdaSchedule(double manifold_pressure_pa, double e3 = 0.0419) {
  const double pm_kpa = manifold_pressure_pa * kPaToKpa;
  if (pm_kpa <= 85.0) return 1.0;
  const double z = e3 * (pm_kpa - 85.0);
  return 1.0 / (1.0 + z * z);
}

// 4.62-4.70: Chang's additive model (percent inside, fraction out).
struct ChangThermalEfficiency {
  static constexpr const char* kId = "eta_i.chang";
  static constexpr Slot kSlot = Slot::kThermalEfficiency;
  static constexpr const char* kEquation = "4.62-4.70";
  static constexpr const char* kTitle = "Chang additive model";
  static constexpr const char* kNote =
      "percent inside; Pm in kPa, n in rpm, V_d per cylinder in cm^3; measured lambda";
  static constexpr std::array<ParamSpec, 23> kParams{{
      {"e1", "-", 0.729, -10.0, 10.0},      {"e2", "%", -0.226, -10.0, 10.0},
      {"e4", "%", 2.230, -100.0, 100.0},    {"e5", "%", 35.166, -100.0, 200.0},
      {"e6", "%", 42.1, -100.0, 200.0},     {"e7", "%", -4.36, -100.0, 100.0},
      {"e8", "-", -0.258, -3.0, 3.0},       {"e9", "%", 44.6, -100.0, 200.0},
      {"e10", "%", -15.1, -200.0, 200.0},   {"e11", "-", -0.088, -3.0, 3.0},
      {"e12", "%", -108.6, -500.0, 500.0},  {"e13", "%", 145.7, -500.0, 500.0},
      {"e14", "-", -0.02, -3.0, 3.0},       {"e15", "%", 45.7, -100.0, 200.0},
      {"e16", "%", -13.8, -200.0, 200.0},   {"e17", "-", -0.083, -3.0, 3.0},
      {"c1", "%", -157.5, -1000.0, 1000.0}, {"c2", "-", 0.962, -10.0, 10.0},
      {"c3", "-", 1.016, -10.0, 10.0},      {"c4", "-", 0.854, -10.0, 10.0},
      {"c5", "-", 0.647, -10.0, 10.0},      {"c6", "-", 0.647, -10.0, 10.0},
      {"c7", "-", 1.037, -10.0, 10.0},
  }};
  static constexpr std::array<SignalSpec, 3> kInputs{
      {kEngineSpeedInputRpm, kManifoldPressureInputKpa, kLambdaInput}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{kThermalEfficiencyOutput}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* e, const T* x, T* y) {
    using std::pow;
    const T n = x[0] * kRadPerSecToRpm;
    const T pm = x[1] * kPaToKpa;
    const T& lambda = x[2];
    const double eta_thi = 100.0 * OttoEfficiency(c.compression_ratio, c.gamma);  // %
    const double bore_to_stroke = c.bore / c.stroke;
    const double vd_cc = c.DisplacementPerCylinder() * 1e6;
    const T eta_cr = e[0] * eta_thi + e[1] * c.compression_ratio;  // 4.63
    const T eta_lambda = e[2] + e[3] * lambda;                     // 4.65
    const T eta_pm = e[4] + e[5] * pow(pm / 101.3, e[6]);          // 4.66
    const T eta_n = e[7] + e[8] * pow(n, e[9]);                    // 4.67
    const T eta_bl = e[10] + e[11] * pow(bore_to_stroke, e[12]);   // 4.68
    const T eta_vd = e[13] + e[14] * pow(vd_cc, e[15]);            // 4.69
    const T percent = e[16] + e[17] * eta_cr + e[18] * eta_lambda + e[19] * eta_pm + e[20] * eta_n +
                      e[21] * eta_bl + e[22] * eta_vd;  // 4.70
    y[0] = percent / 100.0;
  }
};

}  // namespace mvemcal
