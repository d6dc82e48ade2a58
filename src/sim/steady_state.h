#pragma once
// The algebraic steady state of the MVEM (dPm/dt = 0: throttle flow = engine flow; dw/dt = 0:
// brake power = load power), by bracketing root finds (Boost.Math TOMS 748):
// - closure: given a throttle angle and a speed (a measured operating point), the manifold
//   pressure where the flows balance, and the air flow and brake torque there;
// - loaded: given a speed and the load, the manifold pressure where brake power meets the
//   load, then the smallest throttle angle that passes that flow (the branch a PID reaches
//   opening from closed, also for a g that is not monotone).

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "sim/mvem.h"

namespace mvemcal {

// The signals at a state with the throttle forced to `angle` and the PID out of the way:
// the speed and Pm given, the other states the inputs' initial ones. In double or under
// FitJet (pm carrying derivatives, or the model's seeded parameters).
template <typename T = double>
MvemSignals<T> SignalsAt(const Mvem& model, double speed, double angle, const T& pm, MvemInputs u) {
  u.throttle_override = angle;
  const SimState x0 = model.InitialState(speed, u);
  std::array<T, kStates> x, dx;
  for (int i = 0; i < kStates; ++i) x[static_cast<size_t>(i)] = T(x0[static_cast<size_t>(i)]);
  x[kPm] = pm;
  MvemSignals<T> s;
  model.CalcTimeDerivatives(x.data(), u, dx.data(), &s);
  return s;
}

struct SteadyPoint {
  bool ok = false;
  std::string why;  // when not ok
  double speed = 0.0;
  double angle = 0.0;  // rad
  double manifold_pressure = 0.0;
  MvemSignals<double> signals{};
};

// One steady state to solve, as the three solvers below take it.
struct SteadyQuery {
  enum class Kind { kAtAngle, kAtLoad, kAtBrakePower };
  Kind kind = Kind::kAtLoad;
  double speed = 0.0;  // rad/s
  MvemInputs inputs;
  double angle = 0.0;        // rad, kAtAngle
  double brake_power = 0.0;  // W, kAtBrakePower
};

SteadyPoint SolveSteady(const Mvem& model, const SteadyQuery& query);

// Exact first derivatives of quantities of a solved steady point (`point`, from SolveSteady
// with `model` unseeded) along the parameter directions 0 .. kSteadySeeds - 1 that
// Mvem::SeedParameters gave `seeded`: q(signals, Pm) evaluated under FitJet, with the
// implicit function theorem through the balances the solve met (brake power = demand gives
// dPm, then throttle flow = engine flow the angle; at a given angle the flows give dPm).
// Only `a` and directions below kSteadySeeds of the returned Jets are meaningful. Like the
// solver, it takes the engine side (brake power) as independent of the throttle, which holds
// without EGR (with EGR the fresh-air share moves with the throttle flow).
inline constexpr int kSteadySeeds = FitJet::DIMENSION - 2;
using SteadyQuantitiesJet =
    std::function<std::vector<FitJet>(const MvemSignals<FitJet>&, const FitJet& manifold_pressure)>;
std::vector<FitJet> SteadySensitivity(const Mvem& seeded, const SteadyQuery& query,
                                      const SteadyPoint& point, const SteadyQuantitiesJet& q);

SteadyPoint SteadyStateAtAngle(const Mvem& model, double speed, double angle,
                               const MvemInputs& inputs);
SteadyPoint SteadyStateAtLoad(const Mvem& model, double speed, const MvemInputs& inputs);
// Load-driven closure: the steady state at speed that delivers `brake_power` [W] (a measured
// brake torque times speed) at the inputs' lambda and spark: throttle angle, Pm, air flow.
SteadyPoint SteadyStateAtBrakePower(const Mvem& model, double speed, double brake_power,
                                    const MvemInputs& inputs);

}  // namespace mvemcal
