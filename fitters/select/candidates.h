#pragma once
// The candidates of each slot for `mvemcal compare`, as ComparisonProblems:
// - throttle: every g form crossed with every f form, the physical C_d * A_thr forms, and
//   user expressions ("g = ..." crossed with every f, "f = ..." with every g);
// - pressure: every f form (and "f = ..." expressions) with one g form, scored against the
//   data and against the isentropic standard (rms and max |f - f_isentropic| on [0, 1]);
// - ve, thermal, friction, pumping, load: every form of the slot, maps included.
// The data are the same for every candidate of a problem: the throttle's points are those
// with Pm/P0 up to max_pressure_ratio (the rest carry no information on the throttle).

#include <map>
#include <string>
#include <vector>

#include "data/dynolog/campaign.h"
#include "data/dynolog/steady_state.h"
#include "fitters/select/compare.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/engine/engine_spec.h"

namespace mvemcal {

struct CandidateSelection {
  // Form ids to keep; empty or "all": every form. A throttle candidate G*F is kept when
  // G*F, G or F is listed.
  std::vector<std::string> forms;
  std::vector<std::string> expressions;  // "g = ...", "f = ..."
  std::map<std::string, double> start;   // start values of the expressions' parameters
  std::string pressure_g_form = DefaultFormId(Slot::kThrottleAngle);  // the pressure's g
  // The loss forms: fitted jointly with every eta_i candidate in the thermal comparison
  // (fired and motoring points in one problem), and each the companion of the other's
  // comparison (friction forms with `pumping_form`, pumping forms with `friction_form`).
  std::string friction_form = DefaultFormId(Slot::kFriction);
  std::string pumping_form = DefaultFormId(Slot::kPumping);
  // Loss parameters to hold fixed in the thermal comparison instead (none by default).
  std::map<std::string, double> fixed_losses;
};

ComparisonProblem ThrottleComparison(const ThrottlePoints& points, const Constants& constants,
                                     const CandidateSelection& selection,
                                     const ThrottleFitOptions& base);

ComparisonProblem PressureComparison(const ThrottlePoints& points, const Constants& constants,
                                     const CandidateSelection& selection,
                                     const ThrottleFitOptions& base);

// slot: ve, thermal, friction, pumping or load.
ComparisonProblem SlotComparison(const std::string& slot, const std::vector<OperatingPoint>& points,
                                 const EngineSpec& engine, const CandidateSelection& selection);
// The same, or why there is none: no candidate's inputs are in the logs.
Expected<ComparisonProblem> TrySlotComparison(const std::string& slot,
                                              const std::vector<OperatingPoint>& points,
                                              const EngineSpec& engine,
                                              const CandidateSelection& selection);

// The steady points a slot's fit takes from dyno logs, the same for `fit` and `compare`:
// thermal the fired points with the motoring ones (one problem for eta_i and the losses; a
// motoring point has no fuel, and neutral spark and lambda where its log has none: eta_i is
// multiplied by zero there), friction, pumping and losses the motoring points, every other
// slot all of them.
std::vector<OperatingPoint> SlotPointsFromLogs(const std::string& slot,
                                               const std::vector<DynoLog>& logs,
                                               const Campaign& campaign);
// The same of logs on their own (default steady-state options).
std::vector<OperatingPoint> SlotPointsFromLogs(const std::string& slot,
                                               const std::vector<DynoLog>& logs);

// The problem of any slot from dyno logs: throttle and pressure from the logs' steady
// throttle-flow points; ve, load from their operating points; friction and pumping from the
// motoring (fuel cut) logs; thermal from the fired logs, with the losses fitted to the
// motoring logs first and held fixed when there are any.
// The logs' points are the campaign's.
ComparisonProblem ProblemFromLogs(const std::string& slot, const std::vector<DynoLog>& logs,
                                  const Campaign& campaign, const EngineSpec& engine,
                                  CandidateSelection selection,
                                  const ThrottleFitOptions& throttle_base);
// The same, or why the campaign's logs give none (no points for the slot, no motoring log,
// a quantity they lack); a selection that names no candidate is an InputError.
Expected<ComparisonProblem> TryProblemFromLogs(const std::string& slot,
                                               const std::vector<DynoLog>& logs,
                                               const Campaign& campaign, const EngineSpec& engine,
                                               CandidateSelection selection,
                                               const ThrottleFitOptions& throttle_base);
// The same of logs on their own (default steady-state options).
ComparisonProblem ProblemFromLogs(const std::string& slot, const std::vector<DynoLog>& logs,
                                  const EngineSpec& engine, CandidateSelection selection,
                                  const ThrottleFitOptions& throttle_base);

}  // namespace mvemcal
