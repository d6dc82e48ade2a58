#pragma once
// Which fit slots a log can feed, from the columns it has (DESIGN.md section 4: "inferred
// from the columns present"), and what each slot needs (data/dynolog/slot_table.h).

#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "data/dynolog/slot_table.h"
#include "data/dynolog/steady_state.h"

namespace mvemcal {

struct LogUse {
  std::string slot;
  bool feeds = false;
  std::string reason;  // what it is fed with, or what is missing
};

// Fuel cut: fuel_mass_flow present and zero throughout, or the metadata says "motoring" or
// "fuel cut".
bool IsMotoring(const DynoLog& log);

std::vector<LogUse> LogUses(const DynoLog& log);

// The logs of a kind: the fired ones (not motoring), the motoring ones, or all
// (Campaign::PointsOf).
enum class LogKind { kAll, kFired, kMotoring };

// A warning when the log's manifold pressure rises above 1.05 x ambient (a boosted engine)
// but no throttle_inlet_pressure is logged: the throttle's upstream pressure is then taken to
// be the ambient, and Pm/P0 > 1 has no throttle flow. Empty otherwise.
std::string BoostWarning(const DynoLog& log);

// A warning when engine.json gives no throttle geometry (ThrottleSpec), empty otherwise.
std::string NoThrottleGeometryWarning(const EngineSpec& engine);

// A point's mean of a quantity, or `fallback` when its log lacks it.
double MeanOr(const OperatingPoint& p, const std::string& quantity, double fallback);

// A point's mean of a quantity, or what stands in for it where its log lacks it
// (QuantityInfo: the ambient for the throttle's inlet and the exhaust, lambda 1), the
// ambient itself engine.json's where not logged; NaN when nothing stands in.
double MeanOrStandIn(const OperatingPoint& p, const std::string& quantity,
                     const EngineSpec& engine);

}  // namespace mvemcal
