#include "app/pipeline/pipeline.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <thread>

#include "app/cli/progress.h"
#include "data/dynolog/dataset.h"
#include "data/dynolog/log_uses.h"
#include "fitters/select/calibrate.h"
#include "fitters/select/candidates.h"
#include "fitters/tables/lookup_model.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/common/output_path.h"
#include "mvemcal/version.h"
#include "report/compare_report.h"
#include "report/gnuplot.h"
#include "report/html.h"
#include "report/validation_tables.h"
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

// The run's stages in sequence, each a call on the values the ones before made (in the
// shape of a reconstruction controller's Run()): the campaign, the calibration, the
// parameter set, the fits' figures, the validation (with those figures rendered meanwhile),
// its figures, the pages. Everything is written into a staging directory beside --out and
// moved into place at the end: a run that fails or is interrupted leaves the previous report
// (or nothing), never a mix of the two.
class Run {
 public:
  explicit Run(const RunOptions& o) : o_(o), progress_("run", o.quiet) {
    figures_.set_png(false);
  }

  RunSummary Execute() {
    const Campaign campaign = ReadCampaign();
    const Calibration cal = Estimate(campaign);
    const ParameterSet params = WriteParameterSet(campaign, cal);
    const FitFigures fit_figures = QueueFitFigures(campaign, cal, params);
    const ValidationResult v = ValidateAndDraw(campaign, params, cal.lookup_tables);
    WritePages(campaign, cal, v, fit_figures);
    staged_->Commit(&summary_.written);
    Stage("pages");
    summary_.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return std::move(summary_);
  }

 private:
  struct FitFigures {
    std::vector<std::string> diagnosed;  // the slots whose diagnostics are drawn
    std::vector<Figure> dynamics, bands;
  };

  void Stage(const std::string& name) {
    const auto now = std::chrono::steady_clock::now();
    summary_.stages.push_back({name, std::chrono::duration<double>(now - last_).count()});
    last_ = now;
  }
  void Write(const fs::path& path, const std::string& text) {
    WriteFileAtomically(path.string(), text);
    summary_.written.push_back(path.string());
  }

  // The logs, their steady points found once (every stage below takes them from here), and
  // what they feed (logs.csv); the staging directory once the campaign can be run.
  Campaign ReadCampaign() {
    progress_.Update(0.0, "reading the logs");
    Campaign campaign = BuildCampaign(LoadDataset(o_.dataset, o_.relax, o_.data_root), o_.steady);
    summary_.dataset = campaign.dataset().name;
    skipped_ = CampaignSkips(campaign);
    CheckOutputDirectory("--out", o_.out, campaign.dataset().files);
    staged_.emplace(o_.out);
    out_ = staged_->path();
    fs::create_directories(out_ / "compare");
    fs::create_directories(out_ / "figures");
    logs_rows_ = LogsTable(campaign);
    Write(out_ / "logs.csv", LogsCsv(logs_rows_));
    Stage("read and check the logs");
    return campaign;
  }

  // The one orchestrator (fitters/select/calibrate.h), each of its stages timed; the
  // comparisons' files and figures, the fits' tables.
  Calibration Estimate(const Campaign& campaign) {
    CalibrationOptions copts;
    copts.folds = o_.folds;
    copts.seed = o_.seed;
    copts.chosen = o_.chosen;
    copts.command_line = CommandLine();
    copts.lookup_tables = true;  // table 6.1's second reference
    std::string current = "compare";
    copts.progress = [&](double f, const std::string& what) {
      Stage(current);
      current = what;
      progress_.Update(0.05 + 0.6 * f, what);
    };
    Calibration cal = Calibrate(campaign, copts);
    Stage(current);
    summary_.warnings = skipped_;
    for (const std::string& w : cal.warnings) summary_.warnings.push_back(w);
    summary_.not_validated = cal.NotValidated();
    for (const SlotChoice& c : cal.slots) {
      const ComparisonFiles files =
          WriteComparison(c.result, (out_ / "compare" / c.slot).string(), 6, &figures_,
                          /*every_candidate_panel=*/false);
      summary_.written.insert(summary_.written.end(), files.written.begin(), files.written.end());
      for (const std::string& w : files.warnings) summary_.warnings.push_back(w);
    }
    for (const auto& [slot, fit] : cal.fits) {
      summary_.forms[slot] = fit.form_id;
      Write(out_ / fmt::format("fit_{}.csv", slot), FitCsv(fit));
    }
    return cal;
  }

  // parameters.json, with every comparison's choice (the pressure slot's too: its f travels
  // in the throttle slot).
  ParameterSet WriteParameterSet(const Campaign& campaign, const Calibration& cal) {
    ParameterSet params =
        cal.ToParameterSet(campaign.engine(), (out_ / "parameters.json").string());
    params.provenance["mvemcal_version"] = kVersion;
    params.provenance["command_line"] = CommandLine();
    for (const SlotChoice& c : cal.slots) {
      const CandidateScore* p = c.picked();
      if (p == nullptr) continue;
      params.provenance["choices"][c.slot] = {{"form", p->id},
                                              {"why", c.why},
                                              {"validated", c.validated},
                                              {"cv_rmse", p->cv_rmse},
                                              {"metric", c.result.metric}};
    }
    Write(out_ / "parameters.json", ParameterSetToJson(params).dump(2) + "\n");
    return params;
  }

  // The fits' own figures (diagnostics, bands, the dynamics) join the comparisons' in the
  // batch; without figures, the diagnostics' tables alone.
  FitFigures QueueFitFigures(const Campaign& campaign, const Calibration& cal,
                             const ParameterSet& params) {
    FitFigures f;
    if (!o_.figures) {
      AddDiagnostics(cal, out_, nullptr, &summary_.written);
      Stage("curves and bands");
      return f;
    }
    f.diagnosed = AddDiagnostics(cal, out_, &figures_, &summary_.written);
    std::vector<double> speed, pm;
    const Dataset& d = campaign.dataset();
    for (const OperatingPoint& p : SlotPointsFromLogs("ve", d.LogsFor("ve"), campaign)) {
      speed.push_back(MeanOr(p, "engine_speed", NAN));
      pm.push_back(MeanOr(p, "manifold_pressure", NAN));
    }
    f.bands = AddBands(speed, pm, cal.fits, params, out_ / "figures", &figures_);
    f.dynamics = AddDynamicsFigures(d, cal, params, out_ / "figures", &figures_);
    Stage("curves and bands");
    return f;
  }

  // The validation's tables, with the figures so far rendered meanwhile by one gnuplot
  // process; then its own figures (the chapter-6 time series, the replays).
  ValidationResult ValidateAndDraw(const Campaign& campaign, const ParameterSet& params,
                                   const ParameterSet& lookup_tables) {
    progress_.Update(0.7, "validate");
    std::vector<std::string> drawn;
    std::string figure_error;
    std::thread renderer([&] {
      // --no-figures: the comparisons' figures are collected and not drawn (without a batch
      // WriteComparison would draw them itself).
      if (o_.figures && !figures_.Run(&figure_error, &drawn)) drawn.clear();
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
    ValidationResult v = Validate(params, lookup_tables, campaign, vopts);
    Write(out_ / "table_6_1.csv", Table61Csv(v.table61));
    if (!v.transient.empty()) Write(out_ / "transient.csv", TransientCsv(v.transient));
    for (const ReplayResult& r : v.replays) {
      Write(out_ / fmt::format("replay_{}.csv", r.name), ReplayCsv(r));
    }
    Write(out_ / "closure.csv", ClosureCsv(v.closure));
    Write(out_ / "closure_points.csv", ClosurePointsCsv(v.closure_points));
    for (const std::string& n : v.notes) summary_.warnings.push_back(n);
    Stage("validate");

    progress_.Update(0.85, "figures");
    if (o_.figures) {
      GnuplotBatch batch;
      batch.set_png(false);
      AddTimeSeries(v, out_ / "figures", &batch);
      replay_figures_ = AddReplayFigures(v, out_ / "figures", &batch);
      std::string error;
      if (!batch.Run(&error, &summary_.written)) summary_.warnings.push_back("figures: " + error);
    }
    renderer.join();
    if (!figure_error.empty()) summary_.warnings.push_back("figures: " + figure_error);
    summary_.written.insert(summary_.written.end(), drawn.begin(), drawn.end());
    Stage("figures");
    return v;
  }

  // index.html and summary.md (report/run_report.h), section by section.
  void WritePages(const Campaign& campaign, const Calibration& cal, const ValidationResult& v,
                  const FitFigures& fit_figures) {
    const Dataset& d = campaign.dataset();
    ReportPages pages;
    AddHeadAndChoices(d, o_.folds, o_.seed, cal, v, skipped_, &pages);
    AddDynamicsLogsAndWarnings(cal, logs_rows_, summary_.warnings, &pages);
    for (const Figure& f : fit_figures.dynamics) {
      pages.html += InlineSvg((out_ / "figures" / (f.name + ".svg")).string(), f.caption);
    }
    AddValidation(v, replay_figures_, out_, &pages);
    pages.html += BandsHtml(fit_figures.bands, out_);
    AddSlots(d, cal, out_, fit_figures.diagnosed, &pages);
    Write(out_ / "summary.md", pages.md);
    pages.html += FilesSection(out_, summary_.written);
    Write(out_ / "index.html", HtmlPage("mvemcal report: " + d.name, pages.html));
  }

  std::string CommandLine() const { return "mvemcal run " + o_.dataset; }

  const RunOptions& o_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_ = start_;
  RunSummary summary_;
  Progress progress_;
  std::optional<StagedDirectory> staged_;
  fs::path out_;  // the staging directory
  GnuplotBatch figures_;  // every figure of the fits, rendered by one gnuplot process
  std::vector<std::string> skipped_;
  std::vector<std::vector<std::string>> logs_rows_;
  std::vector<std::string> replay_figures_;
};

}  // namespace

RunSummary RunPipeline(const RunOptions& options) { return Run(options).Execute(); }

}  // namespace mvemcal
