#pragma once
// Physics checks of a form with given parameters (DESIGN.md section 5). A form can fit the
// data and still make no physical sense; these checks say so instead of letting published
// or fitted coefficients through silently:
// - every output finite and inside its declared plausible range over the input envelope
//   (g in [0, 1] where normalised, 0 <= f <= 1, eta_v in [0.2, 1.3], eta_i in [0, 0.5],
//   losses and load >= 0, wall fraction in [0, 1], time constants > 0, ...);
// - throttle_angle: g monotone on [closed, open], and g(open) = 1 where normalised;
// - throttle_area: monotone, at most the bore area;
// - pressure: f(1) = 0 and f non-increasing on [0, 1];
// - thermal: eta_i below the Otto limit 1 - r^(1 - gamma).
// The throttle angle is sampled over the engine's [closed, open]; other inputs over the
// given envelope (the data's) or their declared one.

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "model/forms/registry.h"

namespace mvemcal {

struct Finding {
  std::string check;    // "range", "monotone", "normalised", "f(1)=0", "otto", "finite"
  std::string message;  // one readable sentence with the worst offending point
};

struct PlausibilityReport {
  std::string form_id;
  std::vector<Finding> findings;
  bool plausible() const { return findings.empty(); }
};

// The range of an input to check over, by input name ("manifold_pressure": [lo, hi], SI):
// the data's own envelope, where a fit's checks belong. Inputs it does not name keep their
// declared envelope; the throttle angle is always [closed, open], the pressure ratio [0, 1].
using InputEnvelope = std::map<std::string, std::pair<double, double>>;

PlausibilityReport CheckPlausibility(const FormInfo& form, const std::vector<double>& params,
                                     const Constants& constants,
                                     const InputEnvelope& envelope = {});

// "12.5 deg", "3000 rpm", "45 kPa", "0.3 -": a value in SI shown in the unit an engineer reads.
std::string FormatForHumans(double si_value, const std::string& si_unit);

}  // namespace mvemcal
