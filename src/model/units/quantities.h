#pragma once
// The canonical dyno-log quantities (DESIGN.md section 4) and the dimension of each, so a
// CSV header `manifold_pressure[kPa]` or a column map entry can be checked against it.

#include <string_view>
#include <vector>

#include "model/units/units.h"

namespace mvemcal {

struct QuantityInfo {
  const char* name;  // canonical column name
  Dimension dimension;
  const char* description;
};

// Every canonical quantity, in DESIGN.md order.
const std::vector<QuantityInfo>& CanonicalQuantities();
// The quantity with this canonical name, or nullptr.
const QuantityInfo* FindQuantity(std::string_view name);

}  // namespace mvemcal
