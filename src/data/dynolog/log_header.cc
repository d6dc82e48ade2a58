#include "data/dynolog/log_header.h"

#include <fmt/format.h>

#include <algorithm>
#include <string_view>
#include <unordered_map>

#include "model/common/error.h"
#include "model/units/quantities.h"

namespace mvemcal::dynolog {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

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

}  // namespace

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
        // Kept as valid UTF-8 (a Latin-1 comment's bytes as \xNN), for it reaches JSON.
        log->metadata.push_back(Printable(TrimView(view)));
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
      throw InputError(
          path, header_line, col,
          fmt::format("duplicate column '{}' (also column {})", name, h.columns[it->second]));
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

std::map<std::string, ColumnMapping> EffectiveColumnMap(const ReadOptions& options) {
  std::map<std::string, ColumnMapping> column_map;
  if (options.engine != nullptr) column_map = options.engine->columns;
  for (const auto& [q, m] : options.column_map) column_map[q] = m;
  return column_map;
}

}  // namespace mvemcal::dynolog
