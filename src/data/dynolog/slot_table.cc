#include "data/dynolog/slot_table.h"

#include <fmt/format.h>

#include "model/common/error.h"

namespace mvemcal {

const std::vector<SlotDescriptor>& SlotTable() {
  static const std::vector<std::string> kThrottleReads = {"throttle_angle", "manifold_pressure",
                                                          "air_mass_flow", "ambient_pressure",
                                                          "ambient_temperature"};
  static const std::vector<std::string> kLossReads = {"engine_speed", "manifold_pressure",
                                                      "brake_torque"};
  static const std::vector<SlotDescriptor> table = {
      {"throttle", Slot::kThrottleAngle, "throttle", kThrottleReads, SlotFeed::kSteady, 8, "", ""},
      {"pressure", Slot::kPressure, "throttle", kThrottleReads, SlotFeed::kSteady, 8, "", ""},
      {"ve",
       Slot::kVolumetricEfficiency,
       "ve",
       {"engine_speed", "manifold_pressure", "air_mass_flow", "manifold_temperature"},
       SlotFeed::kSteady,
       5,
       "volumetric efficiency [-]",
       "eta_v residual [-]"},
      {"thermal",
       Slot::kThermalEfficiency,
       "thermal",
       {"engine_speed", "manifold_pressure", "air_mass_flow", "brake_torque"},
       SlotFeed::kFiredAndMotoring,
       10,
       "brake power [W]",
       "brake power residual [W]"},
      {"friction", Slot::kFriction, "losses", kLossReads, SlotFeed::kMotoring, 3,
       "loss power, motoring [W]", "loss power residual [W]"},
      {"pumping", Slot::kPumping, "losses", kLossReads, SlotFeed::kMotoring, 3,
       "loss power, motoring [W]", "loss power residual [W]"},
      {"load",
       Slot::kLoad,
       "load",
       {"engine_speed", "load_power"},
       SlotFeed::kSteady,
       3,
       "load power [W]",
       "relative load power residual [-]"},
      {"manifold",
       Slot::kManifold,
       "manifold",
       {"time", "throttle_angle", "manifold_pressure", "engine_speed"},
       SlotFeed::kTimeSeries,
       20,
       "",
       ""},
      {"rotational",
       Slot::kRotational,
       "rotational",
       {"time", "engine_speed", "brake_torque"},
       SlotFeed::kTimeSeries,
       20,
       "",
       ""},
      {"fuel_film",
       Slot::kFuelFilm,
       "fuel_film",
       {"time", "air_mass_flow", "fuel_mass_flow", "lambda"},
       SlotFeed::kTimeSeries,
       20,
       "",
       ""},
  };
  return table;
}

const SlotDescriptor* FindSlotDescriptor(const std::string& name) {
  for (const SlotDescriptor& d : SlotTable()) {
    if (name == d.name) return &d;
  }
  return nullptr;
}

std::string SlotNamesList() {
  std::string list;
  for (const SlotDescriptor& d : SlotTable())
    list += (list.empty() ? "" : ", ") + std::string(d.name);
  return list;
}

const SlotDescriptor& SlotDescriptorOf(const std::string& name, const std::string& what) {
  if (const SlotDescriptor* d = FindSlotDescriptor(name)) return *d;
  throw InputError(
      fmt::format("{}: unknown slot '{}': expected one of {}", what, name, SlotNamesList()));
}

}  // namespace mvemcal
