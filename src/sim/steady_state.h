#pragma once
// The algebraic steady state of the MVEM (dPm/dt = 0: throttle flow = engine flow; dw/dt = 0:
// brake power = load power), by bracketing root finds (Boost.Math TOMS 748):
// - closure: given a throttle angle and a speed (a measured operating point), the manifold
//   pressure where the flows balance, and the air flow and brake torque there;
// - loaded: given a speed and the load, the manifold pressure where brake power meets the
//   load, then the smallest throttle angle that passes that flow (the branch a PID reaches
//   opening from closed, also for a g that is not monotone).

#include <string>

#include "sim/mvem.h"

namespace mvemcal {

struct SteadyPoint {
  bool ok = false;
  std::string why;  // when not ok
  double speed = 0.0;
  double angle = 0.0;  // rad
  double manifold_pressure = 0.0;
  MvemSignals<double> signals{};
};

SteadyPoint SteadyStateAtAngle(const Mvem& model, double speed, double angle,
                               const MvemInputs& inputs);
SteadyPoint SteadyStateAtLoad(const Mvem& model, double speed, const MvemInputs& inputs);
// Load-driven closure: the steady state at speed that delivers `brake_power` [W] (a measured
// brake torque times speed) at the inputs' lambda and spark: throttle angle, Pm, air flow.
SteadyPoint SteadyStateAtBrakePower(const Mvem& model, double speed, double brake_power,
                                    const MvemInputs& inputs);

}  // namespace mvemcal
