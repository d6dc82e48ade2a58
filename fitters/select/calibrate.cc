#include "fitters/select/calibrate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "fitters/dynamic/fuel_film_fit.h"
#include "fitters/dynamic/manifold_fit.h"
#include "fitters/select/candidates.h"
#include "fitters/slots/fit_all.h"
#include "fitters/slots/pressure_cut.h"
#include "fitters/tables/lookup_model.h"
#include "model/common/error.h"
#include "model/expression/expression_form.h"
#include "model/forms/form_parts.h"
#include "model/params/parameter_set.h"
#include "mvemcal/version.h"
#include "sim/mvem.h"

namespace mvemcal {
namespace {

// No unidentified direction: every free parameter has a standard error (a rank-deficient fit
// leaves the ones an undetermined combination involves without). Not fit.rank against the
// parameter count: a normalised g has one parameter set by g(open) = 1, outside the rank.

// The part of a composite candidate id ("G*F", "F+P") at `index`, or "" when it has fewer.
std::string PartOf(const std::string& id, size_t index) {
  const FormParts parts = FormParts::Parse(id);
  return index < parts.ids.size() ? parts.ids[index] : std::string();
}

}  // namespace

// Every free parameter has a standard error.
bool FullRank(const FitResult& fit) {
  return std::all_of(fit.params.begin(), fit.params.end(), [](const ParameterEstimate& p) {
    return p.fixed || std::isfinite(p.std_error);
  });
}

void ChooseCandidate(SlotChoice* c) {
  const std::vector<CandidateScore>& ranked = c->result.ranked;
  c->pick = -1;
  c->validated = false;
  // Classes 1-4 of the rule (calibrate.h), the best-ranked candidate of the first non-empty.
  auto class_of = [](const CandidateScore& s) {
    const bool plausible = s.findings.empty();
    const bool full = FullRank(s.fit);
    return plausible && full ? 1 : plausible ? 2 : full ? 3 : 4;
  };
  int best_class = 5;
  for (size_t i = 0; i < ranked.size(); ++i) {
    if (ranked[i].id.find("expr{") != std::string::npos) continue;
    const int k = class_of(ranked[i]);
    if (k < best_class) {
      best_class = k;
      c->pick = static_cast<int>(i);
    }
  }
  if (c->pick < 0) {
    c->why = ranked.empty() ? "no candidate converged" : "only user expressions converged";
    return;
  }
  const std::string by = "best by " + c->result.rank_by;
  const bool first = c->pick == 0;
  const std::string best = ranked.front().id;
  c->validated = best_class <= 2;
  switch (best_class) {
    case 1:
      c->why = first ? by
                     : fmt::format(
                           "{} among the plausible candidates of full rank ({}, ranked "
                           "first, fails a physics check or is rank deficient)",
                           by, best);
      break;
    case 2:
      c->why = fmt::format(
          "{} among the plausible candidates; no plausible candidate is of full rank: use its "
          "predictions, not its separate parameter values",
          by);
      break;
    default:
      c->why = fmt::format("{}; NOT VALIDATED: no candidate passes every physics check", by);
  }
}

namespace {

void ChooseByUser(const std::string& id, SlotChoice* c) {
  for (size_t i = 0; i < c->result.ranked.size(); ++i) {
    if (c->result.ranked[i].id == id) {
      c->pick = static_cast<int>(i);
      c->validated = true;
      c->why = "chosen by the user";
      return;
    }
  }
  throw InputError(
      fmt::format("--form {}={}: not among the converged candidates of {}", c->slot, id, c->slot));
}

// --form SLOT=ID names a compared slot.
void CheckChosenSlots(const std::map<std::string, std::string>& chosen) {
  for (const auto& [slot, id] : chosen) {
    const SlotDescriptor* d = FindSlotDescriptor(slot);
    if (d == nullptr || !d->compared) {
      throw InputError(fmt::format("--form {}={}: unknown slot '{}': expected {}", slot, id, slot,
                                   ComparedSlotNames()));
    }
  }
}

// Every log the manifest lists for the slot, each set of measurements once (the bundled
// campaign's second throttle log is the first one's points in foreign names; each twin a
// warning, for the slot that has them as its own); the thermal problem takes the motoring
// logs too (the losses: one problem).
std::vector<DynoLog> SlotLogs(const Dataset& d, const SlotDescriptor& slot,
                              std::vector<std::string>* warnings) {
  if (std::string(slot.logs_of) != slot.name) warnings = nullptr;
  std::vector<std::string> twins;
  std::vector<DynoLog> logs =
      d.DistinctLogsFor(slot.logs_of, warnings != nullptr ? &twins : nullptr);
  if (warnings != nullptr) {
    warnings->insert(warnings->end(), twins.begin(), twins.end());
    for (const DynoLog& log : logs) {
      if (const std::string boost = BoostWarning(log);
          slot.fitter == SlotFitter::kThrottle && !boost.empty()) {
        warnings->push_back(boost);
      }
    }
    if (const std::string travel = NoThrottleGeometryWarning(d.engine);
        slot.fitter == SlotFitter::kThrottle && !travel.empty()) {
      warnings->push_back(travel);
    }
  }
  if (slot.feed == SlotFeed::kFiredAndMotoring) {
    for (const DynoLog& m : d.LogsFor(SlotDescriptorOf("losses", "calibrate").logs_of)) {
      const bool listed =
          std::any_of(logs.begin(), logs.end(), [&](const DynoLog& l) { return l.path == m.path; });
      if (IsMotoring(m) && !listed) logs.push_back(m);
    }
  }
  return logs;
}

// The candidates that compare a known choice: the throttle's G*F as it is; a composite of
// the other slots with its parts (each comparison lists the forms of its own slot: eta_i-F-P,
// F+P).
std::vector<std::string> FormsOfChoice(const std::string& id, const SlotDescriptor& slot) {
  std::vector<std::string> forms = {id};
  if (slot.fitter == SlotFitter::kThrottle) return forms;
  for (const std::string& part : FormParts::Parse(id).ids) forms.push_back(part);
  return forms;
}

// What the next comparisons take from a choice: the pressure slot is ranked with the chosen
// g, the thermal slot fits the chosen friction and pumping forms.
void CarryChoice(const SlotChoice& choice, CandidateSelection* selection) {
  const CandidateScore* p = choice.picked();
  if (p == nullptr) return;
  const std::string& id = p->id;
  switch (SlotDescriptorOf(choice.slot, "calibrate").family) {
    case Slot::kThrottleAngle:
      if (id.rfind("cd.", 0) != 0) selection->pressure_g_form = PartOf(id, 0);
      break;
    case Slot::kFriction:
      selection->friction_form = PartOf(id, 0);
      break;
    case Slot::kPumping:
      selection->pumping_form = PartOf(id, 1);
      break;
    default:
      break;
  }
}

// The picked throttle candidate refitted as `mvemcal fit throttle --form ID` fits it: at the
// pressure-ratio cut chosen for it (pressure_cut.h; the comparison ranks every candidate at
// one cut). Returns the cut (the comparison's when the pick is a user expression).
double RefitThrottleAtItsCut(const std::vector<DynoLog>& logs, const Campaign& campaign,
                             SlotChoice* choice) {
  const EngineSpec& engine = campaign.engine();
  const CandidateScore& picked = choice->result.ranked[static_cast<size_t>(choice->pick)];
  ThrottleFitOptions o;
  const double compared = o.max_pressure_ratio.value_or(CutChoiceOptions{}.fallback);
  if (picked.id.find("expr{") != std::string::npos) return compared;
  const FormParts parts = FormParts::Parse(picked.id);
  o.physical = parts.ids.at(0).rfind("cd.", 0) == 0;
  (o.physical ? o.cd_form : o.g_form) = parts.ids.at(0);
  (o.physical ? o.area_form : o.f_form) = parts.ids.at(1);
  const ThrottlePoints points =
      ThrottlePointsFromLogs(logs, campaign, engine.ambient_pressure, engine.ambient_temperature);
  const Constants c = engine.FormConstants();
  const PressureRatioCut cut = ChoosePressureRatioCut(points, c, o);
  o.max_pressure_ratio = cut.chosen;
  FitResult refit = FitThrottle(points, c, o);
  // The comparison's fit stands unless the refit converged with a positive scale (its
  // ranking scores, checks and predictions are of the comparison's cut).
  if (!refit.converged() || refit.params.empty() || !(refit.params[0].value > 0.0)) {
    return compared;
  }
  refit.notes.insert(refit.notes.begin(), cut.Describe());
  // Its own points (those at or below its cut) and its predictions there, for the report's
  // diagnostics of the kept fit.
  std::vector<size_t> rows;
  for (size_t i = 0; i < points.size(); ++i) {
    if (points.pressure_ratio[i] <= cut.chosen) rows.push_back(i);
  }
  const ThrottlePoints own = SubsetOf(points, rows);
  std::vector<double> values;
  for (const ParameterEstimate& p : refit.params) values.push_back(p.value);
  choice->refit_predicted = PredictThrottle(own, c, o, values);
  choice->refit_observed = own.flow;
  choice->refit_inputs = ThrottleInputs(own);
  choice->why += fmt::format(
      "; fitted at Pm/P0 <= {:g}, the cut chosen for it (ranked, with the other candidates, at "
      "{:g})",
      cut.chosen, compared);
  choice->refit = std::move(refit);
  return cut.chosen;
}

// The run's progress, when the options take it.
void Progress(const CalibrationOptions& o, double f, const std::string& what) {
  if (o.progress) o.progress(f, what);
}

// A fit kept in the calibration under `slot`, stamped with the version and the command line.
void Keep(const CalibrationOptions& o, const std::string& slot, FitResult fit, Calibration* cal) {
  fit.slot = slot;
  fit.version = kVersion;
  fit.command_line = o.command_line;
  cal->fits[slot] = std::move(fit);
}

// One compared slot's comparison and its choice, carried into `selection` and kept in `cal`
// (nothing when the slot has no logs, is not chosen under only_chosen, or is not compared).
void CompareSlot(const Campaign& campaign, const SlotDescriptor* s, const CalibrationOptions& o,
                 const CompareOptions& copts, CandidateSelection* selection,
                 std::optional<double>* throttle_cut, Calibration* cal) {
  const Dataset& d = campaign.dataset();
  const std::string slot = s->name;
  if (d.by_slot.count(s->logs_of) == 0) return;
  const std::vector<DynoLog> logs = SlotLogs(d, *s, &cal->warnings);
  if (o.only_chosen) {
    const auto it = o.chosen.find(slot);
    if (it == o.chosen.end()) return;
    selection->forms = FormsOfChoice(it->second, *s);
  }
  SlotChoice choice;
  choice.slot = slot;
  ThrottleFitOptions throttle;  // the pressure slot is ranked at the throttle fit's cut
  if (s->family == Slot::kPressure) throttle.max_pressure_ratio = *throttle_cut;
  Expected<ComparisonProblem> built =
      TryProblemFromLogs(slot, logs, campaign, d.engine, *selection, throttle);
  if (!built.ok()) {
    cal->warnings.push_back(fmt::format("{}: not compared: {}", slot, built.why().what()));
    return;
  }
  const ComparisonProblem& problem = built.value();
  // More folds than points is the user's option, not the data's: the run stops.
  if (static_cast<size_t>(copts.folds) > problem.observed.size()) {
    throw InputError(fmt::format("--cv {}: more folds than the {} points of the {} comparison",
                                 copts.folds, problem.observed.size(), slot));
  }
  choice.result = Compare(problem, copts);
  if (const auto it = o.chosen.find(slot); it != o.chosen.end()) {
    ChooseByUser(it->second, &choice);
  } else {
    ChooseCandidate(&choice);
  }
  if (s->family == Slot::kThrottleAngle && choice.picked() != nullptr) {
    *throttle_cut = RefitThrottleAtItsCut(logs, campaign, &choice);
  }
  if (choice.picked() != nullptr && !choice.validated) {
    cal->warnings.push_back(
        fmt::format("{}: not validated: every candidate fails a physics "
                    "check; using {}",
                    slot, choice.picked()->id));
  }
  CarryChoice(choice, selection);
  cal->slots.push_back(std::move(choice));
}

// The compared slots in the table's order (pressure after throttle: it is ranked with the
// chosen g; thermal after friction and pumping: it fits their chosen forms), each compared.
void CompareSlots(const Campaign& campaign, const CalibrationOptions& o,
                  const CompareOptions& copts, Calibration* cal) {
  CandidateSelection selection;
  std::vector<const SlotDescriptor*> compared;
  for (const SlotDescriptor& s : SlotTable()) {
    if (s.compared) compared.push_back(&s);
  }
  double step = 0.0;
  std::optional<double> throttle_cut;
  for (const SlotDescriptor* s : compared) {
    Progress(o, 0.9 * step++ / static_cast<double>(compared.size()),
             "compare " + std::string(s->name));
    CompareSlot(campaign, s, o, copts, &selection, &throttle_cut, cal);
  }
}

// The parameter set's static slots from the choices. The losses travel with the thermal
// fit (one problem); a separate losses slot only where no thermal fit has them.
void KeepStaticSlots(const CalibrationOptions& o, Calibration* cal) {
  for (const SlotChoice& c : cal->slots) {
    const std::string parameters = SlotDescriptorOf(c.slot, "calibrate").parameters;
    if (c.picked() != nullptr && !parameters.empty()) Keep(o, parameters, *c.kept(), cal);
  }
  // The thermal fit's own losses (ETA-F-P, three parts, as the simulator takes them).
  if (cal->fits.count("thermal") != 0 &&
      FormParts::Parse(cal->fits.at("thermal").form_id).ids.size() == 3) {
    cal->fits.erase("losses");
  }
}

// A dynamic slot's fit kept (a dynamics slot listed as one), or a warning that engine.json's
// values stand where it fails.
void FitDynamicSlot(const CalibrationOptions& o, const std::string& slot, bool is_dynamics,
                    const std::function<FitResult()>& fit, Calibration* cal) {
  Progress(o, 0.92, "fit " + slot);
  FitResult result = fit();
  if (!result.fitted()) {
    cal->warnings.push_back(fmt::format("{}: not fitted ({}); {}", slot, result.message,
                                        SlotDescriptorOf(slot, "calibrate").when_absent));
    return;
  }
  Keep(o, slot, std::move(result), cal);
  if (is_dynamics) cal->dynamics.push_back(slot);
}

// The spark map, the dynamics (manifold, rotational) and the fuel film; engine.json's values
// where they fail.
void FitDynamicSlots(const Campaign& campaign, const CalibrationOptions& o, Calibration* cal) {
  const Dataset& d = campaign.dataset();
  if (d.by_slot.count(SlotDescriptorOf("spark", "calibrate").logs_of) != 0)
    FitDynamicSlot(
        o, "spark", false, [&] { return FitSparkMap(campaign); }, cal);
  if (!o.dynamics) return;
  const std::vector<DynoLog> manifold_logs = d.LogsFor("manifold");
  if (!manifold_logs.empty() && cal->fits.count("throttle") != 0 && cal->fits.count("ve") != 0) {
    FitDynamicSlot(
        o, "manifold", true,
        [&] {
          return FitManifoldVolume(manifold_logs, Mvem::FromPartialParameterSet(
                                                      cal->ToParameterSet(d.engine, d.directory)));
        },
        cal);
  }
  const std::vector<DynoLog> rotational_logs = d.LogsFor("rotational");
  if (!rotational_logs.empty()) {
    FitDynamicSlot(
        o, "rotational", true, [&] { return FitCrankshaftInertia(rotational_logs); }, cal);
  }
  const std::vector<DynoLog> film_logs = d.LogsFor("fuel_film");
  if (!film_logs.empty()) {
    FitDynamicSlot(
        o, "fuel_film", false, [&] { return FitFuelFilm(film_logs.front(), d.engine); }, cal);
    if (film_logs.size() > 1) {
      cal->warnings.push_back(fmt::format(
          "fuel_film: fitted from {} alone; the fuel-film fit takes one log ({} more listed)",
          film_logs.front().path, film_logs.size() - 1));
    }
  }
}

}  // namespace

ParameterSet Calibration::ToParameterSet(const EngineSpec& engine,
                                         const std::string& source) const {
  ParameterSet set;
  set.engine = engine;
  set.source = source;
  if (!relaxed.empty()) set.provenance["relaxed"] = relaxed;
  for (const auto& [slot, fit] : fits) {
    set.slots[slot] = ToSlotParameters(fit);
    set.slots[slot].slot = slot;
  }
  return set;
}

std::vector<std::string> Calibration::NotValidated() const {
  std::vector<std::string> out;
  for (const SlotChoice& c : slots) {
    if (c.picked() == nullptr) {
      out.push_back(fmt::format("{} (no form: {})", c.slot, c.why));
    } else if (!c.validated) {
      out.push_back(fmt::format("{} ({})", c.slot, c.picked()->id));
    }
  }
  return out;
}

Calibration Calibrate(const Dataset& dataset, const CalibrationOptions& o) {
  return Calibrate(BuildCampaign(dataset), o);
}

Calibration Calibrate(const Campaign& campaign, const CalibrationOptions& o) {
  const Dataset& d = campaign.dataset();
  Calibration cal;
  CheckChosenSlots(o.chosen);
  // What the relaxed row checks let through, log by log, before anything fitted from it.
  AddRelaxedWarnings(d.logs, &cal.relaxed);
  cal.warnings = cal.relaxed;
  CompareOptions copts;
  copts.folds = o.folds;
  copts.seed = o.seed;
  if (std::string error; !copts.IsValid(&error)) throw InputError(error);
  CompareSlots(campaign, o, copts, &cal);
  KeepStaticSlots(o, &cal);
  FitDynamicSlots(campaign, o, &cal);
  if (o.lookup_tables && LookupTableModelLacks(campaign).empty()) {
    Progress(o, 0.98, "lookup tables");
    cal.lookup_tables = LookupTableParameters(campaign);
  }
  Progress(o, 1.0, "calibrated");
  return cal;
}

}  // namespace mvemcal
