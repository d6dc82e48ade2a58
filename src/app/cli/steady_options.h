#pragma once
// --min-duration, --smoothing, --speed-tol, --pressure-tol, --throttle-tol and --flow-tol,
// declared once for every command that takes steady points from time series (inspect, fit,
// compare, validate, run): the steady-state windows (data/dynolog/steady_state.h) in the
// units an engineer reads them in. `inspect` with the same values shows the windows the
// others fit.

#include <CLI/CLI.hpp>

#include "data/dynolog/steady_state.h"

namespace mvemcal {

struct SteadyFlags {
  double min_duration = SteadyStateOptions{}.min_duration;  // s
  double smoothing = SteadyStateOptions{}.smoothing;        // s
  double speed_tolerance_rpm = 50.0;
  double pressure_tolerance_kpa = 2.0;
  double throttle_tolerance_deg = 0.5;
  double flow_tolerance_percent = 3.0;
  // The options in SI; the defaults are SteadyStateOptions' own. An InputError naming the
  // option when they are not valid.
  SteadyStateOptions Get() const;
};

void AddSteadyOptions(CLI::App* cmd, SteadyFlags* flags);

}  // namespace mvemcal
