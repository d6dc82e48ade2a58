#pragma once
// The one orchestrator of estimation: every slot a dataset feeds is compared (candidates
// fitted, cross-validated, checked), one rule picks a candidate per slot, and the parameter
// set is assembled with the dynamics (manifold volume, crankshaft inertia), the spark map and
// the fuel film. `mvemcal fit all` writes its parameter set, `mvemcal run` validates and
// reports it; both run exactly this.
//
// The selection rule (ChooseCandidate), in order of the candidates' classes, each class by the
// ranking (cross-validated RMSE unless told otherwise):
//   1. plausible (every physics check passes on the data's envelope) and of full rank;
//   2. plausible, with unidentified directions;
//   3. of full rank, failing a physics check;
//   4. any other.
// User-expression candidates are never picked by the rule (the user names them with
// --form). A slot picked from class 3 or 4 is "not validated", and says so.

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "data/dynolog/campaign.h"
#include "data/dynolog/dataset.h"
#include "fitters/core/fit_result.h"
#include "fitters/select/compare.h"
#include "model/params/parameter_set.h"

namespace mvemcal {

struct CalibrationOptions {
  int folds = 5;
  unsigned long seed = 1;
  // slot -> candidate id to use instead of the rule's choice (an InputError when it is not
  // among the slot's converged candidates, or the slot is unknown).
  std::map<std::string, std::string> chosen;
  // Refit mode (replicas, a known choice): a slot in `chosen` compares that candidate alone,
  // and a slot not in it is skipped.
  bool only_chosen = false;
  // The dynamics (manifold volume, crankshaft inertia) and the fuel film; false: the static
  // slots and the spark map only.
  bool dynamics = true;
  // Also the lookup-table model, table 6.1's second reference (Calibration::lookup_tables),
  // where the campaign has what it needs (LookupTableModelLacks).
  bool lookup_tables = false;
  std::string command_line;  // recorded in each fit's provenance
  // Progress in [0, 1] with a stage name; the caller draws it (or not).
  std::function<void(double, const std::string&)> progress;
};

struct SlotChoice {
  std::string slot;  // throttle, pressure, ve, friction, pumping, thermal, load
  ComparisonResult result;
  int pick = -1;           // index into result.ranked; -1: nothing converged
  std::string why;         // how the pick was made, in words
  bool validated = false;  // picked from class 1 or 2, or by the user
  const CandidateScore* picked() const {
    return pick < 0 ? nullptr : &result.ranked[static_cast<size_t>(pick)];
  }
  // The fit the parameter set takes when it is not the ranked candidate's (the throttle's
  // refit at the cut chosen for its form; the ranking and its figures stay the comparison's,
  // every candidate on the same points), with its own observations and predictions.
  std::optional<FitResult> refit;
  std::vector<double> refit_observed, refit_predicted;
  std::vector<std::pair<std::string, std::vector<double>>> refit_inputs;
  // The picked candidate's fit as the parameter set has it: the refit, else the ranked one.
  const FitResult* kept() const {
    if (refit) return &*refit;
    return pick < 0 ? nullptr : &picked()->fit;
  }
};

struct Calibration {
  std::vector<SlotChoice> slots;  // the compared slots, in the order they were compared
  // The parameter set's fits by its slot name (throttle, ve, thermal, losses, load, spark,
  // manifold, rotational, fuel_film), each with its provenance.
  std::map<std::string, FitResult> fits;
  std::vector<std::string> dynamics;  // which of `fits` are dynamics (manifold, rotational)
  std::vector<std::string> warnings;
  // What the relaxed row checks let through in the logs (RelaxedWarnings; in `warnings` too,
  // and in the parameter set's provenance as "relaxed").
  std::vector<std::string> relaxed;
  // The lookup-table model when asked for and the campaign carries it; empty otherwise.
  ParameterSet lookup_tables;
  // The parameter set of these fits (typed: ToSlotParameters); ParameterSetToJson writes it.
  ParameterSet ToParameterSet(const EngineSpec& engine, const std::string& source) const;
  // "slot (form)" of every slot whose pick the rule could not validate, and every compared
  // slot where nothing converged.
  std::vector<std::string> NotValidated() const;
};

// Every free parameter of the fit has a standard error (the data determine each of them).
bool FullRank(const FitResult& fit);

// The rule above over a ranked comparison; sets pick, why and validated.
void ChooseCandidate(SlotChoice* choice);

// On the campaign's steady points (its steady-state options).
Calibration Calibrate(const Campaign& campaign, const CalibrationOptions& options);
// On a dataset's, with the default steady-state options.
Calibration Calibrate(const Dataset& dataset, const CalibrationOptions& options);

}  // namespace mvemcal
