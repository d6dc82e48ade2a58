#pragma once
// A log's header: the comment lines before it, its names resolved to quantities and units
// (canonical name[unit] or through the column map), and its check against what the use
// needs. The CSV reader and LogFromColumns share it.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "data/dynolog/csv_lexer.h"
#include "data/dynolog/dyno_log.h"
#include "model/units/units.h"

namespace mvemcal::dynolog {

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
char* ReadToHeader(io::LineReader* reader, const std::string& path, DynoLog* log, int* header_line);

// The header row's columns, each resolved to a quantity and unit or ignored.
LogHeader ParseHeader(char* line, int header_line, const std::string& path,
                      const std::map<std::string, ColumnMapping>& column_map,
                      const EngineSpec* engine, DynoLog* log);

// The header against what the use needs: required columns present, defaultable from the
// engine, or derivable; mapped columns that the use needs present; no two throttle columns.
void CheckHeader(const LogHeader& h, const std::map<std::string, ColumnMapping>& column_map,
                 const std::string& path, const ReadOptions& options);

// The effective column map: the engine's, overridden by the options'.
std::map<std::string, ColumnMapping> EffectiveColumnMap(const ReadOptions& options);

}  // namespace mvemcal::dynolog
