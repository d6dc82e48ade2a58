#pragma once
// A measured run replayed as a scenario (`mvemcal validate --data RUN.csv`, and every
// validation log of a dataset that names no scenario): the run's own inputs drive the model,
// the rest of the log is what the model is held to.
// - speed (closed loop, the default): the model's PID follows the run's speed setpoint (its
//   `speed_setpoint` column, else the measured engine speed) against the dyno load the run
//   measured (`load_power`); throttle angle, Pm, air flow and torque come out;
// - throttle (open loop): the measured throttle angle against the measured load; speed, Pm,
//   air flow and torque come out;
// - dyno (a speed-controlled dyno run): the measured speed held by the dyno and the measured
//   throttle angle; Pm, air flow and torque come out. The replay for boosted runs: their
//   logged boost answers the throttle the engine had, which a model driven to another angle
//   (by its own controller, against a power load) would not get.
// A boosted run's logged throttle inlet and exhaust pressures are time-varying inputs.
// Time starts at the run's first sample; lambda and spark are the scenario defaults (the
// target lambda 1 and the engine's logged spark map).

#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "model/common/expected.h"
#include "model/scenario/scenario.h"

namespace mvemcal {

enum class ReplayMode { kSpeed, kThrottle, kDyno };

// "speed" | "throttle" | "dyno"; InputError otherwise.
ReplayMode ParseReplayMode(const std::string& text);
const char* ReplayModeName(ReplayMode mode);

// The quantities a replay needs from the log (for ReadOptions::required: a log without one
// is an InputError naming the column, before anything is simulated or written).
std::vector<std::string> ReplayColumns(ReplayMode mode);

// The run as a scenario named `name`. InputError (naming the file) for a missing column or a
// run shorter than two samples.
Scenario ReplayScenario(const DynoLog& run, ReplayMode mode, const std::string& name);
// The same, or why the run cannot be replayed.
Expected<Scenario> TryReplayScenario(const DynoLog& run, ReplayMode mode,
                                     const std::string& name);

}  // namespace mvemcal
