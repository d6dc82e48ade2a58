#pragma once
// The steps of Validate (validation/validation.h), each in its own file: table 6.1 and the
// scenarios' transient errors (table61.cc), the replays of the runs that name no scenario
// (replays.cc) and the closure (closure.cc). Each appends to the result.

#include "data/dynolog/campaign.h"
#include "data/dynolog/dataset.h"
#include "model/params/parameter_set.h"
#include "sim/mvem.h"
#include "validation/validation.h"

namespace mvemcal::validation {

// Table 6.1: every scenario run on both models, the steady end of each phase against the
// measured run (or the lookup-table model), with the delta-method +/-.
void AddTable61(const ParameterSet& params, const Mvem& fitted, const Mvem* table,
                const Dataset& dataset, const ValidationOptions& options,
                ValidationResult* result_out);

// The fitted model against each measured run of a scenario over the whole run.
void AddTransientErrors(const ValidationOptions& options, ValidationResult* result_out);

// The dataset's validation logs that name no scenario, replayed (data/scenario/replay.h).
void AddReplays(const Mvem& fitted, const Dataset& dataset, const ValidationOptions& options,
                ValidationResult* result);

// Closure: angle-driven and load-driven steady states at the measured fired points, by map
// region, with the delta-method +/- of the angle-driven ones.
void AddClosure(const ParameterSet& params, const Mvem& fitted, const Campaign& campaign,
                const ValidationOptions& options, ValidationResult* result_out);

}  // namespace mvemcal::validation
