#pragma once
// A fixture for the layering check: the sim layer may use the model alone.

#include "data/dynolog/dyno_log.h"
#include "model/forms/form.h"
