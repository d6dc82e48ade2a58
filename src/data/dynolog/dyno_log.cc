// ReadDynoLog: a CSV log's header, then its rows, each checked (the lexer, the header, the
// row checks and the derived columns have their own files, LogFromColumns too).
#include "data/dynolog/dyno_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "data/dynolog/csv_lexer.h"
#include "data/dynolog/derived_columns.h"
#include "data/dynolog/log_header.h"
#include "data/dynolog/mat_log.h"
#include "data/dynolog/relaxations.h"
#include "data/dynolog/row_checks.h"
#include "model/common/error.h"

namespace mvemcal {

const Column& DynoLog::at(const std::string& quantity) const {
  const auto it = values.find(quantity);
  if (it == values.end()) {
    throw InputError(path, 0, 0, fmt::format("the log has no column for {}", quantity));
  }
  return it->second;
}

const LogColumn* DynoLog::column(const std::string& quantity) const {
  for (const LogColumn& c : columns) {
    if (c.quantity == quantity) return &c;
  }
  return nullptr;
}

using namespace dynolog;  // the reader's parts: lexer, header, row checks, derived columns

namespace {

// Large logs: filling fresh column buffers costs one page fault per 4 KiB, which dominates
// the load time of a million-row log (measured: 260 ms of faults for 72 MB on this
// machine's kind, 65 ms with huge pages); ask the kernel for transparent huge pages on them
// (a hint, ignored where unsupported).
void AdviseHugePages(void* data, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

// Reserves the columns for the rows that a file of `file_bytes` holds at `line_length`
// characters a row (from the first data row).
void ReserveRows(uintmax_t file_bytes, size_t line_length, LogHeader* h, DynoLog* log) {
  const size_t estimate =
      std::min<size_t>(50'000'000, static_cast<size_t>(1.1 * static_cast<double>(file_bytes) /
                                                       static_cast<double>(line_length + 1)) +
                                       1024);
  for (Source& s : h->sources) s.out->reserve(estimate);
  log->lines.reserve(estimate);
  AdviseHugePages(log->lines.data(), log->lines.capacity() * sizeof(int));
}

// The data rows after the header, each checked cell by cell; time strictly increasing.
void ReadRows(io::LineReader* reader, const std::string& path, const ReadOptions& options,
              LogHeader* h, DynoLog* log) {
  std::error_code size_error;
  const uintmax_t file_bytes = std::filesystem::file_size(path, size_error);
  for (Source& s : h->sources) s.out = &log->values[s.quantity];
  int max_field = 0;
  for (const Source& s : h->sources) max_field = std::max(max_field, s.field);
  const int time_index = [&] {
    for (size_t k = 0; k < h->sources.size(); ++k) {
      if (h->sources[k].quantity == "time") return static_cast<int>(k);
    }
    return -1;
  }();
  std::vector<Field> fields;
  std::vector<double> row(h->sources.size());
  double previous_time = -std::numeric_limits<double>::infinity();
  int previous_time_line = 0;
  try {
    char* line = nullptr;
    while ((line = reader->next_line()) != nullptr) {
      const int line_no = static_cast<int>(reader->get_file_line());
      const char* line_start = line;
      {
        const char* p = line;
        while (*p == ' ' || *p == '\t') ++p;
        if (*p == '\0' || *p == '#') continue;  // blank or comment line
      }
      SplitFields(line, &fields);
      if (log->lines.empty() && log->dropped_rows == 0 && !size_error) {
        ReserveRows(file_bytes, static_cast<size_t>(fields.back().end - line_start), h, log);
      }
      if (static_cast<int>(fields.size()) <= max_field) {
        throw InputError(
            path, line_no, static_cast<int>(std::strlen(line_start)) + 1,
            fmt::format("row has {} fields, the header has {}", fields.size(), h->names.size()));
      }
      if (fields.size() > h->names.size()) {
        ExtraFields(fields, line_start, line_no, path, *h, options.relax, log);
      }
      int implausible_kept = -1;
      if (!ParseRow(*h, fields, line_start, line_no, path, options, log, &row, &implausible_kept)) {
        ++log->dropped_rows;
        continue;
      }
      if (time_index >= 0) {
        const double t = row[static_cast<size_t>(time_index)];
        const Field& f =
            fields[static_cast<size_t>(h->sources[static_cast<size_t>(time_index)].field)];
        if (!(t > previous_time)) {
          auto strict = [&] {
            return InputError(
                path, line_no, static_cast<int>(f.begin - line_start) + 1,
                fmt::format("time {} is not after the previous row's (line {}): a "
                            "time series must be strictly increasing{}",
                            f.text, previous_time_line,
                            t == previous_time ? " (--relax duplicate-time drops a row that "
                                                 "repeats its predecessor's time)"
                                               : ""));
          };
          if (t != previous_time) throw strict();
          Relaxed(kDuplicateTime, options.relax, log, strict);
          ++log->dropped_rows;
          continue;
        }
        if (BelowMinTimeStep(t - previous_time)) {
          throw InputError(path, line_no, static_cast<int>(f.begin - line_start) + 1,
                           TimeStepMessage(t - previous_time,
                                           fmt::format("line {}", previous_time_line)));
        }
        previous_time = t;
        previous_time_line = line_no;
      }
      if (implausible_kept >= 0) {  // the row is kept: its implausible value counted once
        const Source& s = h->sources[static_cast<size_t>(implausible_kept)];
        const Field& f = fields[static_cast<size_t>(s.field)];
        Relaxed(kRange, options.relax, log, [&] {
          return InputError(
              path, line_no, static_cast<int>(f.begin - line_start) + 1,
              ImplausibleMessage(s, f.text, row[static_cast<size_t>(implausible_kept)]));
        });
      }
      for (size_t k = 0; k < h->sources.size(); ++k) h->sources[k].out->push_back(row[k]);
      log->lines.push_back(line_no);
    }
  } catch (const io::error::base& e) {
    throw InputError(path, static_cast<int>(reader->get_file_line()), 0, e.what());
  }
}

}  // namespace

DynoLog ReadDynoLog(const std::string& path, const ReadOptions& options) {
  if (IsMatFile(path)) return ReadMatLog(path, options);
  const std::unique_ptr<io::LineReader> reader = OpenLines(path, "log file");
  DynoLog log;
  log.path = path;
  int header_line = 0;
  char* line = ReadToHeader(reader.get(), path, &log, &header_line);
  const std::map<std::string, ColumnMapping> column_map = EffectiveColumnMap(options);
  LogHeader header = ParseHeader(line, header_line, path, column_map, options.engine, &log);
  CheckHeader(header, column_map, path, options);
  ReadRows(reader.get(), path, options, &header, &log);
  FinishLog(path, header_line, options, &log);
  return log;
}

}  // namespace mvemcal
