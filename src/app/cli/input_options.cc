#include "app/cli/input_options.h"

#include "app/cli/commands.h"

namespace mvemcal {

void AddLogInputOptions(CLI::App* cmd, LogInputFlags* flags, const std::string& data_help) {
  cmd->add_option("--engine", flags->engine, "engine.json")->required();
  cmd->add_option("--data", flags->data, data_help)->required();
  cmd->add_option("--columns", flags->columns, "Column map JSON for foreign column names");
}

void AddDataRootOption(CLI::App* cmd, std::string* root) {
  cmd->add_option("--data-root", *root,
                  "Let the dataset's manifest also name files anywhere below this directory "
                  "(default: only inside the dataset directory)")
      ->check(CLI::ExistingDirectory);
}

void AddFitOutputOptions(CLI::App* cmd, FitOutputFlags* flags) {
  cmd->add_option("--out", flags->out, "Fit result JSON")->required()->check(OutputFile());
  cmd->add_option("--report", flags->report,
                  "Also write a report directory: the parameters, the diagnostics (measured "
                  "against predicted, residuals against predicted and each input, QQ, per-point "
                  "table) and the fitted curves with 95 % bands, in index.html")
      ->check(OutputDirectory());
}

}  // namespace mvemcal
