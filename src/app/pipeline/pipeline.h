#pragma once
// `mvemcal run`: the whole job on one dataset. Read and check the logs; compare every
// candidate form of every slot the logs feed; take the best-ranked candidate whose fitted
// forms pass the physics checks (or the best one, with a warning, when none does), or the
// forms the user chose; write the parameter set; validate (table 6.1, closure, uncertainty);
// and write the report directory:
//   index.html     one self-contained page: summary, fit tables, rankings, error tables and
//                  every figure inline (SVG)
//   summary.md     the same tables in Markdown
//   parameters.json, fit_<slot>.csv, table_6_1.csv, closure.csv, closure_points.csv,
//   logs.csv, compare/<slot>/ (compare.csv, compare.md, figures), figures/*.svg|png
// Every file is written whole (temporary name, then rename).

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "fitters/select/calibrate.h"
#include "fitters/select/compare.h"
#include "validation/validation.h"

namespace mvemcal {

struct RunOptions {
  std::string dataset;  // directory
  std::string out;      // report directory
  // slot -> candidate id to use instead of the ranking's choice.
  std::map<std::string, std::string> chosen;
  int folds = 5;
  unsigned long seed = 1;
  bool figures = true;
  bool quiet = false;  // no progress bar on stderr
  Relaxations relax;   // row checks relaxed for every log (beside the manifest's "relax")
  SteadyStateOptions steady;  // the steady windows of every time series (as `inspect` takes them)
};

struct RunSummary {
  std::string dataset;
  std::map<std::string, std::string> forms;  // slot -> chosen candidate
  std::vector<std::string> warnings;
  std::vector<std::string> not_validated;  // Calibration::NotValidated
  std::vector<std::string> written;
  double seconds = 0.0;
  std::vector<std::pair<std::string, double>> stages;  // name, seconds (stdout, not the files)
};

RunSummary RunPipeline(const RunOptions& options);

// A fit as its diagnostics show it: the observations it fitted, its predictions there, its
// inputs per observation by name with unit, and its per-point statistics.
struct DiagnosedFit {
  std::string slot, form_id, response;  // response: "air mass flow [kg/s]"
  std::vector<double> observed, predicted;
  std::vector<std::pair<std::string, std::vector<double>>> inputs;
  PointDiagnostics points;
};

// `mvemcal fit ... --report DIR`: one fit's report directory, written whole (StagedDirectory):
// index.html with its parameter table, its diagnostics (AddFitDiagnostics) and the bands of
// its curves (validation/bands.h), FIT.json, points_<slot>.csv. Returns the files written.
std::vector<std::string> WriteFitReport(const FitResult& fit, const DiagnosedFit& diagnosed,
                                        const EngineSpec& engine, const std::string& dir);

// A report directory written whole or not at all: files go into a hidden sibling of
// `target` (".NAME.partial-PID"), which Commit moves into place (the previous report is
// moved aside first and removed after, or put back if the move fails); without Commit the
// destructor removes it. An InputError, before anything is written, for a target that is a
// file, a symbolic link, the working directory or one it lies in, or a non-empty directory
// that is not a report (reports carry a ".mvemcal-report" file): nothing but a report is
// ever replaced.
class StagedDirectory {
 public:
  explicit StagedDirectory(const std::string& target);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }
  // Moves the staged files into place and rewrites `written` (staged paths) to their final
  // paths.
  void Commit(std::vector<std::string>* written);

 private:
  std::filesystem::path target_, path_;
  std::string shown_;  // the target as given, for the paths reported
  bool committed_ = false;
};

// The report's first section ("What to trust"), one sentence each: every slot not validated
// (its pick fails a physics check: "NOT VALIDATED") or only plausible (rank deficient), or
// that every slot is validated; the largest table-6.1 error against a measured run; each
// replayed run's RMS errors.
std::vector<std::string> TrustStatement(const Calibration& calibration,
                                        const ValidationResult& validation);

}  // namespace mvemcal
