#include "app/cli/input_options.h"

namespace mvemcal {

void AddLogInputOptions(CLI::App* cmd, LogInputFlags* flags, const std::string& data_help) {
  cmd->add_option("--engine", flags->engine, "engine.json")->required();
  cmd->add_option("--data", flags->data, data_help)->required();
  cmd->add_option("--columns", flags->columns, "Column map JSON for foreign column names");
}

}  // namespace mvemcal
