// The simulator: the default chapter-6 scenario (120 s, one case per setpoint) on the
// parameter set of the bundled engine's committed report. scipy's solve_ivp takes about 19 ms
// (LSODA) and 37 ms (RK45) on the same equations on this kind of machine (the baseline).

#include <benchmark/benchmark.h>

#include "model/params/parameter_set.h"
#include "sim/mvem.h"
#include "sim/simulator.h"

namespace mvemcal {
namespace {

// The parameter set the main command (`mvemcal run`) chose for the bundled engine.
const Mvem& BundledModel() {
  static const Mvem model = Mvem::FromParameterSet(LoadParameterSet(
      std::string(MVEMCAL_SOURCE_DIR) + "/reports/reference-engine/parameters.json"));
  return model;
}

// One case of the default scenario with its default stepper (Rosenbrock 4(3), the Jet's
// Jacobian) and tolerance; /dopri5 the same case with Dormand-Prince 5(4) at the same
// tolerance, the baseline of the same process.
void SimulateCase(benchmark::State& state, Stepper stepper) {
  const Mvem& model = BundledModel();
  Scenario scenario = DefaultScenarios()[static_cast<size_t>(state.range(0))];
  scenario.stepper = stepper;
  SimulationOptions options;
  options.record = false;
  Trace trace;
  for (auto _ : state) {
    trace = Simulate(model, scenario, options);
    benchmark::DoNotOptimize(trace.final_state);
  }
  state.SetLabel(scenario.name);
  state.counters["steps"] = static_cast<double>(trace.steps);
  state.counters["rhs"] = static_cast<double>(trace.rhs_evaluations);
  state.counters["jacobians"] = static_cast<double>(trace.jacobian_evaluations);
  state.counters["real_time_factor"] = benchmark::Counter(
      scenario.end_time * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
void BM_SimulateChapter6(benchmark::State& state) { SimulateCase(state, Stepper::kRosenbrock4); }
void BM_SimulateChapter6Dopri5(benchmark::State& state) {
  SimulateCase(state, Stepper::kDormandPrince5);
}
BENCHMARK(BM_SimulateChapter6)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimulateChapter6Dopri5)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_MvemDerivatives(benchmark::State& state) {
  const Mvem& model = BundledModel();
  const Scenario scenario = DefaultScenarios()[0];
  const MvemInputs u = ScenarioInputs(model, scenario, 30.0, 0.0);
  SimState x = model.InitialState(2000.0 / kRadPerSecToRpm, u);
  x[kPm] = 40e3;
  SimState dx;
  for (auto _ : state) {
    model.CalcTimeDerivatives(x.data(), u, dx.data(), static_cast<MvemSignals<double>*>(nullptr));
    benchmark::DoNotOptimize(dx);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_MvemDerivatives);

}  // namespace
}  // namespace mvemcal
