#pragma once
// --relax CHECK,... and --drop-invalid (its older name for `--relax drop-invalid`) for every
// command that reads dyno logs: the row checks the user relaxes (Relaxations in
// data/dynolog/dyno_log.h). What they let through is reported as warnings, in FIT.json's
// "warnings" for the fits.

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

// Appends the relaxed findings of `logs` (RelaxedWarnings) to `warnings`.
void AddRelaxedWarnings(const std::vector<DynoLog>& logs, std::vector<std::string>* warnings);

}  // namespace mvemcal
