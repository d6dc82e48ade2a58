#pragma once
// The validation's tables as files (report layer: validation computes, this renders): table
// 6.1, the measured runs' errors, the replays' signals and the closure, as CSV and Markdown;
// the validation's own summary and directory (`mvemcal validate`).

#include <string>
#include <vector>

#include "validation/validation.h"

namespace mvemcal {

// A replay's measured and simulated signals at the run's samples (time from the run's start).
std::string ReplayCsv(const ReplayResult& r);
std::string Table61Csv(const std::vector<Table61Row>& rows);
std::string Table61Markdown(const std::vector<Table61Row>& rows);
std::string TransientCsv(const std::vector<TransientError>& rows);
std::string TransientMarkdown(const std::vector<TransientError>& rows);
std::string ClosureCsv(const std::vector<ClosureSummary>& rows);
std::string ClosurePointsCsv(const std::vector<ClosurePoint>& points);
std::string ClosureMarkdown(const std::vector<ClosureSummary>& rows);

// `mvemcal validate`: its summary (printed), and its tables written into `dir`
// (table_6_1.csv, transient.csv, replay_<name>.csv, closure.csv, closure_points.csv,
// validation.md).
std::string ValidationMarkdown(const ValidationResult& v);
void WriteValidation(const ValidationResult& v, const std::string& dir);

}  // namespace mvemcal
