#pragma once
// What `mvemcal compare` writes: the ranking as a fixed-width table (stdout), CSV (one row
// per candidate in rank order, then the failed ones) and Markdown (the table, a verdict
// paragraph, failures with their reasons, notes), and the figures (gnuplot, SVG and PNG):
// the best candidates over the data, their residuals over the axis, and for the throttle
// and pressure slots the g forms over the angle (the seed's figure 4.6) and the pressure
// functions against the isentropic standard (figure 4.5).

#include "model/common/csv_field.h"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fitters/select/compare.h"
#include "report/gnuplot.h"

namespace mvemcal {


std::string RankingText(const ComparisonResult& result);
std::string RankingCsv(const ComparisonResult& result);
std::string RankingMarkdown(const ComparisonResult& result);
// Every ranked candidate with its scores (PRESS and CV RMSE, R^2, adjusted R^2, AICc, ...)
// and its whole fit (parameters, standard errors, correlations: fitters' ToJson), then the
// failed ones with their reasons.
nlohmann::json RankingJson(const ComparisonResult& result);
// The leave-one-out RMSE of a fit from its own diagnostics: the deleted residuals
// t_i s / sqrt(1 - h_i) (exact for a linear fit, the linearisation at the optimum otherwise;
// PRESS of Allen 1974); NaN where the fit has no per-point diagnostics.
double PressRmse(const FitResult& fit);
// One paragraph: the winner, its margin and Akaike weight, its physics findings and
// insignificant terms, and the best extrapolating candidate.
std::string Verdict(const ComparisonResult& result);

struct ComparisonFiles {
  std::vector<std::string> written;   // paths
  std::vector<std::string> warnings;  // e.g. plots skipped without gnuplot
};

// Writes DIR/compare.csv, DIR/compare.md, DIR/compare.json and DIR/*.svg|png (created if missing).
// Every file is written whole (temporary name, then rename). With `batch` the figures are added to
// it (rendered when the caller runs it) instead of being rendered here.
ComparisonFiles WriteComparison(const ComparisonResult& result, const std::string& dir,
                                size_t plotted_candidates = 6, GnuplotBatch* batch = nullptr,
                                bool every_candidate_panel = true);

}  // namespace mvemcal
