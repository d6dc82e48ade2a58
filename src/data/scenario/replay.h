#pragma once
// A measured run replayed as a scenario (`mvemcal validate --data RUN.csv`, and every
// validation log of a dataset that names no scenario): the run's own inputs drive the model,
// the rest of the log is what the model is held to.
// - speed (closed loop, the default): the model's PID follows the run's speed setpoint (its
//   `speed_setpoint` column, else the measured engine speed) against the dyno load the run
//   measured (`load_power`); throttle angle, Pm, air flow and torque come out;
// - throttle (open loop): the measured throttle angle against the measured load; speed, Pm,
//   air flow and torque come out.
// Time starts at the run's first sample; lambda and spark are the scenario defaults (the
// target lambda 1 and the engine's logged spark map).

#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "model/scenario/scenario.h"

namespace mvemcal {

enum class ReplayMode { kSpeed, kThrottle };

// "speed" | "throttle"; InputError otherwise.
ReplayMode ParseReplayMode(const std::string& text);
const char* ReplayModeName(ReplayMode mode);

// The quantities a replay needs from the log (for ReadOptions::required: a log without one
// is an InputError naming the column, before anything is simulated or written).
std::vector<std::string> ReplayColumns(ReplayMode mode);

// The run as a scenario named `name`. InputError (naming the file) for a missing column or a
// run shorter than two samples.
Scenario ReplayScenario(const DynoLog& run, ReplayMode mode, const std::string& name);

}  // namespace mvemcal
