#pragma once
// Validation three ways (DESIGN.md section 5, thesis chapter 6):
// - table 6.1: the MVEM with the fitted forms ("simulation") against the same MVEM with every
//   slot a lookup table built from the measured data ("experimental"), both run over the
//   scenario; at the steady end of each phase the throttle air mass flow, eta_v, eta_i, net
//   (brake) power, manifold pressure, throttle angle and brake torque, with error % =
//   (sim - exp) / sim * 100 (eq 6.5);
// - closure: for every measured steady operating point, the fitted model's steady state at
//   the measured throttle angle and speed (manifold pressure, air flow, brake torque) against
//   what was measured: median, 95th percentile and worst |error| per region of the map;
// - uncertainty: the parameter covariance of every slot carried into both tables by the
//   delta method (central differences of the steady-state solution), printed as a 95 %
//   +/- column; MonteCarloSpread checks it by sampling.
//
// The experimental model is given: the lookup-table model of fitters/tables/lookup_model.h.

#include <random>
#include <string>
#include <vector>

#include "data/dynolog/campaign.h"
#include "data/dynolog/dataset.h"
#include "data/scenario/replay.h"
#include "model/params/parameter_set.h"
#include "model/scenario/scenario.h"
#include "sim/mvem.h"
#include "sim/simulator.h"
#include "sim/steady_state.h"

namespace mvemcal {

// Eq 6.5: (simulation - experimental) / simulation * 100.
inline double ErrorPercent(double simulation, double experimental) {
  return (simulation - experimental) / simulation * 100.0;
}

struct Table61Row {
  std::string quantity;  // "throttle air mass flow"
  std::string unit;      // "kg/s"
  std::string scenario;  // case name
  std::string phase;     // "2000 rpm", "3000 rpm", "3000 rpm + load step"
  double time = 0.0;     // s, the phase end sampled
  double simulation = 0.0, experimental = 0.0, error_pct = 0.0;
  // The reference: a measured run's steady end (the median over the last 5 s of the phase),
  // or, where the dataset has no run of this case, the lookup-table model.
  std::string experimental_source;  // "measured run" | "lookup-table model"
  // The lookup-table model as a second reference, with its own error against the measured
  // run (eq 6.5 with the model in place of the simulation); NaN without a measured run.
  double lookup_model = NAN, lookup_error_pct = NAN;
  double simulation_u95 = 0.0;  // +/- of the simulation value (95 %, delta method)
  double error_u95 = 0.0;       // +/- of the error %
  // Empty, or why the +/- is not determined (NaN above): the rank-deficient parameters the
  // value depends on, "rank deficient: thermal: h1 h2 ...".
  std::string u95_note;
  // Empty, or the parameters at a bound the value moves with ("throttle: p1"): the +/- treats
  // them as free, as their intervals do, and a linearisation there cannot vouch for it.
  std::string u95_caveat;
};

struct ClosurePoint {
  int line = 0;  // of the log
  double speed_rpm = 0.0, angle_deg = 0.0;
  double measured_pm = 0.0, model_pm = 0.0, pm_u95 = 0.0;              // kPa
  double measured_flow = 0.0, model_flow = 0.0, flow_u95 = 0.0;        // kg/s
  double measured_torque = 0.0, model_torque = 0.0, torque_u95 = 0.0;  // N*m
  double pressure_ratio = 0.0;                                         // measured Pm / P0
  double throttle_pressure_ratio = 0.0;  // Pm over the throttle's upstream (inlet where logged)
  std::string region;  // speed band of the logged range, load by Pm/P0
  bool ok = false;
  std::string why;
  // Load-driven: the fitted model's steady state at the measured speed and brake torque
  // (with the point's lambda and spark), the way the scenario uses it.
  bool load_ok = false;
  double load_angle_deg = NAN, load_pm = NAN, load_flow = NAN;  // deg, kPa, kg/s
};

// The regions of the closure points, from the data: speed in three equal bands of the logged
// range (named with their edges, to 100 rpm), load by Pm/P0: part load below 0.6, high load
// to 1.05 (a naturally aspirated engine's wide-open points scatter just above 1), boost above;
// the regions present, in that order.
std::vector<std::string> AssignRegions(std::vector<ClosurePoint>* points);

struct ParameterSet;
// Nothing is clamped silently: for every map or table slot of `params`, how many of the
// points lie outside its nodes (where it holds the nearest edge's value), with its range.
std::vector<std::string> OutsideGridNotes(const ParameterSet& params,
                                          const std::vector<ClosurePoint>& points,
                                          const std::string& model);

struct ClosureSummary {
  std::string quantity, region;
  size_t points = 0;
  double median_abs_pct = 0.0, p95_abs_pct = 0.0, worst_pct = 0.0;  // worst: signed
  double median_u95_pct = 0.0;  // median +/- of the model value, % of measured (NaN: none)
  bool u95_computed = true;     // false: no +/- is computed for this quantity
};

// The fitted model against a measured run over the whole run, one quantity: RMS and largest
// |simulation - measured| at the run's samples (the first second left out: the logs' sensor
// lags start there from rest).
struct TransientError {
  std::string scenario, quantity, unit;
  size_t samples = 0;
  double rms = 0.0, max_abs = 0.0;
  double rms_pct = 0.0;  // RMS in % of the measured mean
};

// A measured run replayed on the fitted model (data/scenario/replay.h): the simulation on the
// run's time axis (shifted to start at 0) and its transient errors.
struct ReplayResult {
  std::string name;
  ReplayMode mode = ReplayMode::kSpeed;
  const DynoLog* run = nullptr;  // must outlive the result
  Trace simulation;
  std::vector<TransientError> errors;
};

struct ValidationOptions {
  std::vector<Scenario> scenarios = DefaultScenarios();
  bool uncertainty = true;
  SimulationOptions simulation;
};

struct ValidationResult {
  std::vector<Table61Row> table61;
  std::vector<ClosurePoint> closure_points;
  std::vector<ClosureSummary> closure;
  std::vector<Trace> simulation, experimental;  // one per scenario (experimental: the
                                                // lookup-table model)
  // The measured run of each scenario, or null; they point into the campaign given to
  // Validate, which must outlive the result.
  std::vector<const DynoLog*> measured;
  // The dataset's validation runs that name no scenario (a drive cycle, a user's own run),
  // replayed; their errors are also in `transient`.
  std::vector<ReplayResult> replays;
  std::vector<TransientError> transient;
  std::vector<std::string> notes;
};

// `reference` is the "experimental" model of table 6.1 (the lookup-table parameter set that
// fitters/tables/lookup_model.h estimates from the dataset); the validation compares the two
// parameter sets' models with each other and with the measured runs, and fits nothing.
// The closure's steady points are the campaign's.
ValidationResult Validate(const ParameterSet& params, const ParameterSet& reference,
                          const Campaign& campaign, const ValidationOptions& options = {});

// The steady quantities of table 6.1 at (speed, inputs) for a model, in the table's order.
std::vector<double> SteadyQuantities(const Mvem& model, double speed, const MvemInputs& inputs);
// The same of a solved steady point under FitJet (SteadySensitivity's q).
std::vector<FitJet> Table61QuantitiesJet(const MvemSignals<FitJet>& s, const FitJet& pm);
// Their names and units, in that order.
const std::vector<std::pair<std::string, std::string>>& Table61Quantities();

// Standard deviations of values by the delta method over every slot's covariance. A value
// that moves with a parameter the fit left undetermined (rank deficient, no standard error)
// has no standard deviation: NaN, and `undetermined` names those parameters by slot.
struct DeltaMethodResult {
  std::vector<double> std;
  std::vector<std::string> undetermined;  // per value: empty, or "rank deficient: ..."
  // Per value (JetDeltaMethod only): empty, or the parameters at a bound it moves with,
  // "throttle: p1".
  std::vector<std::string> at_bound;
};
// Of any values of the model computed under FitJet, with exact derivatives: f is called once
// unseeded (the values), then with the parameters seeded kSteadySeeds at a time
// (Mvem::SeedParameters); only directions below kSteadySeeds of its Jets are read. `values`
// (optional) gets the values. The curves of the report's bands (validation/bands.h) and the
// steady states below are both such values.
using ValuesJet = std::function<std::vector<FitJet>(const Mvem& seeded)>;
DeltaMethodResult JetDeltaMethod(const ParameterSet& params, const ValuesJet& f,
                                 std::vector<double>* values = nullptr);
// Of the quantities q of steady states (query after query, q's values each), with exact
// derivatives: Jets through the parameters and the implicit function theorem through the
// solve (sim/steady_state.h). `values` (optional) gets the quantities themselves, NaN where a
// query has no steady state.
DeltaMethodResult SteadyDeltaMethod(const ParameterSet& params,
                                    const std::vector<SteadyQuery>& queries,
                                    const SteadyQuantitiesJet& q,
                                    std::vector<double>* values = nullptr);
// Of any f(parameters), by central differences at 1e-2 standard errors (the reference the
// exact derivatives are tested against, and for values that are not steady states).
DeltaMethodResult DeltaMethod(const ParameterSet& params,
                              const std::function<std::vector<double>(const Mvem&)>& f);
// The same by Monte Carlo: `samples` parameter sets drawn from N(values, covariance) per slot.
std::vector<double> MonteCarloStd(const ParameterSet& params,
                                  const std::function<std::vector<double>(const Mvem&)>& f,
                                  int samples, unsigned long seed);

// The errors of `simulation` against the run at the run's samples (time - time_offset on the
// simulation's axis), for every quantity the run logged of manifold pressure, speed,
// throttle angle, throttle air flow and brake torque.
std::vector<TransientError> TransientErrors(const std::string& name, const DynoLog& run,
                                            const Trace& simulation, double time_offset);
// Replays `run` on `fitted`; InputError when the run lacks a column the mode needs, has
// under two samples, or its simulation stalls. AddReplay also appends it, and its errors to
// `transient`, to a result.
ReplayResult ReplayRun(const Mvem& fitted, const DynoLog& run, ReplayMode mode,
                       const std::string& name, const SimulationOptions& simulation = {});
// The same, or why the run cannot be replayed (an outcome: a dataset's log that cannot be
// replayed is noted, the others are replayed).
Expected<ReplayResult> TryReplayRun(const Mvem& fitted, const DynoLog& run, ReplayMode mode,
                                    const std::string& name,
                                    const SimulationOptions& simulation = {});
void AddReplay(const Mvem& fitted, const DynoLog& run, ReplayMode mode, const std::string& name,
               const SimulationOptions& simulation, ValidationResult* result);

// The scenario a log's metadata names ("# scenario: 3000 rpm"), or empty.
std::string ScenarioNameOf(const DynoLog& log);
// The dataset's measured run of a scenario case: a log feeding "validation" whose metadata
// names "scenario: <name>"; null when there is none.
const DynoLog* MeasuredRunFor(const Dataset& dataset, const std::string& scenario_name);

}  // namespace mvemcal
