#pragma once
// A slot's form id as its typed parts. One id per slot in parameters.json and in every fit
// result; this is the one place that cuts it into its forms and joins it back:
//   kSingle               ve.map, load.cubic, eta_i.hendricks, expr{...}
//   kThrottleProduct      G*F      values: M_thr, g's, f's
//   kThrottlePhysical     CD*AREA  values: C_d's (the area has none)
//   kThermalWithLosses    ETA-FRICTION-PUMPING  values: eta_i's, friction's, pumping's
//   kLosses               FRICTION+PUMPING      values: friction's, pumping's
// User forms (expr{...}) are parts like any other: separators inside braces do not cut.

#include <string>
#include <vector>

namespace mvemcal {

struct FormParts {
  enum class Kind { kSingle, kThrottleProduct, kThrottlePhysical, kThermalWithLosses, kLosses };
  Kind kind = Kind::kSingle;
  std::vector<std::string> ids;  // in the order of the slot's values

  // By its separators; the kind from the separator and, for a throttle, its first part
  // (cd.*: physical). Never throws: a caller that needs a kind checks it.
  static FormParts Parse(const std::string& id);
  static FormParts Throttle(const std::string& first, const std::string& second);
  static FormParts ThermalWithLosses(const std::string& eta, const std::string& friction,
                                     const std::string& pumping);
  static FormParts Losses(const std::string& friction, const std::string& pumping);

  // The id, joined back: Parse(id).id() == id.
  std::string id() const;
  const std::string& first() const { return ids.front(); }
};

}  // namespace mvemcal
