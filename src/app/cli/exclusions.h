#pragma once
// --exclude ROWS and --exclude-flagged for the fit commands: points left out of a fit by
// the user, or a refit without the points the first fit flagged as outliers, recorded in
// FIT.json's "excluded".

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "fitters/core/fit_result.h"

namespace mvemcal {

struct ExcludeOptions {
  // Items: LINE, FIRST-LAST, FILE:LINE or FILE:FIRST-LAST (FILE as given to --data, or its
  // file name); LINE is a point's line as the warnings name it (a row's, a steady window's
  // first). A plain LINE needs a single --data file.
  std::vector<std::string> items;
  bool flagged = false;
};

void AddExcludeOptions(CLI::App* cmd, ExcludeOptions* options);

// Fits the points that --exclude leaves (`fit` gets their indices into `where`, the points'
// OperatingPoint::where), then, with --exclude-flagged, once more without the points that
// fit flagged. An item that names no point is an InputError. The result lists what was left
// out and why.
FitResult FitWithExclusions(const std::vector<std::string>& where, const ExcludeOptions& options,
                            const std::vector<std::string>& data,
                            const std::function<FitResult(const std::vector<size_t>&)>& fit);

}  // namespace mvemcal
