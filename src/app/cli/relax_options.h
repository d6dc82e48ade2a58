#pragma once
// --relax CHECK,... and --drop-invalid (its older name for `--relax drop-invalid`) for every
// command that reads dyno logs: the row checks the user relaxes (Relaxations in
// data/dynolog/dyno_log.h). What they let through is reported as warnings
// (AddRelaxedWarnings), in FIT.json's "warnings" for the fits.

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"

namespace mvemcal {

struct RelaxOptions {
  bool drop_invalid = false;
  std::vector<std::string> checks;
  Relaxations Get() const;
};

void AddRelaxOptions(CLI::App* cmd, RelaxOptions* options);

}  // namespace mvemcal
