#pragma once
// The fit slots, each declared once (slot_table.cc, one function per slot, in comparison
// order): its name (on the command line, in compare, in manifests and parameters.json), the
// registry family of its candidate forms, which fitter fits it and as what, which logs feed
// it and the quantities it reads, where its fit goes in the parameter set, what `compare`
// ranks it on, and, for the slots fitted from forms, the terms and the response of its
// problem. Everything that branches on a slot reads it from here: nothing compares a slot's
// name outside FindSlotDescriptor. The residual of each fit is the estimation layer's
// (fitters/slots/form_fit.h, throttle_fit.h), the candidates are the registry's forms of
// `family`, the default form of each family is the registry's (DefaultFormId), and the
// physics checks are the forms' own (model/forms/plausibility.h). Adding a slot is one
// function and one entry of SlotTable.

#include <string>
#include <vector>

#include "data/dynolog/steady_state.h"
#include "model/engine/engine_spec.h"
#include "model/forms/form.h"

namespace mvemcal {

// Which logs a slot's fit takes.
enum class SlotFeed {
  kSteady,            // steady points or the steady windows of any log
  kMotoring,          // motoring (fuel cut) logs only: brake = -(friction + pumping)
  kFiredAndMotoring,  // the fired points with the motoring ones (eta_i with the losses)
  kTimeSeries,        // transient runs
};

// Which estimator fits a slot.
enum class SlotFitter {
  kThrottle,    // fitters/slots/throttle_fit.h: M_thr g(phi) f(Pm/P0), or C_d A f
  kForms,       // fitters/slots/form_fit.h: a sum of forms against a response of the points
  kManifold,    // fitters/dynamic/manifold_fit.h: the manifold volume from throttle steps
  kRotational,  // fitters/dynamic/one_parameter.h: the crankshaft inertia from speed steps
  kFuelFilm,    // fitters/dynamic/fuel_film_fit.h: X and tau_f from lambda after fuel steps
};

// One term of a form-fitted slot's model: sign x (output 0 of a form of `family`), times the
// fuel power H_f m_f where `times_fuel_power`.
struct SlotTerm {
  Slot family;
  double sign = 1.0;
  bool times_fuel_power = false;
};

struct SlotDescriptor {
  const char* name = "";               // throttle, pressure, ve, ...
  const char* summary = "";            // what `mvemcal fit <name>` does (empty: no such command)
  Slot family = Slot::kThrottleAngle;  // the registry family of its candidate forms
  SlotFitter fitter = SlotFitter::kForms;
  // The slot whose problem fits it: losses for friction and pumping (fitted together from
  // motoring torque), throttle for pressure; its own name otherwise.
  const char* fitted_as = "";
  // The slot whose logs feed it: throttle's for pressure, friction's for losses, thermal's for
  // the spark map; its own otherwise.
  const char* logs_of = "";
  // The parameter set's slot its fit fills; empty: none of its own (pressure's f is part of
  // the throttle, pumping travels with friction as "losses").
  const char* parameters = "";
  bool compared = false;  // ranked by `compare` and the calibration, in table order
  // A name a manifest's "feeds" may list, and a line of `inspect`'s uses.
  bool manifest = false;
  std::vector<std::string> reads;  // quantities its fit reads (before the engine's defaults)
  SlotFeed feed = SlotFeed::kSteady;
  size_t min_rows = 0;        // more than the parameters of its smallest forms
  const char* response = "";  // compare: the fitted response with its unit (empty: not compared
  const char* metric = "";    // by SlotComparison) and the residual it ranks on
  // The logged quantity its response is computed from (a prediction without it needs a
  // placeholder there); empty: none.
  const char* observed = "";
  // The form-fitted slots that are their own `fitted_as`: the terms of the model, in the
  // order of the fit's values, and the response at a point (an InputError naming the slot
  // when a quantity it needs is not logged).
  std::vector<SlotTerm> terms;
  double (*response_at)(const OperatingPoint&, const EngineSpec&) = nullptr;
  bool relative = false;  // weighted by 1 / y^2: the response's error is relative
  // What the simulator runs when the fit fails or is not made.
  const char* when_absent = "engine.json's value is used";

  // The slot's candidates are forms of `family` named by --form (all but the losses, whose
  // two forms are both companions).
  bool NamesOneForm() const;
  // The fit's problem has a term of `companion` (a loss family) that is not the slot's own
  // form: --friction-form / --pumping-form.
  bool TakesCompanion(Slot companion) const;
};

// Every slot, in comparison order: throttle, pressure, ve, friction, pumping, thermal, load,
// manifold, rotational, fuel_film, then losses and spark (fitted, never compared).
const std::vector<SlotDescriptor>& SlotTable();

// The slot's descriptor, or null.
const SlotDescriptor* FindSlotDescriptor(const std::string& name);

// The slot's descriptor; an InputError naming `what` and listing the manifest's slots
// otherwise.
const SlotDescriptor& SlotDescriptorOf(const std::string& name, const std::string& what);

// The descriptor of the problem that fits this slot (its `fitted_as`).
const SlotDescriptor& FittedAs(const SlotDescriptor& slot);

// The manifest's slots' names, in order, joined by ", " (for messages).
std::string SlotNamesList();

// The compared slots' names, in order, joined by ", " and a final "or" (for messages).
std::string ComparedSlotNames();

}  // namespace mvemcal
