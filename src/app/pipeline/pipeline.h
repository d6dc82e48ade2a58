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
#include "model/common/staged_directory.h"
#include "fitters/select/compare.h"
#include "report/run_report.h"
#include "validation/validation.h"

namespace mvemcal {

struct RunOptions {
  std::string dataset;    // directory
  std::string data_root;  // where its manifest's paths may lead (empty: the directory)
  std::string out;        // report directory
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

}  // namespace mvemcal
