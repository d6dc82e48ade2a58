#pragma once
// What `mvemcal compare` writes: the ranking as a fixed-width table (stdout), CSV (one row
// per candidate in rank order, then the failed ones) and Markdown (the table, a verdict
// paragraph, failures with their reasons, notes), and the figures (gnuplot, SVG and PNG):
// the best candidates over the data, their residuals over the axis, and for the throttle
// and pressure slots the g forms over the angle (the seed's figure 4.6) and the pressure
// functions against the isentropic standard (figure 4.5).

#include <string>
#include <vector>

#include "fitters/select/compare.h"
#include "report/gnuplot.h"

namespace mvemcal {

std::string RankingText(const ComparisonResult& result);
std::string RankingCsv(const ComparisonResult& result);
std::string RankingMarkdown(const ComparisonResult& result);
// One paragraph: the winner, its margin and Akaike weight, its physics findings and
// insignificant terms, and the best extrapolating candidate.
std::string Verdict(const ComparisonResult& result);

struct ComparisonFiles {
  std::vector<std::string> written;   // paths
  std::vector<std::string> warnings;  // e.g. plots skipped without gnuplot
};

// Writes DIR/compare.csv, DIR/compare.md and DIR/*.svg|png (created if missing). Every file
// is written whole (temporary name, then rename).
// With `batch` the figures are added to it (rendered when the caller runs it) instead of
// being rendered here.
ComparisonFiles WriteComparison(const ComparisonResult& result, const std::string& dir,
                                size_t plotted_candidates = 6, GnuplotBatch* batch = nullptr,
                                bool every_candidate_panel = true);

}  // namespace mvemcal
