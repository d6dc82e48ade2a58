#pragma once
// The lookup-table model of a dataset (the "experimental" reference of table 6.1, thesis
// chapter 6): the MVEM with every static slot a table estimated from the measured points.
// The throttle flow over (angle, Pm/P0) and the loss power, eta_v and eta_i over (speed,
// Pm), on the data's grid, each smoothed from the points by the penalised solver (REML weights);
// the dyno load over speed, node by node. It is an estimator like the slot fitters; the
// validation layer only runs and compares the model it returns.

#include "data/dynolog/dataset.h"
#include "sim/mvem.h"

namespace mvemcal {

// InputError naming the dataset when a slot's logs are missing.
Mvem LookupTableModel(const Dataset& dataset);

}  // namespace mvemcal
