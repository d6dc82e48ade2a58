#pragma once
// The run's report (`mvemcal run`) and a fit's (`mvemcal fit ... --report`): the CSV tables of
// the fits, the figures of the fits, the validation and the dynamics (queued into one gnuplot
// batch), and the pages (index.html and summary.md) section by section. The pipeline
// (app/pipeline/pipeline.h) computes; this renders what it computed.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "data/dynolog/campaign.h"
#include "fitters/core/fit_result.h"
#include "fitters/select/calibrate.h"
#include "model/engine/engine_spec.h"
#include "model/params/parameter_set.h"
#include "report/gnuplot.h"
#include "validation/validation.h"

namespace mvemcal {

// A figure of the report: its file stem under figures/ and its caption.
struct Figure {
  std::string name, caption;
};

// The report's two pages, built section by section.
struct ReportPages {
  std::string md, html;
};

// A fit as its diagnostics show it: the observations it fitted, its predictions there, its
// inputs per observation by name with unit, and its per-point statistics.
struct DiagnosedFit {
  std::string slot, form_id, response;  // response: "air mass flow [kg/s]"
  std::vector<double> observed, predicted;
  std::vector<std::pair<std::string, std::vector<double>>> inputs;
  PointDiagnostics points;
};

std::string FitCsv(const FitResult& f);

// The time-series figures of the seed's 6.1-6.6: fitted model (solid) against the
// lookup-table model (dashed), one colour per scenario case.
void AddTimeSeries(const ValidationResult& v, const std::filesystem::path& dir,
                   GnuplotBatch* batch);

// The replayed runs (a drive cycle, data/scenario/replay.h): measured (points) against the
// fitted model (line), one figure per quantity and run.
std::vector<std::string> AddReplayFigures(const ValidationResult& v,
                                          const std::filesystem::path& dir, GnuplotBatch* batch);

// Every chosen form's diagnostics (AddFitDiagnostics) at the kept fit's points: the refit's
// own, else the comparison's. Returns the slots whose figures were added.
std::vector<std::string> AddDiagnostics(const Calibration& cal, const std::filesystem::path& out,
                                        GnuplotBatch* batch, std::vector<std::string>* written);

// The dynamic fits over their logs, as each fit compared them: the manifold's measured Pm
// over the throttle steps against Pm integrated with the fitted volume (and the fitted
// throttle and VE); the crankshaft's measured speed over the load steps against the speed
// integrated with the fitted inertia and torque bias. At most three logs each.
std::vector<Figure> AddDynamicsFigures(const Dataset& d, const Calibration& cal,
                                       const ParameterSet& params, const std::filesystem::path& dir,
                                       GnuplotBatch* batch);

// The fitted sub-models' curves with their 95 % bands (validation/bands.h), over the speed and
// manifold pressure range of the steady points, and for eta_v and eta_i the standard deviation
// of the fitted mean over (speed, Pm), the data points on it.
std::vector<Figure> AddBands(const std::vector<double>& speed, const std::vector<double>& pm,
                             const std::map<std::string, FitResult>& fits,
                             const ParameterSet& params, const std::filesystem::path& dir,
                             GnuplotBatch* batch);

// The section of the bands' figures (AddBands).
std::string BandsHtml(const std::vector<Figure>& figures, const std::filesystem::path& out);

// Per log: file, rows, steady points, the slots it feeds.
std::vector<std::vector<std::string>> LogsTable(const Campaign& campaign);
// logs.csv: LogsTable's rows, the file and the slots through CsvField (csv_field.h).
std::string LogsCsv(const std::vector<std::vector<std::string>>& rows);

// Title, what to trust, the chosen forms.
void AddHeadAndChoices(const Dataset& d, int folds, unsigned long seed, const Calibration& cal,
                       const ValidationResult& v, const std::vector<std::string>& skipped,
                       ReportPages* pages);

// The dynamics, the logs and the warnings.
void AddDynamicsLogsAndWarnings(const Calibration& cal,
                                const std::vector<std::vector<std::string>>& logs_rows,
                                const std::vector<std::string>& warnings, ReportPages* pages);

// Table 6.1, the measured runs, closure and the figures.
void AddValidation(const ValidationResult& v, const std::vector<std::string>& replay_figures,
                   const std::filesystem::path& out, ReportPages* pages);

// Per slot: the verdict, the fitted parameters, the ranking and its figures.
void AddSlots(const Dataset& d, const Calibration& cal, const std::filesystem::path& out,
              const std::vector<std::string>& diagnosed, ReportPages* pages);

// Links to the report's tables, the parameter set and the Markdown summary (the figures are
// inline), by their paths in the report.
std::string FilesSection(const std::filesystem::path& out, const std::vector<std::string>& written,
                         const std::string& lead =
                             "The parameter set (<a href=\"parameters.json\">parameters.json</a>, "
                             "for <code>mvemcal simulate --params</code>) and every table of "
                             "this report, whole:");

// The report's first section ("What to trust"), one sentence each: every slot not validated
// (its pick fails a physics check: "NOT VALIDATED") or only plausible (rank deficient), or
// that every slot is validated; the largest table-6.1 error against a measured run; each
// replayed run's RMS errors.
std::vector<std::string> TrustStatement(const Calibration& calibration,
                                        const ValidationResult& validation);

// `mvemcal fit ... --report DIR`: one fit's report directory, written whole (StagedDirectory):
// index.html with its parameter table, its diagnostics (AddFitDiagnostics) and the bands of
// its curves (validation/bands.h), FIT.json, points_<slot>.csv. Returns the files written.
std::vector<std::string> WriteFitReport(const FitResult& fit, const DiagnosedFit& diagnosed,
                                        const EngineSpec& engine, const std::string& dir);

}  // namespace mvemcal
