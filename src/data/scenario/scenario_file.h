#pragma once
// Reading a scenario file (its JSON keys in model/scenario/scenario.h) and the dyno logs its
// speed or throttle traces name.

#include <string>
#include <vector>

#include "model/scenario/scenario.h"

namespace mvemcal {

// One scenario file: its cases (or itself when it has none). InputError with the key.
std::vector<Scenario> LoadScenarios(const std::string& path);

}  // namespace mvemcal
