#pragma once
// --engine, --data and --columns, declared once for the commands that fit or compare dyno
// logs (fit throttle, fit pressure, fit <slot>, fit rotational, compare); with the row checks
// (relax_options.h) and the steady-state windows (steady_options.h), a command's inputs.

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace mvemcal {

struct LogInputFlags {
  std::string engine;             // engine.json
  std::vector<std::string> data;  // the dyno logs
  std::string columns;            // a column map JSON for foreign column names
};

void AddLogInputOptions(CLI::App* cmd, LogInputFlags* flags,
                        const std::string& data_help = "Dyno log CSVs (steady tables or time "
                                                       "series)");

// --out FIT.json (required) and --report DIR, declared once for every `fit` command but
// `fit all` (whose --out is a parameter set).
struct FitOutputFlags {
  std::string out;     // the fit result JSON
  std::string report;  // the fit's report directory; empty: none
};

void AddFitOutputOptions(CLI::App* cmd, FitOutputFlags* flags);

// --data-root DIR, for the commands that read a dataset directory (LoadDataset's root).
void AddDataRootOption(CLI::App* cmd, std::string* root);

}  // namespace mvemcal
