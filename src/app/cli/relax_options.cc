#include "app/cli/relax_options.h"

namespace mvemcal {

Relaxations RelaxOptions::Get() const {
  Relaxations relax;
  for (const std::string& c : checks) ParseRelaxations(c, &relax);
  relax.drop_invalid = relax.drop_invalid || drop_invalid;
  return relax;
}

void AddRelaxOptions(CLI::App* cmd, RelaxOptions* options) {
  std::vector<std::string> names = RelaxationNames();
  names.push_back("all");
  cmd->add_flag("--drop-invalid", options->drop_invalid,
                "Drop rows with NaN, inf, empty or implausible cells (= --relax drop-invalid)");
  cmd->add_option("--relax", options->checks,
                  "Row checks to relax (strict by default), each relaxed row reported")
      ->delimiter(',')
      ->allow_extra_args(false)  // `run --relax all DATASET`: DATASET is no check
      ->check(CLI::IsMember(names));
}

}  // namespace mvemcal
