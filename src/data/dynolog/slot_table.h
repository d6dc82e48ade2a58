#pragma once
// The fit slots, one descriptor each: the slot's name (on the command line, in compare and in
// parameters.json), the registry family of its forms, what the form fitter fits it as, the
// quantities it reads, which logs feed it, the rows it needs at least, and what `compare`
// ranks it on. Everything that branches on a slot reads it from here; the residual of each
// fitted-as slot is the estimation layer's (fitters/slots/form_fit.h, throttle_fit.h), the
// candidates are the registry's forms of `family`, and the physics checks are the forms' own
// (model/forms/plausibility.h). Adding a slot is one row.

#include <string>
#include <vector>

#include "model/forms/form.h"

namespace mvemcal {

// Which logs a slot's fit takes.
enum class SlotFeed {
  kSteady,            // steady points or the steady windows of any log
  kMotoring,          // motoring (fuel cut) logs only: brake = -(friction + pumping)
  kFiredAndMotoring,  // the fired points with the motoring ones (eta_i with the losses)
  kTimeSeries,        // transient runs
};

struct SlotDescriptor {
  const char* name;                // throttle, pressure, ve, ...
  Slot family;                     // the registry family of its candidate forms
  const char* fitted_as;           // the fitter's slot: "losses" for friction and pumping
  std::vector<std::string> reads;  // quantities its fit reads (before the engine's defaults)
  SlotFeed feed;
  size_t min_rows;       // more than the parameters of its smallest forms
  const char* response;  // compare: the fitted response with its unit (empty: not compared
  const char* metric;    // by SlotComparison) and the residual it ranks on
};

// Every fit slot, in order: throttle, pressure, ve, thermal, friction, pumping, load,
// manifold, rotational, fuel_film.
const std::vector<SlotDescriptor>& SlotTable();

// The slot's descriptor, or null.
const SlotDescriptor* FindSlotDescriptor(const std::string& name);

// The slot's descriptor; an InputError naming `what` and listing the slots otherwise.
const SlotDescriptor& SlotDescriptorOf(const std::string& name, const std::string& what);

// The slots' names, in order, joined by ", " (for messages).
std::string SlotNamesList();

}  // namespace mvemcal
