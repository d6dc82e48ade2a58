// `mvemcal compare SLOT --engine E --data CSV... [--forms all|a,b] [--expr ...] [--cv K]
//  --out DIR`: every candidate form of a slot fitted to the same data and ranked.

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "app/cli/option_checks.h"
#include "app/cli/progress.h"
#include "app/cli/input_options.h"
#include "app/cli/relax_options.h"
#include "app/cli/steady_options.h"
#include "app/pipeline/pipeline.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/slot_table.h"
#include "fitters/custom/custom_fit.h"
#include "fitters/select/candidates.h"
#include "fitters/select/compare.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"
#include "model/expression/expression_form.h"
#include "report/compare_report.h"

namespace mvemcal {
namespace {

struct CompareCommandOptions : LogInputFlags {
  std::string slot;
  std::vector<std::string> forms;
  std::vector<std::string> expr;
  std::string start;
  std::string g_form = DefaultFormId(Slot::kThrottleAngle);
  int folds = 5;
  unsigned long seed = 1;
  std::string rank_by = "cv_rmse";
  double max_pressure_ratio = 0.98;
  RelaxOptions relax;
  SteadyFlags steady;
  bool quiet = false;
  std::string out;
};

}  // namespace

void RegisterCompareCommand(CLI::App& app) {
  auto o = std::make_shared<CompareCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Rank every candidate form of a slot on the same data (CV RMSE, AICc, BIC, ...)");
  cmd->add_option("slot", o->slot, ComparedSlotNames())->required();
  AddLogInputOptions(cmd, o.get());
  cmd->add_option("--forms", o->forms,
                  "Candidates: all, or form ids as `mvemcal forms` prints them (a throttle G*F "
                  "is kept when G*F, G or F is listed)")
      ->delimiter(',');
  cmd->add_option("--expr", o->expr,
                  "User candidates: \"g = ...\" (crossed with every f), \"f = ...\", or the "
                  "engine slots' " +
                      ExpressionVariablesHelp());
  cmd->add_option("--start", o->start, "Start values of the --expr parameters, e.g. a0=1,a1=-1");
  cmd->add_option("--g", o->g_form, "The throttle angle form of the pressure comparison")
      ->capture_default_str();
  cmd->add_option("--cv", o->folds, "Folds of the cross-validation")
      ->check(FiniteIn(2, kMaxFolds))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the fold assignment")->capture_default_str();
  cmd->add_option("--rank-by", o->rank_by,
                  "cv_rmse, rmse, aicc, bic, akaike_weight, extrapolation_rmse, max_abs_error, "
                  "rel_median, rel_p95 or k")
      ->capture_default_str();
  cmd->add_option("--max-pressure-ratio", o->max_pressure_ratio,
                  "Throttle and pressure: leave out points with Pm/P0 above this")
      ->check(FiniteIn(0, 1, OpenEnds::kLow))
      ->capture_default_str();
  AddRelaxOptions(cmd, &o->relax);
  AddSteadyOptions(cmd, &o->steady);
  cmd->add_flag("--quiet", o->quiet,
                "No progress bar on stderr (it is drawn only on a terminal, after 1 s)");
  cmd->add_option("--out", o->out, "Directory for compare.csv, compare.md and the plots")
      ->check(OutputDirectory())
      ->required();
  cmd->callback([o]() {
    CompareOptions options;
    options.folds = o->folds;
    options.seed = o->seed;
    options.rank_by = o->rank_by;
    std::string error;
    if (!options.IsValid(&error)) throw InputError(error);
    // The output is checked before any work and written whole: into a staged sibling that
    // replaces --out at the end.
    StagedDirectory staged(o->out);
    const EngineSpec engine = LoadEngineSpec(o->engine);
    ReadOptions read;
    read.engine = &engine;
    if (!o->columns.empty()) read.column_map = LoadColumnMap(o->columns);
    read.relax = o->relax.Get();
    read.use = fmt::format("the {} comparison", o->slot);
    std::vector<DynoLog> logs;
    for (const std::string& path : o->data) logs.push_back(ReadDynoLog(path, read));
    CandidateSelection selection;
    selection.forms = o->forms;
    selection.expressions = o->expr;
    for (const auto& [name, value] : ParseAssignments(o->start, "--start")) {
      selection.start[name] = value;
    }
    CheckStartValues(o->expr, selection.start);
    selection.pressure_g_form = o->g_form;
    ThrottleFitOptions throttle;
    throttle.max_pressure_ratio = o->max_pressure_ratio;
    const ComparisonProblem problem =
        ProblemFromLogs(o->slot, logs, CampaignOfLogs(logs, engine, o->steady.Get()), engine,
                        selection, throttle);
    Progress bar("compare " + problem.slot, o->quiet);
    options.progress = [&bar](double f, const std::string& what) { bar.Update(f, what); };
    ComparisonResult result = Compare(problem, options);
    AddRelaxedWarnings(logs, &result.notes);
    ComparisonFiles files = WriteComparison(result, staged.path().string());
    staged.Commit(&files.written);
    std::cout << Printable(RankingText(result));
    for (const std::string& w : files.warnings) {
      std::cerr << "mvemcal: warning: " << Printable(w) << '\n';
    }
    std::cout << fmt::format("wrote {} files to {}\n", files.written.size(), Printable(o->out));
  });
}

}  // namespace mvemcal
