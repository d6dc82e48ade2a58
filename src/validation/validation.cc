// Validate: table 6.1, the replays and the closure in sequence (their own files:
// table61.cc, replays.cc, closure.cc; the delta method: uncertainty.cc).
#include "validation/validation.h"

#include <fmt/format.h>

#include <optional>

#include "validation/validation_steps.h"

namespace mvemcal {

ValidationResult Validate(const ParameterSet& params, const ParameterSet& reference,
                          const Campaign& campaign, const ValidationOptions& options) {
  const Dataset& dataset = campaign.dataset();
  ValidationResult result;
  const Mvem fitted = Mvem::FromParameterSet(params);
  // The reference model takes the parameter set's dynamics (manifold volume, inertia), so
  // the two differ by the static sub-models only.
  std::optional<Mvem> table;
  if (!reference.slots.empty()) {
    table = Mvem::FromParameterSet(reference);
    table->set_manifold_volume(fitted.manifold_volume());
    table->set_inertia(fitted.inertia());
  }
  for (const auto& [name, slot] : params.slots) {
    if (!slot.undetermined.empty()) {
      result.notes.push_back(fmt::format(
          "{}: {} of {} parameters have no standard error (the fit is rank deficient); every "
          "+/- of a value that depends on them reads \"not determined\", not a number",
          name, slot.undetermined.size(), slot.values.size()));
    }
  }

  if (params.has("load")) {
    validation::AddTable61(params, fitted, table ? &*table : nullptr, dataset, options, &result);
    validation::AddTransientErrors(options, &result);
  } else {
    result.notes.push_back(
        "table 6.1 and figures 6.1-6.6 not computed: no log feeds the load slot, so the "
        "chapter-6 scenarios (a PI speed controller against the dyno's road load) cannot be "
        "driven");
  }
  validation::AddReplays(fitted, dataset, options, &result);
  validation::AddClosure(params, fitted, campaign, options, &result);
  for (const ParameterSet* set : {&params, &reference}) {
    for (std::string& note : OutsideGridNotes(*set, result.closure_points,
                                              set == &params ? "fitted model" : "lookup-table model")) {
      result.notes.push_back(std::move(note));
    }
  }
  return result;
}

std::string ScenarioNameOf(const DynoLog& log) {
  for (const std::string& m : log.metadata) {
    const size_t at = m.find("scenario:");
    if (at == std::string::npos) continue;
    std::string name = m.substr(at + 9);
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(" \r") + 1);
    return name;
  }
  return "";
}

const DynoLog* MeasuredRunFor(const Dataset& dataset, const std::string& scenario_name) {
  const auto it = dataset.by_slot.find("validation");
  if (it == dataset.by_slot.end()) return nullptr;
  for (size_t i : it->second) {
    const DynoLog& log = dataset.logs[i];
    if (ScenarioNameOf(log) == scenario_name && log.has("time")) return &log;
  }
  return nullptr;
}

}  // namespace mvemcal
