#include "app/cli/steady_options.h"

#include "app/cli/option_checks.h"

#include <cmath>
#include <string>

#include "model/common/error.h"

namespace mvemcal {

SteadyStateOptions SteadyFlags::Get() const {
  constexpr double kPi = 3.14159265358979323846;
  SteadyStateOptions s;
  s.min_duration = min_duration;
  s.smoothing = smoothing;
  // A flag at its default keeps SteadyStateOptions' own value (0.00873 rad is the library's
  // 0.5 deg), so a command without the flags fits what the library fits.
  if (speed_tolerance_rpm != 50.0) s.speed_tolerance = speed_tolerance_rpm * 2.0 * kPi / 60.0;
  if (pressure_tolerance_kpa != 2.0) s.pressure_tolerance = pressure_tolerance_kpa * 1e3;
  if (throttle_tolerance_deg != 0.5) s.throttle_tolerance = throttle_tolerance_deg * kPi / 180.0;
  if (flow_tolerance_percent != 3.0) s.flow_tolerance = flow_tolerance_percent / 100.0;
  std::string why;
  if (!s.IsValid(&why)) throw InputError("steady-state options: " + why);
  return s;
}

void AddSteadyOptions(CLI::App* cmd, SteadyFlags* f) {
  const char* group = "Steady-state windows";
  cmd->add_option("--min-duration", f->min_duration, "Steady window minimum duration [s]")
      ->check(FiniteIn(0, 3600, OpenEnds::kLow))
      ->capture_default_str()
      ->group(group);
  cmd->add_option("--smoothing", f->smoothing, "Moving-average width before the checks [s]")
      ->check(FiniteIn(0, 600))
      ->capture_default_str()
      ->group(group);
  cmd->add_option("--speed-tol", f->speed_tolerance_rpm, "Steady: max - min of speed [rpm]")
      ->check(FiniteIn(0, 1000, OpenEnds::kLow))
      ->capture_default_str()
      ->group(group);
  cmd->add_option("--pressure-tol", f->pressure_tolerance_kpa, "Steady: max - min of Pm [kPa]")
      ->check(FiniteIn(0, 100, OpenEnds::kLow))
      ->capture_default_str()
      ->group(group);
  cmd->add_option("--throttle-tol", f->throttle_tolerance_deg,
                  "Steady: max - min of throttle [deg]")
      ->check(FiniteIn(0, 90, OpenEnds::kLow))
      ->capture_default_str()
      ->group(group);
  cmd->add_option("--flow-tol", f->flow_tolerance_percent,
                  "Steady: (max - min)/min of air flow [%]")
      ->check(FiniteIn(0, 100, OpenEnds::kLow))
      ->capture_default_str()
      ->group(group);
}

}  // namespace mvemcal
