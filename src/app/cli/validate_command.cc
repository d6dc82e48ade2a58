// `mvemcal validate --params P.json --dataset DIR [--scenario S.json] --out DIR`.

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "app/cli/commands.h"
#include "app/cli/input_options.h"
#include "app/cli/relax_options.h"
#include "app/cli/steady_options.h"
#include "app/pipeline/pipeline.h"
#include "data/scenario/replay.h"
#include "data/scenario/scenario_file.h"
#include "fitters/tables/lookup_model.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/common/output_path.h"
#include "model/engine/engine_spec.h"
#include "report/validation_tables.h"
#include "validation/validation.h"

namespace mvemcal {

void RegisterValidateCommand(CLI::App& app) {
  struct Options {
    std::string params, dataset, data_root, scenario, out, columns, replay = "speed";
    std::vector<std::string> data;
    RelaxOptions relax;
    SteadyFlags steady;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "The fitted model against measured runs: table 6.1, transient errors, closure; or a "
      "run of your own replayed (--data)");
  cmd->add_option("--params", o->params, "Parameter set JSON (mvemcal fit all)")->required();
  cmd->add_option("--dataset", o->dataset,
                  "Dataset directory: table 6.1 against its measured runs, closure against its "
                  "steady points");
  cmd->add_option("--data", o->data,
                  "Measured run(s) to replay (time, engine_speed, load_power; speed_setpoint "
                  "if logged; throttle_angle for --replay throttle)");
  cmd->add_option("--replay", o->replay,
                  "speed: the model's controller follows the run's speed setpoint (default); "
                  "throttle: the run's throttle angle, open loop; dyno: the run's speed held "
                  "by the dyno and its throttle angle (speed-controlled runs, boosted engines)")
      ->check(CLI::IsMember({"speed", "throttle", "dyno"}));
  AddDataRootOption(cmd, &o->data_root);
  cmd->add_option("--columns", o->columns, "Column map JSON for the --data logs");
  AddRelaxOptions(cmd, &o->relax);
  AddSteadyOptions(cmd, &o->steady);
  cmd->add_option("--scenario", o->scenario, "Scenario JSON; default: the seed's chapter 6");
  cmd->add_option("--out", o->out, "Directory for the tables (CSV and Markdown)")
      ->required()
      ->check(OutputDirectory());
  cmd->callback([o]() {
    if (o->dataset.empty() && o->data.empty()) {
      throw InputError("validate: give --dataset DIR, --data RUN.csv, or both");
    }
    // Everything is read and checked before anything is simulated or written, and the
    // tables are written whole: into a staged sibling that replaces --out at the end.
    StagedDirectory staged(o->out);
    const ParameterSet params = LoadParameterSet(o->params);
    const ReplayMode mode = ParseReplayMode(o->replay);
    std::vector<DynoLog> runs;
    for (const std::string& file : o->data) {
      ReadOptions read;
      read.engine = &params.engine;
      if (!o->columns.empty()) read.column_map = LoadColumnMap(o->columns);
      read.required = ReplayColumns(mode);
      read.use = fmt::format("a {} replay", ReplayModeName(mode));
      read.min_rows = 2;
      read.relax = o->relax.Get();
      runs.push_back(ReadDynoLog(file, read));
    }
    ValidationOptions options;
    if (!o->scenario.empty()) options.scenarios = LoadScenarios(o->scenario);
    Campaign campaign;  // declared before v, whose measured runs point into it
    ValidationResult v;
    if (!o->dataset.empty()) {
      campaign =
          BuildCampaign(LoadDataset(o->dataset, o->relax.Get(), o->data_root), o->steady.Get());
      CheckOutputDirectory("--out", o->out, campaign.dataset().files);
      // Without what the lookup-table model needs (a motoring log, say) the measured runs
      // are the only reference, and the notes say so.
      const std::string lacks = LookupTableModelLacks(campaign);
      v = Validate(params, lacks.empty() ? LookupTableParameters(campaign) : ParameterSet{},
                   campaign, options);
      if (!lacks.empty()) {
        v.notes.insert(v.notes.begin(),
                       fmt::format("no lookup-table model (it needs {}): table 6.1 compares "
                                   "with the measured runs only",
                                   lacks));
      }
    }
    const Mvem fitted = Mvem::FromParameterSet(params);
    for (const DynoLog& run : runs) {
      // Unique names: replay_<name>.csv per run (two files of one stem, or a run the
      // dataset replays too, get a suffix).
      std::string name = std::filesystem::path(run.path).stem().string();
      for (int k = 2; std::any_of(v.replays.begin(), v.replays.end(),
                                  [&](const ReplayResult& r) { return r.name == name; });
           ++k) {
        name = std::filesystem::path(run.path).stem().string() + "_" + std::to_string(k);
      }
      AddReplay(fitted, run, mode, name, options.simulation, &v);
    }
    AddRelaxedWarnings(campaign.dataset().logs, &v.notes);
    AddRelaxedWarnings(runs, &v.notes);
    WriteValidation(v, staged.path().string());
    std::vector<std::string> written;
    staged.Commit(&written);
    std::cout << Printable(ValidationMarkdown(v));
  });
}

}  // namespace mvemcal
