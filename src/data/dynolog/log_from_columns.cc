// LogFromColumns: a log from named columns of numbers (a .mat file's, the Python module's).
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "data/dynolog/derived_columns.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/log_header.h"
#include "data/dynolog/relaxations.h"
#include "data/dynolog/row_checks.h"
#include "model/common/error.h"

namespace mvemcal {
namespace {

using namespace dynolog;  // the reader's parts: header, row checks, derived columns

// The columns' names as a header row, resolved and checked as a CSV header's.
LogHeader HeaderOfColumns(const std::string& path, const std::vector<NamedColumn>& data,
                          const ReadOptions& options, DynoLog* log) {
  std::string joined;
  for (const NamedColumn& c : data) {
    if (c.name.find_first_of(",;\t") != std::string::npos) {
      throw InputError(path, 0, 0, fmt::format("variable '{}': a name without separators", c.name));
    }
    joined += (joined.empty() ? "" : ",") + c.name;
  }
  if (data.empty()) {
    throw InputError(path, 0, 0, "no numeric vector variables: expected one per quantity");
  }
  std::vector<char> line(joined.begin(), joined.end());
  line.push_back('\0');
  const std::map<std::string, ColumnMapping> column_map = EffectiveColumnMap(options);
  LogHeader h;
  try {
    h = ParseHeader(line.data(), 0, path, column_map, options.engine, log);
    CheckHeader(h, column_map, path, options);
  } catch (const InputError& e) {
    // The header's character columns mean nothing here; a .mat variable carries no unit.
    std::string message = e.message();
    if (message.find("has no unit") != std::string::npos) {
      message +=
          " (a .mat variable carries no unit: map it in the column map with one, e.g. "
          "\"engine_speed\": {\"column\": \"N\", \"unit\": \"rpm\"})";
    }
    throw InputError(path, 0, 0, message);
  }
  return h;
}

// The rows of the columns that feed quantities: the same in each, else an InputError.
size_t RowCount(const std::string& path, const std::vector<NamedColumn>& data, const LogHeader& h) {
  size_t n = 0;
  const NamedColumn* first = nullptr;
  for (const Source& s : h.sources) {
    const NamedColumn& c = data[static_cast<size_t>(s.field)];
    if (first == nullptr) {
      first = &c;
      n = c.values.size();
    } else if (c.values.size() != n) {
      throw InputError(path, 0, 0,
                       fmt::format("variable '{}' has {} rows, '{}' has {}: every column of a "
                                   "log has one value per row",
                                   c.name, c.values.size(), first->name, n));
    }
  }
  return n;
}

// Row i's values in SI into `row`, checked as the CSV reader checks its cells (ParseRow):
// false when the row is to be dropped; `implausible_kept` as ParseRow's.
bool RowValues(const std::string& path, const std::vector<NamedColumn>& data, const LogHeader& h,
               size_t i, const ReadOptions& options, DynoLog* log, std::vector<double>* row_out,
               int* implausible_kept) {
  std::vector<double>& row = *row_out;
  *implausible_kept = -1;
  for (size_t k = 0; k < h.sources.size(); ++k) {
    const Source& s = h.sources[k];
    const NamedColumn& c = data[static_cast<size_t>(s.field)];
    const double v = c.values[i];
    if (!std::isfinite(v)) {
      Relaxed(kDropInvalid, options.relax, log, [&] {
        return InputError(path, 0, 0,
                          fmt::format("variable '{}', row {}: {} is not a finite number "
                                      "(--drop-invalid drops such rows)",
                                      c.name, i + 1, v));
      });
      return false;
    }
    row[k] = s.unit->ToSi(v);
    if (Unrepresentable(row[k])) {
      Relaxed(kDropInvalid, options.relax, log, [&] {
        return InputError(path, 0, 0,
                          fmt::format("variable '{}', row {}: {:g} is {:g} in SI: no value a "
                                      "sensor logs (--drop-invalid drops such rows)",
                                      c.name, i + 1, v, row[k]));
      });
      return false;
    }
    if (Impossible(s, row[k])) {
      throw InputError(path, 0, 0,
                       fmt::format("variable '{}', row {}: {} = {:g} {} is physically "
                                   "impossible: expected {}",
                                   c.name, i + 1, s.quantity, v, s.unit->symbol, s.expected));
    }
    if (Implausible(s, row[k])) {  // as the CSV reader checks it
      if (options.relax.range) {
        if (*implausible_kept < 0) *implausible_kept = static_cast<int>(k);
      } else {
        Relaxed(kDropInvalid, options.relax, log, [&] {
          return InputError(path, 0, 0,
                            fmt::format("variable '{}', row {}: {}", c.name, i + 1,
                                        ImplausibleMessage(s, fmt::format("{:g}", v), row[k])));
        });
        return false;
      }
    }
  }
  return true;
}

// Time on the rows kept, as the CSV reader checks it: false for a row that repeats its
// predecessor's time (--relax duplicate-time), an InputError for time running backwards.
bool TimeAdvances(const std::string& path, const std::vector<NamedColumn>& data, const LogHeader& h,
                  size_t i, const std::vector<double>& row, const ReadOptions& options,
                  DynoLog* log, double* previous_time, size_t* previous_row) {
  for (size_t k = 0; k < h.sources.size(); ++k) {
    if (h.sources[k].quantity != "time") continue;
    if (!(row[k] > *previous_time)) {
      auto strict = [&] {
        return InputError(
            path, 0, 0,
            fmt::format("variable '{}', row {}: time {:g} s is not after the previous row's "
                        "({}): a time series must be strictly increasing{}",
                        data[static_cast<size_t>(h.sources[k].field)].name, i + 1, row[k],
                        *previous_row,
                        row[k] == *previous_time ? " (--relax duplicate-time drops a row that "
                                                   "repeats its predecessor's time)"
                                                 : ""));
      };
      if (row[k] != *previous_time) throw strict();
      Relaxed(kDuplicateTime, options.relax, log, strict);
      return false;
    }
    if (BelowMinTimeStep(row[k] - *previous_time)) {
      throw InputError(path, 0, 0,
                       fmt::format("variable '{}', row {}: {}",
                                   data[static_cast<size_t>(h.sources[k].field)].name, i + 1,
                                   TimeStepMessage(row[k] - *previous_time,
                                                   fmt::format("row {}", *previous_row))));
    }
    *previous_time = row[k];
    *previous_row = i + 1;
  }
  return true;
}

}  // namespace

DynoLog LogFromColumns(const std::string& path, const std::vector<NamedColumn>& data,
                       const ReadOptions& options) {
  DynoLog log;
  log.path = path;
  const LogHeader h = HeaderOfColumns(path, data, options, &log);
  const size_t n = RowCount(path, data, h);
  for (const Source& s : h.sources) log.values[s.quantity].reserve(n);
  std::vector<double> row(h.sources.size());
  double previous_time = -std::numeric_limits<double>::infinity();
  size_t previous_row = 0;
  for (size_t i = 0; i < n; ++i) {
    int implausible_kept = -1;
    if (!RowValues(path, data, h, i, options, &log, &row, &implausible_kept) ||
        !TimeAdvances(path, data, h, i, row, options, &log, &previous_time, &previous_row)) {
      ++log.dropped_rows;
      continue;
    }
    if (implausible_kept >= 0) {  // the row is kept: its implausible value counted once
      const Source& s = h.sources[static_cast<size_t>(implausible_kept)];
      const NamedColumn& c = data[static_cast<size_t>(s.field)];
      const double si = row[static_cast<size_t>(implausible_kept)];
      Relaxed(kRange, options.relax, &log, [&] {
        return InputError(path, 0, 0,
                          fmt::format("variable '{}', row {}: {}", c.name, i + 1,
                                      ImplausibleMessage(s, fmt::format("{:g}", c.values[i]), si)));
      });
    }
    for (size_t k = 0; k < h.sources.size(); ++k)
      log.values[h.sources[k].quantity].push_back(row[k]);
    log.lines.push_back(static_cast<int>(i + 1));
  }
  FinishLog(path, 0, options, &log);
  return log;
}

}  // namespace mvemcal
