// `mvemcal run [DATASET_DIR] [--out DIR]`: the whole pipeline; default: the bundled engine,
// into mvemcal-reports/<dataset name> (the committed reports/ is written only when named).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "app/cli/commands.h"
#include "app/cli/input_options.h"
#include "app/cli/option_checks.h"
#include "app/cli/relax_options.h"
#include "app/cli/steady_options.h"
#include "app/pipeline/pipeline.h"
#include "fitters/custom/custom_fit.h"
#include "model/common/error.h"

namespace mvemcal {

void RegisterRunCommand(CLI::App& app) {
  struct Options {
    std::string dataset, data_root, out;
    std::vector<std::string> forms;
    int folds = 5;
    unsigned long seed = 1;
    bool no_figures = false;
    bool quiet = false;
    RelaxOptions relax;
    SteadyFlags steady;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "run", "The whole job: check the logs, compare and fit every slot, validate, report");
  cmd->add_option("dataset", o->dataset,
                  "Dataset directory (engine.json, logs, manifest.json); default: the bundled "
                  "datasets/reference-engine");
  cmd->add_option("--out", o->out,
                  "Report directory; default: mvemcal-reports/<dataset name> in the current "
                  "directory (never the repository's committed reports/)")
      ->check(OutputDirectory());
  cmd->add_option("--form", o->forms,
                  "Use this candidate for a slot instead of the ranking's choice, e.g. "
                  "throttle=g.poly3*f.isentropic");
  cmd->add_option("--cv", o->folds, "Folds of the cross-validation")
      ->check(FiniteIn(2, kMaxFolds))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the fold assignment")->capture_default_str();
  AddDataRootOption(cmd, &o->data_root);
  AddRelaxOptions(cmd, &o->relax);
  AddSteadyOptions(cmd, &o->steady);
  cmd->add_flag("--no-figures", o->no_figures, "Skip the gnuplot figures");
  cmd->add_flag("--quiet", o->quiet,
                "No progress bar on stderr (it is drawn only on a terminal, after 1 s)");
  cmd->callback([o]() {
    namespace fs = std::filesystem;
    RunOptions r;
    r.dataset = o->dataset;
    if (r.dataset.empty()) {
      r.dataset = "datasets/reference-engine";
#ifdef MVEMCAL_SOURCE_DIR
      if (!fs::exists(r.dataset)) r.dataset = std::string(MVEMCAL_SOURCE_DIR) + "/" + r.dataset;
#endif
    }
    if (!fs::is_directory(r.dataset)) {
      throw InputError(r.dataset, 0, 0, "no such dataset directory");
    }
    r.out = o->out;
    r.data_root = o->data_root;
    r.quiet = o->quiet;
    r.relax = o->relax.Get();
    r.steady = o->steady.Get();
    if (r.out.empty()) {
      r.out = (fs::path("mvemcal-reports") / fs::path(r.dataset).lexically_normal().filename())
                  .string();
    }
    for (const std::string& f : o->forms) {
      const size_t eq = f.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == f.size()) {
        throw InputError(fmt::format("--form: expected SLOT=FORM, got '{}'", f));
      }
      r.chosen[f.substr(0, eq)] = f.substr(eq + 1);
    }
    r.folds = o->folds;
    r.seed = o->seed;
    r.figures = !o->no_figures;
    const RunSummary s = RunPipeline(r);
    // Names from the dataset through Printable (error.h): no escape sequence reaches the
    // terminal.
    std::cout << fmt::format("mvemcal run: {} in {:.2f} s\n", Printable(s.dataset), s.seconds);
    std::string stages;
    for (const auto& [name, t] : s.stages)
      stages += fmt::format("{}{} {:.2f} s", stages.empty() ? "" : ", ", name, t);
    std::cout << "  " << stages << "\n";
    for (const auto& [slot, form] : s.forms) {
      std::cout << fmt::format("  {:<9} {}\n", slot, Printable(form));
    }
    for (const std::string& w : s.warnings) std::cout << "  warning: " << Printable(w) << "\n";
    std::cout << fmt::format("wrote {} files; open {}/index.html\n", s.written.size(),
                             Printable(r.out));
    if (!s.not_validated.empty()) {
      throw UntrustedResult(fmt::format("not validated: {} (see \"What to trust\" in the report)",
                                        fmt::join(s.not_validated, ", ")));
    }
  });
}

}  // namespace mvemcal
