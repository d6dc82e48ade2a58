#include "data/dynolog/log_uses.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

#include "model/units/quantities.h"

namespace mvemcal {

bool IsMotoring(const DynoLog& log) {
  for (std::string m : log.metadata) {
    std::transform(m.begin(), m.end(), m.begin(), [](unsigned char c) { return std::tolower(c); });
    if (m.find("motoring") != std::string::npos || m.find("fuel cut") != std::string::npos) {
      return true;
    }
  }
  if (!log.has("fuel_mass_flow")) return false;
  const Column& f = log.at("fuel_mass_flow");
  return std::all_of(f.begin(), f.end(), [](double v) { return v <= 1e-7; });
}

std::vector<LogUse> LogUses(const DynoLog& log) {
  const bool motoring = IsMotoring(log);
  std::vector<LogUse> uses;
  for (const SlotDescriptor& d : SlotTable()) {
    if (!d.manifest) continue;
    const std::string slot = d.name;
    LogUse use;
    use.slot = slot;
    std::vector<std::string> missing;
    for (const std::string& q : d.reads) {
      if (!log.has(q)) missing.push_back(q);
    }
    if (!missing.empty()) {
      std::string list;
      for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
      use.reason = "missing " + list;
    } else if (d.feed == SlotFeed::kFiredAndMotoring && motoring) {
      use.reason = "motoring log (fuel cut): no combustion";
    } else if (d.feed == SlotFeed::kMotoring && !motoring) {
      std::string thermal_missing;
      for (const std::string& q : SlotDescriptorOf("thermal", "LogUses").reads) {
        if (!log.has(q)) thermal_missing += (thermal_missing.empty() ? "" : ", ") + q;
      }
      use.feeds = thermal_missing.empty();
      use.reason = use.feeds ? "fired data: jointly with thermal (Willans structure)"
                             : "fired data without a motoring run needs the thermal columns "
                               "too: missing " +
                                   thermal_missing;
    } else if (d.feed == SlotFeed::kMotoring) {
      use.feeds = true;
      use.reason = "motoring: brake torque = -(friction + pumping)";
    } else {
      use.feeds = true;
      use.reason = log.is_time_series() && d.feed != SlotFeed::kTimeSeries
                       ? "steady-state windows of the time series"
                       : (log.is_time_series() ? "time series" : "steady points");
    }
    uses.push_back(std::move(use));
  }
  return uses;
}

std::string BoostWarning(const DynoLog& log) {
  if (!log.has("manifold_pressure") || log.has("throttle_inlet_pressure")) return "";
  const Column& pm = log.at("manifold_pressure");
  // Without an ambient column (and no engine to default it), the standard atmosphere.
  const Column* p0 = log.has("ambient_pressure") ? &log.at("ambient_pressure") : nullptr;
  size_t above = 0;
  double highest = 0.0;
  for (size_t i = 0; i < pm.size(); ++i) {
    const double ratio = pm[i] / (p0 != nullptr ? (*p0)[i] : 101325.0);
    above += ratio > 1.05 ? 1 : 0;
    highest = std::max(highest, ratio);
  }
  if (above == 0) return "";
  return fmt::format(
      "{}: {} of {} rows have a manifold pressure above 1.05 x ambient (up to {:.2f} x): a "
      "boosted engine? Map the pressure upstream of the throttle as throttle_inlet_pressure "
      "(and its temperature as throttle_inlet_temperature); without it the throttle's upstream "
      "pressure is taken to be the ambient",
      log.path, above, pm.size(), highest);
}

std::string NoThrottleGeometryWarning(const EngineSpec& engine) {
  if (engine.throttle.geometry_given) return "";
  return "engine.json has no throttle section (the geometry is unknown): the travel is taken "
         "as 0-90 deg, a logged throttle_position of 0-100 % is that equivalent angle, g is "
         "fitted over it (its parameters are not those of a physical angle), and the physical "
         "C_d x area forms are left out";
}

double MeanOrStandIn(const OperatingPoint& p, const std::string& quantity,
                     const EngineSpec& engine) {
  if (const auto it = p.mean.find(quantity); it != p.mean.end()) return it->second;
  const QuantityInfo* q = FindQuantity(quantity);
  if (q == nullptr) return NAN;
  if (!std::isnan(q->neutral)) return q->neutral;
  const std::string base = q->stands_in != nullptr ? q->stands_in : quantity;
  if (base == "ambient_pressure") return MeanOr(p, base, engine.ambient_pressure);
  if (base == "ambient_temperature") return MeanOr(p, base, engine.ambient_temperature);
  return NAN;
}

double MeanOr(const OperatingPoint& p, const std::string& quantity, double fallback) {
  const auto it = p.mean.find(quantity);
  return it == p.mean.end() ? fallback : it->second;
}

}  // namespace mvemcal
