// `mvemcal simulate --params P.json [--scenario S.json] --out TRACE.csv`.

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>

#include "app/cli/commands.h"
#include "app/cli/option_checks.h"
#include "data/scenario/scenario_file.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/params/parameter_set.h"
#include "sim/mvem.h"
#include "sim/simulator.h"

namespace mvemcal {

void RegisterSimulateCommand(CLI::App& app) {
  struct Options {
    std::string params, scenario, out, manifold = "isothermal", fuel_film, stepper;
    double tolerance = 0.0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Run the fitted MVEM (PID speed control, dyno load) over a scenario");
  cmd->add_option("--params", o->params, "Parameter set JSON (mvemcal fit all)")->required();
  cmd->add_option("--scenario", o->scenario,
                  "Scenario JSON; default: the seed's chapter 6 (2000 rpm, ramps to 3000, 3500, "
                  "4000 and 5000 rpm at 60 s, load step at 100 s, 120 s)");
  cmd->add_option("--manifold", o->manifold, "isothermal or adiabatic")->capture_default_str();
  cmd->add_option("--fuel-film", o->fuel_film,
                  "Add a fuel-film state: fuel_film.aquino or fuel_film.hendricks_sorenson "
                  "(literature parameters unless the parameter set has a fuel_film slot)");
  cmd->add_option("--stepper", o->stepper,
                  "rosenbrock4 (default: exact Jacobian, for the stiff loop) or dopri5 "
                  "(Dormand-Prince 5(4)); overrides the scenario's");
  cmd->add_option("--tolerance", o->tolerance,
                  "Relative (and scaled absolute) tolerance; overrides the scenario's (default "
                  "1e-4)")
      ->check(FiniteIn(0, 0.1, OpenEnds::kBoth));
  cmd->add_option("--out", o->out, "Trace CSV: every state and signal over time")
      ->required()
      ->check(OutputFile());
  cmd->callback([o]() {
    const ParameterSet set = LoadParameterSet(o->params);
    Mvem model = Mvem::FromParameterSet(set);
    if (o->manifold == "adiabatic") {
      model.set_manifold(Mvem::Manifold::kAdiabatic);
    } else if (o->manifold != "isothermal") {
      throw InputError(
          fmt::format("--manifold: expected isothermal or adiabatic, got '{}'", o->manifold));
    }
    if (!o->fuel_film.empty() && model.fuel_film() == nullptr) {
      const FormInfo& f = RequireForm(o->fuel_film, Slot::kFuelFilm);
      model.set_fuel_film(f, f.DefaultParams());
    }
    std::vector<Scenario> scenarios =
        o->scenario.empty() ? DefaultScenarios() : LoadScenarios(o->scenario);
    if (!o->stepper.empty() && o->stepper != StepperName(Stepper::kRosenbrock4) &&
        o->stepper != StepperName(Stepper::kDormandPrince5)) {
      throw InputError(
          fmt::format("--stepper: expected rosenbrock4 or dopri5, got '{}'", o->stepper));
    }
    if (o->tolerance != 0.0 && !(o->tolerance > 0.0 && o->tolerance < 0.1)) {
      throw InputError(
          fmt::format("--tolerance: expected a number in (0, 0.1), got {}", o->tolerance));
    }
    for (Scenario& s : scenarios) {
      if (!o->stepper.empty()) {
        s.stepper = o->stepper == StepperName(Stepper::kRosenbrock4) ? Stepper::kRosenbrock4
                                                                     : Stepper::kDormandPrince5;
      }
      if (o->tolerance != 0.0) s.relative_tolerance = o->tolerance;
    }
    std::vector<Trace> traces;
    for (const Scenario& s : scenarios) {
      traces.push_back(Simulate(model, s));
      ThrowIfStalled(traces.back());  // exit 2, nothing written
    }
    WriteFileAtomically(o->out, TraceCsv(traces));
    for (const Trace& t : traces) {
      const TraceSample& end = t.samples.back();
      std::cout << fmt::format(
          "{:<12} {:>6} steps ({})  end: {:7.1f} rpm  Pm {:6.2f} kPa  throttle {:5.2f} deg  brake "
          "{:6.2f} kW\n",
          Printable(t.name), t.steps, StepperName(t.stepper), end.state[kSpeed] * kRadPerSecToRpm,
          end.state[kPm] * 1e-3, end.signals.throttle_angle * kRadToDeg,
          end.signals.brake_power * 1e-3);
    }
    std::cout << fmt::format("wrote {}\n", Printable(o->out));
  });
}

}  // namespace mvemcal
