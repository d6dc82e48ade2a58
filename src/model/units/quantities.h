#pragma once
// The canonical dyno-log quantities (DESIGN.md section 4), each declared once: its dimension
// (a CSV header `manifold_pressure[kPa]` or a column map entry is checked against it), what
// a value must be and what a test cell plausibly logs (the reader's row checks and unit-slip
// hints), and what stands in for it where a log lacks it. Adding a quantity is one row.

#include <limits>
#include <string_view>
#include <vector>

#include "model/units/units.h"

namespace mvemcal {

// What a logged value of a quantity must be, in SI: within [lower, upper] (lower exclusive
// when strict), said as `expected`; and what a test cell logs, beyond which a value is most
// likely a unit slip, named with the units of the dimension (`alternatives`) that would make
// it plausible (the one nearest to `typical` first).
struct QuantityLimits {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool strict_lower = false;
  const char* expected = nullptr;  // null: any finite value
  double plausible_lower = -std::numeric_limits<double>::infinity();
  double plausible_upper = std::numeric_limits<double>::infinity();
  const char* plausible = nullptr;  // null: no plausibility check
  double typical = 1.0;
  std::vector<const char*> alternatives;
};

struct QuantityInfo {
  const char* name;  // canonical column name
  Dimension dimension;
  const char* description;
  QuantityLimits limits;
  // Where a log lacks it: the quantity whose value stands in for it (the throttle's inlet and
  // the exhaust at the ambient), or a neutral value (lambda 1); neither: it is needed.
  const char* stands_in = nullptr;
  double neutral = std::numeric_limits<double>::quiet_NaN();
};

// Every canonical quantity, in DESIGN.md order.
const std::vector<QuantityInfo>& CanonicalQuantities();
// The quantity with this canonical name, or nullptr.
const QuantityInfo* FindQuantity(std::string_view name);

}  // namespace mvemcal
