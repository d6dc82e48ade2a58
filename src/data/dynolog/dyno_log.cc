#include "data/dynolog/dyno_log.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>
#include <unordered_map>
#if defined(__linux__)
#include <sys/mman.h>
#endif
// fast-cpp-csv-parser's error classes copy file names with strncpy, which GCC's
// -Wstringop-truncation flags when inlined; the header is third-party.
#pragma GCC diagnostic push
#if !defined(__clang__)  // clang has no such warning (the asan-ubsan and fuzz presets build with it)
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#endif
#include <libfccp/csv.h>
#pragma GCC diagnostic pop

#include "data/dynolog/mat_log.h"
#include "model/common/error.h"
#include "model/units/quantities.h"
#include "model/units/units.h"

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

namespace {

// The relaxable checks (Relaxations), by name, with what a relaxed finding does.
struct RelaxationInfo {
  const char* name;
  bool Relaxations::*flag;
  const char* action;
};
constexpr RelaxationInfo kDropInvalid{"drop-invalid", &Relaxations::drop_invalid, "dropped"};
constexpr RelaxationInfo kExtraFields{"extra-fields", &Relaxations::extra_fields,
                                      "extra fields ignored"};
constexpr RelaxationInfo kDuplicateTime{"duplicate-time", &Relaxations::duplicate_time, "dropped"};
constexpr RelaxationInfo kRange{"range", &Relaxations::range, "kept"};
constexpr const RelaxationInfo* kRelaxations[] = {&kDropInvalid, &kExtraFields, &kDuplicateTime,
                                                  &kRange};

// A finding of check `which`: thrown as `strict()` unless `relax` relaxes it, else counted in
// the log (`strict()` is made for the first one only, so relaxing a million rows costs no
// million messages).
template <typename MakeError>
void Relaxed(const RelaxationInfo& which, const Relaxations& relax, DynoLog* log,
             MakeError&& strict) {
  if (!(relax.*which.flag)) throw strict();
  for (RelaxedFinding& f : log->relaxed) {
    if (f.check == which.name) {
      ++f.rows;
      return;
    }
  }
  const InputError e = strict();  // its place under the file's name, as the warning's prefix
  log->relaxed.push_back({which.name, which.action, 1,
                          InputError::Format(std::filesystem::path(e.file()).filename().string(),
                                             e.line(), e.column(), e.message())});
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Field {
  const char* begin;  // raw text, quotes included
  const char* end;
  std::string_view text;  // trimmed and unquoted
};

std::string_view TrimView(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Splits one line at commas outside double quotes. Quoted fields are unquoted in place
// ("" becomes "), which is safe because the unquoted text is never longer.
void SplitFields(char* line, std::vector<Field>* fields) {
  fields->clear();
  char* p = line;
  while (true) {
    char* begin = p;
    while (*p == ' ' || *p == '\t') ++p;
    if (*p == '"') {
      char* out = p;
      char* start = p;
      ++p;
      while (*p != '\0') {
        if (*p == '"') {
          if (p[1] == '"') {
            *out++ = '"';
            p += 2;
            continue;
          }
          ++p;
          break;
        }
        *out++ = *p++;
      }
      char* text_end = out;
      while (*p != ',' && *p != '\0') ++p;  // anything after the closing quote is ignored
      fields->push_back({begin, p, TrimView(std::string_view(start, text_end - start))});
    } else {
      while (*p != ',' && *p != '\0') ++p;
      fields->push_back({begin, p, TrimView(std::string_view(begin, p - begin))});
    }
    if (*p == '\0') return;
    ++p;  // past the comma
  }
}

// One column of the file that feeds a quantity.
struct Source {
  std::string quantity;
  int field = 0;  // 0-based
  const Unit* unit = nullptr;
  Column* out = nullptr;
  // Plausibility of the SI value: lower/upper (inclusive unless strict), and what to say.
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool strict_lower = false;
  const char* expected = nullptr;
  // What an engine test cell logs (after conversion): beyond it, most likely a unit slip,
  // named with the units of the same dimension that would make the value plausible.
  double plausible_lower = -std::numeric_limits<double>::infinity();
  double plausible_upper = std::numeric_limits<double>::infinity();
  double typical = 1.0;  // SI: of the plausible units, the one nearest to this is named
  const char* plausible = nullptr;
  std::vector<const char*> alternatives;  // unit symbols to suggest
};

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

// Parses a decimal number. Clinger's fast path: when the digits fit in 2^53 and the
// decimal exponent in [-22, 22], one multiplication or division by an exact power of ten
// is correctly rounded; everything else (long mantissas, big exponents, nan, inf) goes to
// std::from_chars. Returns false when the text is not a number.
bool ParseNumber(std::string_view text, double* value) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const char* p = text.data();
  const char* end = p + text.size();
  bool negative = false;
  if (p != end && (*p == '-' || *p == '+')) {
    negative = *p == '-';
    ++p;
  }
  uint64_t mantissa = 0;
  int digits = 0;
  int exponent = 0;
  const char* start = p;
  while (p != end && *p >= '0' && *p <= '9') {
    if (digits < 19) {
      mantissa = mantissa * 10 + static_cast<uint64_t>(*p - '0');
      if (mantissa != 0) ++digits;
    } else {
      ++exponent;
    }
    ++p;
  }
  bool any = p != start;
  if (p != end && *p == '.') {
    ++p;
    const char* frac = p;
    while (p != end && *p >= '0' && *p <= '9') {
      if (digits < 19) {
        mantissa = mantissa * 10 + static_cast<uint64_t>(*p - '0');
        if (mantissa != 0) ++digits;
        --exponent;
      }
      ++p;
    }
    any = any || p != frac;
  }
  if (any && p != end && (*p == 'e' || *p == 'E')) {
    ++p;
    bool exp_negative = false;
    if (p != end && (*p == '-' || *p == '+')) {
      exp_negative = *p == '-';
      ++p;
    }
    int e = 0;
    const char* exp_start = p;
    while (p != end && *p >= '0' && *p <= '9' && e < 100000) {
      e = e * 10 + (*p - '0');
      ++p;
    }
    if (p == exp_start) any = false;
    exponent += exp_negative ? -e : e;
  }
  if (any && p == end && digits < 19 && mantissa <= (uint64_t{1} << 53) && exponent >= -22 &&
      exponent <= 22) {
    double v = static_cast<double>(mantissa);
    v = exponent < 0 ? v / kPow10[-exponent] : v * kPow10[exponent];
    *value = negative ? -v : v;
    return true;
  }
  // Slow path: the standard library's correctly rounded parser (also nan, inf).
  const char* b = text.data();
  if (*b == '+') ++b;
  const auto result = std::from_chars(b, end, *value);
  if (result.ec == std::errc::result_out_of_range) {
    *value = (text.front() == '-' ? -1.0 : 1.0) * std::numeric_limits<double>::infinity();
    return result.ptr == end;
  }
  return result.ec == std::errc() && result.ptr == end;
}

// Levenshtein distance, for "did you mean".
size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      cur[j] =
          std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1] ? 1 : 0)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

// The canonical quantity within two edits of `name` (a likely typo), or nullptr.
const char* NearestQuantity(std::string_view name) {
  if (name.size() < 4) return nullptr;
  for (const QuantityInfo& q : CanonicalQuantities()) {
    if (EditDistance(name, q.name) <= 2) return q.name;
  }
  return nullptr;
}

void SetLimits(Source* s, const EngineSpec* engine) {
  const std::string& q = s->quantity;
  if (const QuantityInfo* info = FindQuantity(q)) {
    const QuantityLimits& l = info->limits;
    s->lower = l.lower;
    s->upper = l.upper;
    s->strict_lower = l.strict_lower;
    s->expected = l.expected;
    s->plausible_lower = l.plausible_lower;
    s->plausible_upper = l.plausible_upper;
    s->plausible = l.plausible;
    s->typical = l.typical;
    s->alternatives = l.alternatives;
  }
  if (q == "throttle_angle") {
    // Sensor tolerance of 1 deg around the engine's mechanical range.
    const double closed = engine != nullptr ? engine->throttle.closed_angle : 0.0;
    const double open = engine != nullptr ? engine->throttle.open_angle : 90.0 * kDeg;
    s->lower = closed - 1.0 * kDeg;
    s->upper = open + 1.0 * kDeg;
    s->expected =
        "a throttle angle within the engine's closed and open angles (a position sensor's "
        "signal, in % or as a fraction of travel, maps as throttle_position[%] or [-])";
  }
}

// The file's lines through fast-cpp-csv-parser; an InputError when it cannot be read.
std::unique_ptr<io::LineReader> OpenLines(const std::string& path, const char* what) {
  FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    throw InputError(path, 0, 0, fmt::format("cannot open the {}: {}", what, std::strerror(errno)));
  }
  try {
    return std::make_unique<io::LineReader>(path, file);
  } catch (const io::error::base& e) {
    throw InputError(path, 0, 0, e.what());
  }
}

// Columns per header: beyond it a file is not a dyno log (and the checks stay linear).
constexpr size_t kMaxColumns = 10000;

// The header of a log: its names and the file columns that feed quantities.
struct LogHeader {
  int line = 0;
  std::vector<Field> fields;
  std::vector<std::string> names;
  std::vector<int> columns;  // 1-based character column of each name
  std::vector<Source> sources;
  std::map<std::string, int> quantity_field;  // quantity -> 0-based field
  bool has(const std::string& q) const { return quantity_field.count(q) != 0; }
  int column_of(const std::string& q) const {
    return columns[static_cast<size_t>(quantity_field.at(q))];
  }
};

// Comment lines (kept as the log's metadata), then the header row.
char* ReadToHeader(io::LineReader* reader, const std::string& path, DynoLog* log,
                   int* header_line) {
  char* line = nullptr;
  bool any_line = false;
  try {
    while ((line = reader->next_line()) != nullptr) {
      any_line = true;
      std::string_view view = TrimView(line);
      if (view.empty()) continue;
      if (view.front() == '#') {
        view.remove_prefix(1);
        log->metadata.emplace_back(TrimView(view));
        continue;
      }
      *header_line = static_cast<int>(reader->get_file_line());
      return line;
    }
  } catch (const io::error::base& e) {
    throw InputError(path, static_cast<int>(reader->get_file_line()), 0, e.what());
  }
  throw InputError(path, 0, 0,
                   any_line ? "no header row: the file holds only comments or blank lines"
                            : "empty file: expected a header row such as "
                              "time[s],engine_speed[rpm],manifold_pressure[kPa],...");
}

// The quantity and unit text of header name `name` at (line, col): by the column map, else
// as quantity[unit]. False for a column that feeds no quantity (ignored).
bool ResolveColumn(const std::string& name, const std::map<std::string, ColumnMapping>& map,
                   const std::string& path, int line, int col, std::string* quantity,
                   std::string* unit_text) {
  for (const auto& [q, m] : map) {
    if (m.column == name) {
      *quantity = q;
      *unit_text = m.unit;
    }
  }
  if (!quantity->empty()) return true;
  const size_t open = name.find('[');
  const std::string base = name.substr(0, open);
  const QuantityInfo* q = FindQuantity(base);
  if (q == nullptr) {
    // Extra columns are ignored, but a near miss of a canonical name is a typo.
    if (const char* near = NearestQuantity(base)) {
      throw InputError(path, line, col,
                       fmt::format("unknown column '{}': did you mean {}? (map foreign names "
                                   "with a column map)",
                                   name, near));
    }
    return false;
  }
  if (open == std::string::npos) {
    if (q->dimension != Dimension::kDimensionless) {
      throw InputError(path, line, col,
                       fmt::format("column '{}' has no unit: expected e.g. {}[{}]", name, base,
                                   SiSymbol(q->dimension)));
    }
    *unit_text = "-";
  } else {
    const size_t close = name.find(']', open);
    if (close == std::string::npos || close != name.size() - 1) {
      throw InputError(path, line, col,
                       fmt::format("column '{}': expected name[unit], e.g. {}[{}]", name, base,
                                   SiSymbol(q->dimension)));
    }
    *unit_text = name.substr(open + 1, close - open - 1);
  }
  *quantity = base;
  return true;
}

// The header row's columns, each resolved to a quantity and unit or ignored.
LogHeader ParseHeader(char* line, int header_line, const std::string& path,
                      const std::map<std::string, ColumnMapping>& column_map,
                      const EngineSpec* engine, DynoLog* log) {
  LogHeader h;
  h.line = header_line;
  const char* header_start = line;
  // Not text: a control character or a NUL (a PNG, a zip, a spreadsheet's binary file).
  for (const char* p = line; *p != '\0'; ++p) {
    const unsigned char c = static_cast<unsigned char>(*p);
    if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f) {
      throw InputError(path, header_line, static_cast<int>(p - line) + 1,
                       fmt::format("byte 0x{:02x} in the header: this is not a text CSV file", c));
    }
  }
  SplitFields(line, &h.fields);
  if (h.fields.size() > kMaxColumns) {
    throw InputError(path, header_line, 0,
                     fmt::format("{} columns in the header: more than {} (the limit)",
                                 h.fields.size(), kMaxColumns));
  }
  for (const Field& f : h.fields) {
    h.names.emplace_back(f.text);
    h.columns.push_back(static_cast<int>(f.begin - header_start) + 1);
  }
  std::unordered_map<std::string_view, size_t> seen;  // name -> first index
  for (size_t i = 0; i < h.names.size(); ++i) {
    const std::string& name = h.names[i];
    const int col = h.columns[i];
    if (const auto [it, fresh] = seen.emplace(name, i); !fresh) {
      throw InputError(path, header_line, col,
                       fmt::format("duplicate column '{}' (also column {})", name,
                                   h.columns[it->second]));
    }
    if (name.empty()) throw InputError(path, header_line, col, "empty column name in the header");
    std::string quantity, unit_text;
    if (!ResolveColumn(name, column_map, path, header_line, col, &quantity, &unit_text)) {
      log->ignored_columns.push_back(name);
      continue;
    }
    const Unit* unit = nullptr;
    try {
      unit = &ParseUnit(unit_text, FindQuantity(quantity)->dimension,
                        fmt::format("column '{}'", name));
    } catch (const InputError& e) {
      throw InputError(path, header_line, col, e.message());
    }
    if (h.has(quantity)) {
      throw InputError(path, header_line, col,
                       fmt::format("duplicate column for {}: '{}' and '{}'", quantity, name,
                                   h.names[static_cast<size_t>(h.quantity_field[quantity])]));
    }
    h.quantity_field[quantity] = static_cast<int>(i);
    Source s;
    s.quantity = quantity;
    s.field = static_cast<int>(i);
    s.unit = unit;
    SetLimits(&s, engine);
    h.sources.push_back(s);
    log->columns.push_back({quantity, name, unit_text, static_cast<int>(i) + 1, false, false});
  }
  if (h.sources.empty()) {
    throw InputError(path, header_line, 1,
                     "no column of a known quantity in the header: expected name[unit] columns "
                     "such as time[s],engine_speed[rpm],manifold_pressure[kPa]: is this a dyno "
                     "log?");
  }
  return h;
}

// The header against what the use needs: required columns present, defaultable from the
// engine, or derivable; mapped columns that the use needs present; no two throttle columns.
void CheckHeader(const LogHeader& h, const std::map<std::string, ColumnMapping>& column_map,
                 const std::string& path, const ReadOptions& options) {
  if (h.has("throttle_angle") && h.has("throttle_position")) {
    throw InputError(path, h.line, h.column_of("throttle_position"),
                     "duplicate throttle columns: give throttle_angle or throttle_position, not "
                     "both");
  }
  auto required = [&](const std::string& q) {
    return std::find(options.required.begin(), options.required.end(), q) != options.required.end();
  };
  for (const auto& [q, m] : column_map) {
    // A map for a column the file does not have: fine unless the use needs it.
    if (!h.has(q) && std::find(h.names.begin(), h.names.end(), m.column) == h.names.end() &&
        required(q)) {
      throw InputError(path, h.line, 0,
                       fmt::format("unknown column '{}': the column map gives it for {}, but the "
                                   "header has no such column",
                                   m.column, q));
    }
  }
  if (h.has("throttle_position") && options.engine == nullptr) {
    throw InputError(path, h.line, h.column_of("throttle_position"),
                     "throttle_position needs the engine's closed and open angles: give --engine");
  }
  auto available = [&](const std::string& q) {
    if (h.has(q)) return true;
    if (q == "throttle_angle") return h.has("throttle_position");
    if (q == "fuel_mass_flow") {
      return h.has("injection_time") && h.has("engine_speed") && options.engine != nullptr &&
             options.engine->injector.given();
    }
    if (q == "ambient_pressure" || q == "ambient_temperature" || q == "manifold_temperature") {
      return options.engine != nullptr;
    }
    return false;
  };
  for (const std::string& q : options.required) {
    if (available(q)) continue;
    std::string have;
    for (const std::string& name : h.names) have += (have.empty() ? "" : ", ") + name;
    throw InputError(path, h.line, 0,
                     fmt::format("missing required column '{}' for {}: the header has {}", q,
                                 options.use, have));
  }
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

// One data row's cells in SI into `row`, in the order of h.sources. False when the row is
// to be dropped (--drop-invalid); an InputError naming the cell otherwise.
// A row with more fields than the header: refused (the values would shift into the wrong
// columns) unless relaxed or every extra field is empty (a trailing separator). A decimal
// comma ("50,0") is named as the likely cause.
void ExtraFields(const std::vector<Field>& fields, const char* line_start, int line_no,
                 const std::string& path, const LogHeader& h, const Relaxations& relax,
                 DynoLog* log) {
  const size_t n = h.names.size();
  bool extra = false;
  for (size_t i = n; i < fields.size(); ++i) {
    extra = extra || fields[i].text.find_first_not_of(" \t\r") != std::string_view::npos;
  }
  if (!extra) return;
  auto digits = [](std::string_view t) {
    return !t.empty() && t.find_first_not_of("0123456789+-") == std::string_view::npos;
  };
  bool split_number = false;  // two integer fields side by side: "50,0"?
  for (size_t i = 0; i + 1 < fields.size(); ++i) {
    split_number = split_number || (digits(fields[i].text) && digits(fields[i + 1].text));
  }
  Relaxed(kExtraFields, relax, log, [&] {
    return InputError(path, line_no, static_cast<int>(fields[n].begin - line_start) + 1,
                      fmt::format("row has {} fields, the header has {}: the values would shift "
                                  "into the wrong columns{}",
                                  fields.size(), n,
                                  split_number ? " (a decimal comma, as in '50,0'? the decimal "
                                                 "separator must be '.'; if not, --relax "
                                                 "extra-fields ignores the extra fields)"
                                               : " (--relax extra-fields ignores the extra "
                                                 "fields)"));
  });
}

// Whether an SI value lies outside its quantity's plausible range.
bool Impossible(const Source& s, double si) {
  return s.expected != nullptr &&
         (si < s.lower || (s.strict_lower && si <= s.lower) || si > s.upper);
}

// What to say of a value beyond what a test cell logs (`text` as given), naming the units
// that would make it plausible ("did you mean kPa?").
std::string ImplausibleMessage(const Source& s, std::string_view text, double si) {
  const double given = s.unit->FromSi(si);
  const char* best = nullptr;
  double best_distance = INFINITY;
  for (const char* symbol : s.alternatives) {
    const Unit* u = FindUnit(symbol);
    if (u == nullptr || u->dimension != s.unit->dimension || u->symbol == s.unit->symbol) continue;
    const double other = u->ToSi(given);
    if (!(other >= s.plausible_lower && other <= s.plausible_upper) || !(other > 0.0)) continue;
    const double distance = std::abs(std::log(other / s.typical));
    if (distance < best_distance) best = symbol, best_distance = distance;
  }
  return fmt::format("{} = {} {} is implausible for an engine (expected {}){}", s.quantity, text,
                     s.unit->symbol, s.plausible,
                     best == nullptr ? std::string(": check the column's unit")
                                     : fmt::format(": did you mean {}?", best)) +
         " (a glitch of one sensor: --drop-invalid drops such rows; a value the engine really "
         "reached: --relax range keeps it)";
}

bool Implausible(const Source& s, double si) {
  return !(si >= s.plausible_lower && si <= s.plausible_upper);
}

// Whether a value converted to SI is no number a sensor logs: beyond a double (1e306 kPa),
// or subnormal (4e-320 rpm).
bool Unrepresentable(double si) { return !std::isfinite(si) || (si != 0.0 && !std::isnormal(si)); }

// `implausible_kept`: the first source whose implausible value --relax range kept, -1 when
// none (counted by the caller once the row is kept).
bool ParseRow(const LogHeader& h, const std::vector<Field>& fields, const char* line_start,
              int line_no, const std::string& path, const ReadOptions& options, DynoLog* log,
              std::vector<double>* row, int* implausible_kept) {
  *implausible_kept = -1;
  for (size_t k = 0; k < h.sources.size(); ++k) {
    const Source& s = h.sources[k];
    const Field& f = fields[static_cast<size_t>(s.field)];
    const int col = static_cast<int>(f.begin - line_start) + 1;
    const std::string& column = h.names[static_cast<size_t>(s.field)];
    const std::string_view text = f.text;
    double value = 0.0;
    if (text.empty()) {
      Relaxed(kDropInvalid, options.relax, log, [&] {
        return InputError(path, line_no, col,
                          fmt::format("empty cell in column '{}': expected a number "
                                      "(--drop-invalid drops such rows)",
                                      column));
      });
      return false;
    }
    if (!ParseNumber(text, &value)) {
      throw InputError(path, line_no, col,
                       fmt::format("'{}' in column '{}' is not a number", f.text, column));
    }
    if (!std::isfinite(value)) {
      Relaxed(kDropInvalid, options.relax, log, [&] {
        return InputError(path, line_no, col,
                          fmt::format("'{}' in column '{}' is not a finite number "
                                      "(--drop-invalid drops such rows)",
                                      f.text, column));
      });
      return false;
    }
    const double si = s.unit->ToSi(value);
    if (Unrepresentable(si)) {
      Relaxed(kDropInvalid, options.relax, log, [&] {
        return InputError(path, line_no, col,
                          fmt::format("'{}' in column '{}' is {:g} in SI: no value a sensor "
                                      "logs (--drop-invalid drops such rows)",
                                      f.text, column, si));
      });
      return false;
    }
    if (Impossible(s, si)) {
      throw InputError(path, line_no, col,
                       fmt::format("{} = {} {} is physically impossible: expected {}", s.quantity,
                                   f.text, s.unit->symbol, s.expected));
    }
    if (Implausible(s, si)) {
      if (options.relax.range) {  // a value the engine reached, kept
        if (*implausible_kept < 0) *implausible_kept = static_cast<int>(k);
      } else {  // a sensor glitch, dropped on request
        Relaxed(kDropInvalid, options.relax, log,
                [&] { return InputError(path, line_no, col, ImplausibleMessage(s, f.text, si)); });
        return false;
      }
    }
    (*row)[k] = si;
  }
  return true;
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
        if (!(t > previous_time)) {
          const Field& f =
              fields[static_cast<size_t>(h->sources[static_cast<size_t>(time_index)].field)];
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

// The throttle angle from a position, the fuel flow from the injection time (with the
// engine's injectors), and the engine's defaults for absent ambient and manifold temperature
// columns.
void AddDerivedColumns(const EngineSpec* engine, DynoLog* log) {
  const size_t n = log->rows();
  if (engine != nullptr && engine->injector.given() && !log->has("fuel_mass_flow") &&
      log->has("injection_time") && log->has("engine_speed")) {
    const InjectorSpec& inj = engine->injector;
    const Column& t_inj = log->values["injection_time"];
    const Column& w = log->values["engine_speed"];
    Column fuel(n);
    for (size_t i = 0; i < n; ++i) {
      const double cycles_per_second = w[i] / (4.0 * 3.14159265358979323846);
      fuel[i] = engine->cylinders * inj.pulses_per_cycle * std::max(t_inj[i] - inj.dead_time, 0.0) *
                inj.static_flow * cycles_per_second;
    }
    log->values["fuel_mass_flow"] = std::move(fuel);
    log->columns.push_back({"fuel_mass_flow", "", "from injection_time", 0, false, true});
  }
  if (log->has("throttle_position")) {
    const double closed = engine->throttle.closed_angle;
    const double open = engine->throttle.open_angle;
    Column angle(n);
    const Column& pos = log->values["throttle_position"];
    for (size_t i = 0; i < n; ++i) {
      angle[i] = closed + std::clamp(pos[i], 0.0, 1.0) * (open - closed);
    }
    log->values["throttle_angle"] = std::move(angle);
    log->columns.push_back({"throttle_angle", "", "from throttle_position", 0, false, true});
  }
  if (engine == nullptr) return;
  const std::pair<const char*, double> defaults[] = {
      {"ambient_pressure", engine->ambient_pressure},
      {"ambient_temperature", engine->ambient_temperature},
      {"manifold_temperature", engine->manifold_temperature},
  };
  for (const auto& [q, v] : defaults) {
    if (log->has(q)) continue;
    log->values[q] = Column(n, v);
    log->columns.push_back({q, "", "SI", 0, true, false});
  }
}

// The effective column map: the engine's, overridden by the options'.
std::map<std::string, ColumnMapping> EffectiveColumnMap(const ReadOptions& options) {
  std::map<std::string, ColumnMapping> column_map;
  if (options.engine != nullptr) column_map = options.engine->columns;
  for (const auto& [q, m] : options.column_map) column_map[q] = m;
  return column_map;
}

// What every log must have once read: rows, at least min_rows, then its derived columns.
void FinishLog(const std::string& path, int header_line, const ReadOptions& options,
               DynoLog* log_out) {
  DynoLog& log = *log_out;
  if (log.rows() == 0) {
    throw InputError(path, header_line, 0,
                     log.dropped_rows > 0
                         ? fmt::format("no valid data rows: all {} rows had NaN, inf, empty "
                                       "or implausible cells",
                                       log.dropped_rows)
                         : std::string("a header but no data rows"));
  }
  if (log.rows() < options.min_rows) {
    throw InputError(path, 0, 0,
                     fmt::format("only {} data rows: {} needs at least {}", log.rows(), options.use,
                                 options.min_rows));
  }
  AddDerivedColumns(options.engine, &log);
}

}  // namespace

void ParseRelaxations(const std::string& names, Relaxations* relax) {
  size_t begin = 0;
  while (begin <= names.size()) {
    size_t end = names.find(',', begin);
    if (end == std::string::npos) end = names.size();
    const std::string name(TrimView(std::string_view(names).substr(begin, end - begin)));
    bool known = name == "all";
    for (const RelaxationInfo* r : kRelaxations) {
      if (name == r->name || name == "all") {
        relax->*(r->flag) = true;
        known = true;
      }
    }
    if (!known) {
      throw InputError(fmt::format("'{}' is not a relaxable check: expected {} or all",
                                   Printable(name), fmt::join(RelaxationNames(), ", ")));
    }
    begin = end + 1;
  }
}

std::vector<std::string> RelaxationNames() {
  std::vector<std::string> names;
  for (const RelaxationInfo* r : kRelaxations) names.push_back(r->name);
  return names;
}

std::vector<std::string> RelaxedWarnings(const DynoLog& log) {
  std::vector<std::string> out;
  for (const RelaxedFinding& f : log.relaxed) {
    out.push_back(fmt::format("{}: {} {} relaxed by {} ({}); the first: {}",
                              std::filesystem::path(log.path).filename().string(), f.rows,
                              f.rows == 1 ? "row" : "rows", f.check, f.action, f.first));
  }
  return out;
}

void AddRelaxedWarnings(const std::vector<DynoLog>& logs, std::vector<std::string>* warnings) {
  for (const DynoLog& log : logs) {
    for (std::string& w : RelaxedWarnings(log)) warnings->push_back(std::move(w));
  }
}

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

DynoLog LogFromColumns(const std::string& path, const std::vector<NamedColumn>& data,
                       const ReadOptions& options) {
  DynoLog log;
  log.path = path;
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
    h = ParseHeader(line.data(), 0, path, column_map, options.engine, &log);
    CheckHeader(h, column_map, path, options);
  } catch (const InputError& e) {
    // The header's character columns mean nothing here; a .mat variable carries no unit.
    std::string message = e.message();
    if (message.find("has no unit") != std::string::npos) {
      message += " (a .mat variable carries no unit: map it in the column map with one, e.g. "
                 "\"engine_speed\": {\"column\": \"N\", \"unit\": \"rpm\"})";
    }
    throw InputError(path, 0, 0, message);
  }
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
  for (const Source& s : h.sources) log.values[s.quantity].reserve(n);
  std::vector<double> row(h.sources.size());
  double previous_time = -std::numeric_limits<double>::infinity();
  size_t previous_row = 0;
  for (size_t i = 0; i < n; ++i) {
    bool valid = true;
    int implausible_kept = -1;  // as ParseRow's
    for (size_t k = 0; k < h.sources.size() && valid; ++k) {
      const Source& s = h.sources[k];
      const NamedColumn& c = data[static_cast<size_t>(s.field)];
      const double v = c.values[i];
      if (!std::isfinite(v)) {
        Relaxed(kDropInvalid, options.relax, &log, [&] {
          return InputError(path, 0, 0,
                            fmt::format("variable '{}', row {}: {} is not a finite number "
                                        "(--drop-invalid drops such rows)",
                                        c.name, i + 1, v));
        });
        valid = false;
        break;
      }
      row[k] = s.unit->ToSi(v);
      if (Unrepresentable(row[k])) {
        Relaxed(kDropInvalid, options.relax, &log, [&] {
          return InputError(path, 0, 0,
                            fmt::format("variable '{}', row {}: {:g} is {:g} in SI: no value a "
                                        "sensor logs (--drop-invalid drops such rows)",
                                        c.name, i + 1, v, row[k]));
        });
        valid = false;
        break;
      }
      if (Impossible(s, row[k])) {
        throw InputError(path, 0, 0,
                         fmt::format("variable '{}', row {}: {} = {:g} {} is physically "
                                     "impossible: expected {}",
                                     c.name, i + 1, s.quantity, v, s.unit->symbol, s.expected));
      }
      if (Implausible(s, row[k])) {  // as the CSV reader checks it
        if (options.relax.range) {
          if (implausible_kept < 0) implausible_kept = static_cast<int>(k);
        } else {
          Relaxed(kDropInvalid, options.relax, &log, [&] {
            return InputError(path, 0, 0,
                              fmt::format("variable '{}', row {}: {}", c.name, i + 1,
                                          ImplausibleMessage(s, fmt::format("{:g}", v), row[k])));
          });
          valid = false;
          break;
        }
      }
    }
    if (!valid) {
      ++log.dropped_rows;
      continue;
    }
    // Time on the rows kept, as the CSV reader checks it.
    bool repeated_time = false;
    for (size_t k = 0; k < h.sources.size(); ++k) {
      if (h.sources[k].quantity != "time") continue;
      if (!(row[k] > previous_time)) {
        auto strict = [&] {
          return InputError(
              path, 0, 0,
              fmt::format("variable '{}', row {}: time {:g} s is not after the previous row's "
                          "({}): a time series must be strictly increasing{}",
                          data[static_cast<size_t>(h.sources[k].field)].name, i + 1, row[k],
                          previous_row,
                          row[k] == previous_time ? " (--relax duplicate-time drops a row that "
                                                    "repeats its predecessor's time)"
                                                  : ""));
        };
        if (row[k] != previous_time) throw strict();
        Relaxed(kDuplicateTime, options.relax, &log, strict);
        repeated_time = true;
        break;
      }
      previous_time = row[k];
      previous_row = i + 1;
    }
    if (repeated_time) {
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
    for (size_t k = 0; k < h.sources.size(); ++k) log.values[h.sources[k].quantity].push_back(row[k]);
    log.lines.push_back(static_cast<int>(i + 1));
  }
  FinishLog(path, 0, options, &log);
  return log;
}

NumericTable ReadNumericTable(const std::string& path, const std::vector<std::string>& wanted,
                              bool extended) {
  const std::unique_ptr<io::LineReader> reader = OpenLines(path, "data file");
  NumericTable table;
  table.path = path;
  char* line = nullptr;
  int header_line = 0;
  bool any_line = false;
  while ((line = reader->next_line()) != nullptr) {
    any_line = true;
    const std::string_view view = TrimView(line);
    if (view.empty() || view.front() == '#') continue;
    header_line = static_cast<int>(reader->get_file_line());
    break;
  }
  if (line == nullptr) {
    throw InputError(path, 0, 0,
                     any_line ? "no header row: the file holds only comments"
                              : "empty file: expected a header row of column names");
  }
  std::vector<Field> fields;
  SplitFields(line, &fields);
  for (const Field& f : fields) table.headers.emplace_back(f.text);
  std::vector<std::pair<int, Column*>> sources;
  std::vector<std::vector<long double>*> extended_out;
  for (const std::string& name : wanted) {
    int found = -1;
    for (size_t i = 0; i < table.headers.size(); ++i) {
      const std::string& h = table.headers[i];
      if (h == name || h.substr(0, h.find('[')) == name) found = static_cast<int>(i);
    }
    if (found < 0) {
      std::string have;
      for (const std::string& h : table.headers) have += (have.empty() ? "" : ", ") + h;
      throw InputError(path, header_line, 0,
                       fmt::format("no column '{}': the header has {}", name, have));
    }
    sources.push_back({found, &table.columns[name]});
    extended_out.push_back(extended ? &table.extended[name] : nullptr);
  }
  int max_field = 0;
  for (const auto& s : sources) max_field = std::max(max_field, s.first);
  while ((line = reader->next_line()) != nullptr) {
    const int line_no = static_cast<int>(reader->get_file_line());
    const char* line_start = line;
    {
      const char* p = line;
      while (*p == ' ' || *p == '\t') ++p;
      if (*p == '\0' || *p == '#') continue;
    }
    SplitFields(line, &fields);
    if (static_cast<int>(fields.size()) <= max_field) {
      throw InputError(
          path, line_no, static_cast<int>(std::strlen(line_start)) + 1,
          fmt::format("row has {} fields, the header has {}", fields.size(), table.headers.size()));
    }
    for (size_t k = 0; k < sources.size(); ++k) {
      const auto& [field, out] = sources[k];
      const Field& f = fields[static_cast<size_t>(field)];
      double value = 0.0;
      if (f.text.empty() || !ParseNumber(f.text, &value) || !std::isfinite(value)) {
        throw InputError(path, line_no, static_cast<int>(f.begin - line_start) + 1,
                         fmt::format("'{}' in column '{}' is not a finite number", f.text,
                                     table.headers[static_cast<size_t>(field)]));
      }
      out->push_back(value);
      if (extended_out[k] != nullptr) {
        const std::string text(f.text);
        extended_out[k]->push_back(std::strtold(text.c_str(), nullptr));
      }
    }
    table.lines.push_back(line_no);
  }
  if (table.rows() == 0) throw InputError(path, header_line, 0, "a header but no data rows");
  return table;
}

}  // namespace mvemcal
