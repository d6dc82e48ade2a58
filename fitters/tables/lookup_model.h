#pragma once
// The lookup-table model of a dataset (the "experimental" reference of table 6.1, thesis
// chapter 6): a parameter set whose static slots are "table"s estimated from the measured
// points (model/params/parameter_set.h). The throttle flow over (angle, Pm/P0) and the loss
// power ("losses"), eta_v and eta_i over (speed, Pm), on the data's grid, each smoothed from
// the points by the penalised solver (REML weights); the dyno load over speed, node by node.
// It is an estimator like the slot fitters; the validation layer builds and compares the two
// parameter sets' models.

#include "data/dynolog/campaign.h"
#include "model/params/parameter_set.h"

namespace mvemcal {

// InputError naming the dataset when a slot's logs are missing.
ParameterSet LookupTableParameters(const Campaign& campaign);

// Empty when the dataset has what LookupTableParameters needs (throttle, ve and thermal logs
// and a motoring log), else what it lacks.
std::string LookupTableModelLacks(const Campaign& campaign);

}  // namespace mvemcal
