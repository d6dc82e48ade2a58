// `mvemcal validate --params P.json --dataset DIR [--scenario S.json] --out DIR`.

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "app/cli/commands.h"
#include "data/scenario/scenario_file.h"
#include "fitters/tables/lookup_model.h"
#include "model/common/atomic_file.h"
#include "validation/validation.h"

namespace mvemcal {

std::string ValidationMarkdown(const ValidationResult& v) {
  std::string out =
      "# Validation\n\n## Table 6.1: fitted model (simulation) against the "
      "lookup-table model (experimental)\n\n";
  out +=
      "Error % = (simulation - experimental) / simulation * 100 (eq 6.5); +/- is the 95 % "
      "interval of the simulation value from the parameter covariance (delta method).\n\n";
  out += Table61Markdown(v.table61);
  out +=
      "\n## Closure against the measured operating points\n\nThe fitted model's steady "
      "state at each measured throttle angle and speed, against what was measured.\n\n";
  out += ClosureMarkdown(v.closure);
  if (!v.notes.empty()) {
    out += "\n## Notes\n\n";
    for (const std::string& n : v.notes) out += "- " + n + "\n";
  }
  return out;
}

void WriteValidation(const ValidationResult& v, const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const fs::path d(dir);
  WriteFileAtomically((d / "table_6_1.csv").string(), Table61Csv(v.table61));
  WriteFileAtomically((d / "closure.csv").string(), ClosureCsv(v.closure));
  WriteFileAtomically((d / "closure_points.csv").string(), ClosurePointsCsv(v.closure_points));
  WriteFileAtomically((d / "validation.md").string(), ValidationMarkdown(v));
}

void RegisterValidateCommand(CLI::App& app) {
  struct Options {
    std::string params, dataset, scenario, out;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "validate", "Table 6.1 (fitted vs lookup-table model) and closure against the measurements");
  cmd->add_option("--params", o->params, "Parameter set JSON (mvemcal fit all)")->required();
  cmd->add_option("--dataset", o->dataset, "Dataset directory the tables are built from")
      ->required();
  cmd->add_option("--scenario", o->scenario, "Scenario JSON; default: the seed's chapter 6");
  cmd->add_option("--out", o->out, "Directory for the tables (CSV and Markdown)")->required();
  cmd->callback([o]() {
    const ParameterSet params = LoadParameterSet(o->params);
    const Dataset dataset = LoadDataset(o->dataset);
    ValidationOptions options;
    if (!o->scenario.empty()) options.scenarios = LoadScenarios(o->scenario);
    options.simulation.record = false;
    const ValidationResult v = Validate(params, LookupTableModel(dataset), dataset, options);
    WriteValidation(v, o->out);
    std::cout << ValidationMarkdown(v);
  });
}

}  // namespace mvemcal
