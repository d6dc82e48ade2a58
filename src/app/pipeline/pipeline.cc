#include "app/pipeline/pipeline.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "app/cli/progress.h"
#include "data/dynolog/dataset.h"
#include "data/dynolog/log_uses.h"
#include "fitters/select/calibrate.h"
#include "fitters/select/candidates.h"
#include "fitters/tables/lookup_model.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "mvemcal/version.h"
#include "report/compare_report.h"
#include "report/gnuplot.h"
#include "report/html.h"
#include "report/run_report.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// What a campaign supports, decided from its manifest before anything is fitted or written:
// a fitted model needs throttle, ve and thermal (map) logs (an InputError names what is
// missing); the rest is skipped, and said, where its logs are missing.
std::vector<std::string> CampaignSkips(const Campaign& campaign) {
  const Dataset& d = campaign.dataset();
  std::vector<std::string> missing;
  for (const char* slot : {"throttle", "ve", "thermal"}) {
    if (d.LogsFor(slot).empty()) missing.push_back(slot);
  }
  if (!missing.empty()) {
    throw InputError(d.directory, 0, 0,
                     fmt::format("run needs logs feeding {} (the manifest's \"feeds\"): a "
                                 "model is a throttle, a ve and a thermal fit at least",
                                 fmt::join(missing, ", ")));
  }
  std::vector<std::string> skipped;
  if (d.LogsFor("load").empty()) {
    skipped.push_back(
        "skipped: table 6.1, figures 6.1-6.6 and the chapter-6 transient errors (no log feeds "
        "load, so the scenarios cannot be driven against a dyno load)");
  }
  if (const std::string lacks = LookupTableModelLacks(campaign); !lacks.empty()) {
    skipped.push_back(fmt::format(
        "skipped: the lookup-table model, the second reference of table 6.1 (it needs {}); "
        "friction and pumping are fitted with eta_i from the fired points alone",
        lacks));
  }
  if (d.LogsFor("manifold").empty()) {
    skipped.push_back(fmt::format(
        "skipped: the manifold volume fit (no throttle-step log): engine.json's {:.3g} L is used",
        d.engine.manifold_volume * 1e3));
  }
  if (d.LogsFor("rotational").empty()) {
    skipped.push_back(fmt::format(
        "skipped: the inertia fit (no load-step log): engine.json's {:.3g} kg*m^2 is used",
        d.engine.inertia));
  }
  if (d.LogsFor("validation").empty()) {
    skipped.push_back(
        "skipped: measured runs (no validation log): table 6.1 compares with the "
        "lookup-table model only");
  }
  return skipped;
}

}  // namespace

RunSummary RunPipeline(const RunOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  RunSummary summary;
  auto last = start;
  auto stage = [&](const std::string& name) {
    const auto now = std::chrono::steady_clock::now();
    summary.stages.push_back({name, std::chrono::duration<double>(now - last).count()});
    last = now;
  };
  Progress progress("run", o.quiet);
  progress.Update(0.0, "reading the logs");
  // The steady points of every log, found once: every stage below takes them from here.
  const Campaign campaign = BuildCampaign(LoadDataset(o.dataset, o.relax), o.steady);
  const Dataset& d = campaign.dataset();
  summary.dataset = d.name;
  const std::vector<std::string> skipped = CampaignSkips(campaign);
  // Everything is written into a staging directory beside --out and moved into place at the
  // end: a run that fails or is interrupted leaves the previous report (or nothing), never a
  // mix of the two.
  StagedDirectory staged(o.out);
  const fs::path& out = staged.path();
  fs::create_directories(out / "compare");
  fs::create_directories(out / "figures");
  auto write = [&](const fs::path& path, const std::string& text) {
    WriteFileAtomically(path.string(), text);
    summary.written.push_back(path.string());
  };

  // The logs and what they feed.
  const std::vector<std::vector<std::string>> logs_rows = LogsTable(campaign);
  std::string logs_csv = "file,rows,steady_points,feeds\n";
  for (const std::vector<std::string>& r : logs_rows) {
    logs_csv += fmt::format("{}\n", fmt::join(r, ","));
  }
  write(out / "logs.csv", logs_csv);
  stage("read and check the logs");

  // Estimation: the one orchestrator (fitters/select/calibrate.h), each of its stages timed.
  CalibrationOptions copts;
  copts.folds = o.folds;
  copts.seed = o.seed;
  copts.chosen = o.chosen;
  const std::string command_line = "mvemcal run " + o.dataset;
  copts.command_line = command_line;
  std::string current = "compare";
  copts.progress = [&](double f, const std::string& what) {
    stage(current);
    current = what;
    progress.Update(0.05 + 0.6 * f, what);
  };
  const Calibration cal = Calibrate(campaign, copts);
  stage(current);
  summary.warnings = skipped;
  for (const std::string& w : cal.warnings) summary.warnings.push_back(w);
  summary.not_validated = cal.NotValidated();
  // Every figure of the run, rendered by one gnuplot process next to the validation.
  GnuplotBatch figures;
  figures.set_png(false);
  for (const SlotChoice& c : cal.slots) {
    const ComparisonFiles files =
        WriteComparison(c.result, (out / "compare" / c.slot).string(), 6, &figures,
                        /*every_candidate_panel=*/false);
    summary.written.insert(summary.written.end(), files.written.begin(), files.written.end());
    for (const std::string& w : files.warnings) summary.warnings.push_back(w);
  }
  for (const auto& [slot, fit] : cal.fits) {
    summary.forms[slot] = fit.form_id;
    write(out / fmt::format("fit_{}.csv", slot), FitCsv(fit));
  }
  ParameterSet params = cal.ToParameterSet(d.engine, (out / "parameters.json").string());
  params.provenance["mvemcal_version"] = kVersion;
  params.provenance["command_line"] = command_line;
  // Every comparison's choice, the pressure slot's too (its f travels in the throttle slot).
  for (const SlotChoice& c : cal.slots) {
    const CandidateScore* p = c.picked();
    if (p == nullptr) continue;
    params.provenance["choices"][c.slot] = {{"form", p->id},
                                            {"why", c.why},
                                            {"validated", c.validated},
                                            {"cv_rmse", p->cv_rmse},
                                            {"metric", c.result.metric}};
  }
  write(out / "parameters.json", ParameterSetToJson(params).dump(2) + "\n");

  // The fits' own figures (diagnostics, bands, the manifold fit) join the comparisons'.
  std::vector<std::string> diagnosed;
  std::vector<Figure> dynamics_figures;
  std::vector<Figure> band_figures;
  if (o.figures) {
    diagnosed = AddDiagnostics(cal, out, &figures, &summary.written);
    std::vector<double> speed, pm;
    for (const OperatingPoint& p : SlotPointsFromLogs("ve", d.LogsFor("ve"), campaign)) {
      speed.push_back(MeanOr(p, "engine_speed", NAN));
      pm.push_back(MeanOr(p, "manifold_pressure", NAN));
    }
    band_figures = AddBands(speed, pm, cal.fits, params, out / "figures", &figures);
    dynamics_figures = AddDynamicsFigures(d, cal, params, out / "figures", &figures);
  } else {
    AddDiagnostics(cal, out, nullptr, &summary.written);  // the tables alone
  }
  stage("curves and bands");

  // Validation, with those figures rendered meanwhile.
  progress.Update(0.7, "validate");
  std::vector<std::string> drawn;
  std::string figure_error;
  std::thread renderer([&] {
    // --no-figures: the comparisons' figures are collected and not drawn (without a batch
    // WriteComparison would draw them itself).
    if (o.figures && !figures.Run(&figure_error, &drawn)) drawn.clear();
  });
  // Joined on every path out, a throw included (a joinable thread's destructor terminates).
  struct Joiner {
    std::thread& thread;
    ~Joiner() {
      if (thread.joinable()) thread.join();
    }
  } join_renderer{renderer};
  ValidationOptions vopts;
  vopts.simulation.record = true;
  const ValidationResult v =
      Validate(params,
               LookupTableModelLacks(campaign).empty() ? LookupTableParameters(campaign)
                                                       : ParameterSet{},
               campaign, vopts);
  write(out / "table_6_1.csv", Table61Csv(v.table61));
  if (!v.transient.empty()) write(out / "transient.csv", TransientCsv(v.transient));
  for (const ReplayResult& r : v.replays) {
    write(out / fmt::format("replay_{}.csv", r.name), ReplayCsv(r));
  }
  write(out / "closure.csv", ClosureCsv(v.closure));
  write(out / "closure_points.csv", ClosurePointsCsv(v.closure_points));
  for (const std::string& n : v.notes) summary.warnings.push_back(n);
  stage("validate");

  // Figures.
  progress.Update(0.85, "figures");
  std::vector<std::string> replay_figures;
  if (o.figures) {
    GnuplotBatch batch;
    batch.set_png(false);
    AddTimeSeries(v, out / "figures", &batch);
    replay_figures = AddReplayFigures(v, out / "figures", &batch);
    std::string error;
    if (!batch.Run(&error, &summary.written)) summary.warnings.push_back("figures: " + error);
  }
  renderer.join();
  if (!figure_error.empty()) summary.warnings.push_back("figures: " + figure_error);
  summary.written.insert(summary.written.end(), drawn.begin(), drawn.end());
  stage("figures");

  // The pages.
  ReportPages pages;
  AddHeadAndChoices(d, o.folds, o.seed, cal, v, skipped, &pages);
  AddDynamicsLogsAndWarnings(cal, logs_rows, summary.warnings, &pages);
  for (const Figure& f : dynamics_figures) {
    pages.html += InlineSvg((out / "figures" / (f.name + ".svg")).string(), f.caption);
  }
  AddValidation(v, replay_figures, out, &pages);
  pages.html += BandsHtml(band_figures, out);
  AddSlots(d, cal, out, diagnosed, &pages);
  write(out / "summary.md", pages.md);
  pages.html += FilesSection(out, summary.written);
  write(out / "index.html", HtmlPage("mvemcal report: " + d.name, pages.html));
  staged.Commit(&summary.written);
  stage("pages");
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}


}  // namespace mvemcal
