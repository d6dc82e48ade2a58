#pragma once
// Pressure-ratio functions f(Pm/P0) of the throttle flow (thesis 4.2.1.3, eqs 4.8-4.11),
// normalised so that f = 1 in choked flow and f(1) = 0.
//
// Flow reversal (Pm > P0, e.g. a closing throttle on a boosted or back-fired manifold) is
// handled with the sign of the flow, not with a NaN: the manifold becomes the upstream side,
// and mass flow scales with the upstream pressure, so relative to the forward reference
// P0-based flow,  f(pr) = -pr * f(1/pr)  for pr > 1 (upstream temperature differences
// neglected). This is continuous at pr = 1 where both sides are 0.
//
// Corrections to the printed equations:
// - 4.11 (Cho-Hedrick) is printed 1 - exp[9 (Pm/P0) - 1], which is 1 - e^8 < 0 at Pm = P0.
//   The source has 1 - exp[9 (Pm/P0 - 1)], which is 0 at Pm = P0; we use that, with the 9
//   as a fittable parameter.
// - 4.8's choke threshold is printed [2/(gamma+1)]^(gamma/gamma-1); read as the usual
//   (2/(gamma+1))^(gamma/(gamma-1)) = 0.5283 for gamma = 1.4.

#include "model/forms/form.h"

namespace mvemcal {

// Applies the flow-reversal rule above to a forward pressure function defined on [0, 1].
template <typename T, typename Forward>
T WithFlowReversal(const T& pr, Forward&& forward) {
  if (ScalarPart(pr) <= 1.0) return forward(pr);
  const T inverse = 1.0 / pr;
  return -pr * forward(inverse);
}

// Critical (choking) pressure ratio (2/(gamma+1))^(gamma/(gamma-1)).
inline double CriticalPressureRatio(double gamma) {
  return std::pow(2.0 / (gamma + 1.0), gamma / (gamma - 1.0));
}

// The isentropic standard (4.8), any gamma: the flow function normalised by its choked value.
template <typename T>
T IsentropicPressureFunction(const T& pr, double gamma) {
  using std::pow;
  using std::sqrt;
  return WithFlowReversal(pr, [gamma](const T& r) -> T {
    if (ScalarPart(r) <= CriticalPressureRatio(gamma)) return T(0.0 * r + 1.0);
    const double norm = std::sqrt(2.0 / (gamma - 1.0) *
                                  std::pow((gamma + 1.0) / 2.0, (gamma + 1.0) / (gamma - 1.0)));
    return norm * pow(r, 1.0 / gamma) * sqrt(1.0 - pow(r, (gamma - 1.0) / gamma));
  });
}

// Compressible orifice flow m = CdA * P0 / sqrt(R T0) * Psi(Pm/P0) (Modelica listing
// ThrottleMassFlow, appendix B), Psi = sqrt(gamma) (2/(gamma+1))^((gamma+1)/(2(gamma-1)))
// * f_isentropic; negative when Pm > P0 (reverse flow, see above). SI in and out.
template <typename T>
T OrificeMassFlow(const T& cd_area, const T& p0, const T& t0, const T& pm, double gamma,
                  double gas_constant) {
  using std::sqrt;
  const double psi_choked =
      std::sqrt(gamma) * std::pow(2.0 / (gamma + 1.0), (gamma + 1.0) / (2.0 * (gamma - 1.0)));
  return cd_area * p0 / sqrt(gas_constant * t0) * psi_choked *
         IsentropicPressureFunction(T(pm / p0), gamma);
}

struct IsentropicPressure {
  static constexpr const char* kId = "f.isentropic";
  static constexpr Slot kSlot = Slot::kPressure;
  static constexpr const char* kEquation = "4.8";
  static constexpr const char* kTitle = "isentropic standard (Moskwa)";
  static constexpr const char* kNote = "gamma from the engine; flow reversal by sign";
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 1> kInputs{{{"pressure_ratio", "-", "-", 0.05, 1.0}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"f", "-", "-", 0.0, 1.0}}};

  template <typename T>
  static void Evaluate(const Constants& c, const T* /*p*/, const T* x, T* y) {
    y[0] = IsentropicPressureFunction(x[0], c.gamma);
  }
};

struct CrossleyCookPressure {
  static constexpr const char* kId = "f.crossley_cook";
  static constexpr Slot kSlot = Slot::kPressure;
  static constexpr const char* kEquation = "4.9";
  static constexpr const char* kTitle = "Crossley-Cook";
  static constexpr const char* kNote = "flow reversal by sign";
  static constexpr std::array<ParamSpec, 0> kParams{};
  static constexpr std::array<SignalSpec, 1> kInputs{{{"pressure_ratio", "-", "-", 0.05, 1.0}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"f", "-", "-", 0.0, 1.0}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* /*p*/, const T* x, T* y) {
    using std::sqrt;
    y[0] = WithFlowReversal(x[0], [](const T& r) -> T {
      if (ScalarPart(r) <= 0.5) return T(0.0 * r + 1.0);
      return 2.0 * sqrt(r - r * r);
    });
  }
};

// 4.10 with p_c = (p1/p2)^(1/(p2-p1)) (the maximum of r^p1 - r^p2, so f is C^1 at the switch)
// and p_n = sqrt(p_c^p1 - p_c^p2), both derived from p1 and p2.
struct HendricksPressure {
  static constexpr const char* kId = "f.hendricks";
  static constexpr Slot kSlot = Slot::kPressure;
  static constexpr const char* kEquation = "4.10";
  static constexpr const char* kTitle = "Hendricks";
  static constexpr const char* kNote = "p_c and p_n derived from p1, p2; flow reversal by sign";
  static constexpr std::array<ParamSpec, 2> kParams{
      {{"p1", "-", 0.4404, 0.05, 1.5}, {"p2", "-", 2.3143, 1.6, 6.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{{"pressure_ratio", "-", "-", 0.05, 1.0}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"f", "-", "-", 0.0, 1.0}}};

  template <typename T>
  static T CriticalRatio(const T& p1, const T& p2) {
    using std::pow;
    return pow(p1 / p2, 1.0 / (p2 - p1));
  }

  // Powers through one logarithm and exponentials (r^p = exp(p ln r)): the same value to
  // rounding at a third of the cost of five pow calls (the simulator's hot path).
  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::exp;
    using std::log;
    using std::sqrt;
    const T& p1 = p[0];
    const T& p2 = p[1];
    const T log_pc = log(p1 / p2) / (p2 - p1);
    const T pc = exp(log_pc);
    const T pn = sqrt(exp(p1 * log_pc) - exp(p2 * log_pc));
    y[0] = WithFlowReversal(x[0], [&](const T& r) -> T {
      if (ScalarPart(r) < ScalarPart(pc)) return T(0.0 * r + 0.0 * pc + 1.0);
      const T log_r = log(r);
      return sqrt(exp(p1 * log_r) - exp(p2 * log_r)) / pn;
    });
  }
};

struct ChoHedrickPressure {
  static constexpr const char* kId = "f.cho_hedrick";
  static constexpr Slot kSlot = Slot::kPressure;
  static constexpr const char* kEquation = "4.11";
  static constexpr const char* kTitle = "Cho-Hedrick";
  static constexpr const char* kNote =
      "printed 1 - exp[9 pr - 1] corrected to 1 - exp[9 (pr - 1)] (zero at Pm = P0)";
  static constexpr std::array<ParamSpec, 1> kParams{{{"k", "-", 9.0, 0.5, 60.0}}};
  static constexpr std::array<SignalSpec, 1> kInputs{{{"pressure_ratio", "-", "-", 0.05, 1.0}}};
  static constexpr std::array<SignalSpec, 1> kOutputs{{{"f", "-", "-", 0.0, 1.0}}};

  template <typename T>
  static void Evaluate(const Constants& /*c*/, const T* p, const T* x, T* y) {
    using std::exp;
    const T& k = p[0];
    y[0] = WithFlowReversal(x[0], [&](const T& r) -> T { return 1.0 - exp(k * (r - 1.0)); });
  }
};

}  // namespace mvemcal
