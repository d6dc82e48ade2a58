#pragma once
// Dyno logs in (DESIGN.md section 4): a CSV file to validated SI columns.
//
// Format: comma-separated, optional leading '#' comment lines (kept as metadata), one header
// row, CRLF or LF line ends, a UTF-8 BOM tolerated, fields optionally double-quoted ("" is a
// quote inside a quoted field). Canonical headers carry their unit, `manifold_pressure[kPa]`;
// dimensionless quantities may omit it (`lambda`). Foreign names come in through a column map
// (engine.json "columns" or a separate file). Columns that are neither canonical nor mapped
// are ignored (and listed). Every value is converted to SI on load; throttle position is
// mapped to an angle through the engine's closed and open angles; ambient pressure and
// temperature and manifold temperature default from engine.json when absent.
//
// Bad input is an InputError naming file, line and column (character column of the field)
// and what was expected; see ReadDynoLog.

#include <map>
#include <string>
#include <vector>

#include "data/dynolog/column.h"
#include "model/engine/engine_spec.h"

namespace mvemcal {

// Checks of a log's rows that a user may relax where the data need it (`--relax NAME,...`, or
// a manifest entry's "relax"). The rest is never relaxed: impossible values (an absolute
// pressure <= 0), time running backwards, unknown or duplicate columns and units. A relaxed
// finding is not silent: DynoLog::relaxed counts it and keeps the strict read's message for
// the first, and every command reports it (RelaxedWarnings).
struct Relaxations {
  bool drop_invalid = false;    // "drop-invalid": a row with a NaN, inf, empty or implausible
                                // cell is dropped
  bool extra_fields = false;    // "extra-fields": fields beyond the header are ignored
  bool duplicate_time = false;  // "duplicate-time": a row at its predecessor's time is dropped
  bool range = false;  // "range": an implausible value (outside what a test cell logs, though
                       // physically possible) is kept
  Relaxations operator|(const Relaxations& o) const {
    return {drop_invalid || o.drop_invalid, extra_fields || o.extra_fields,
            duplicate_time || o.duplicate_time, range || o.range};
  }
};
// "extra-fields,range" (comma-separated names as above, "all" for every one) into `relax`;
// InputError naming the unknown name and the known ones.
void ParseRelaxations(const std::string& names, Relaxations* relax);
std::vector<std::string> RelaxationNames();

// What a relaxation let pass in one log.
struct RelaxedFinding {
  std::string check;   // "extra-fields"
  std::string action;  // "extra fields ignored"
  size_t rows = 0;     // rows it concerned
  std::string first;   // the strict read's error for the first: "name.csv:line:col: ..."
};

struct LogColumn {
  std::string quantity;    // canonical name ("engine_speed")
  std::string header;      // as written in the file ("N"), empty when defaulted
  std::string unit;        // the file's unit ("rev/s"), or "SI" when defaulted
  int field = 0;           // 1-based field index in the file, 0 when not from the file
  bool defaulted = false;  // filled with the engine.json value
  bool derived = false;    // computed from another column (named in `unit`): throttle_angle
                           // from throttle_position, fuel_mass_flow from injection_time
};

struct DynoLog {
  std::string path;
  std::vector<std::string> metadata;         // '#' lines before the header, '#' stripped
  std::vector<LogColumn> columns;            // in file order, then defaulted / derived ones
  std::vector<std::string> ignored_columns;  // headers neither canonical nor mapped
  std::map<std::string, Column> values;      // quantity -> SI values, one per row
  std::vector<int> lines;                    // file line of each row (for later messages)
  size_t dropped_rows = 0;                   // rows dropped by a relaxation
  std::vector<RelaxedFinding> relaxed;       // what the relaxations let pass, by check
  bool in_memory = false;  // made from columns in memory (the Python module): no file to hash

  size_t rows() const { return lines.size(); }
  bool has(const std::string& quantity) const { return values.count(quantity) != 0; }
  const Column& at(const std::string& quantity) const;
  const LogColumn* column(const std::string& quantity) const;
  // A time series (has time) rather than a table of steady operating points.
  bool is_time_series() const { return has("time"); }
};

struct ReadOptions {
  // Engine: throttle range (position to angle, range checks), defaults for ambient state and
  // manifold temperature, and its column map. May be null for logs that need none of these.
  const EngineSpec* engine = nullptr;
  // Extra column map (e.g. --columns FILE); entries override the engine's.
  std::map<std::string, ColumnMapping> column_map;
  // The row checks relaxed (none by default).
  Relaxations relax;
  // Quantities the requested use needs, and how to name that use in messages.
  std::vector<std::string> required;
  std::string use = "this use";
  size_t min_rows = 1;
};

// Reads and validates a log. Throws InputError (exit code 2 at the command line) for: a file
// that cannot be read, an empty file, a header with no rows, fewer than min_rows rows, an
// unknown or duplicate column, a column map naming a column the header lacks, a missing
// required column, an unknown unit or one of the wrong dimension, a non-numeric cell, NaN or
// inf, an empty cell, a value outside its quantity's plausible range or beyond a double in
// SI, a row longer than the header, a time equal to its predecessor's (each of these unless
// relaxed), physically impossible
// values (absolute pressure <= 0, negative flow, negative speed, temperature <= 0 K,
// lambda <= 0, throttle outside its range), and time running backwards.
DynoLog ReadDynoLog(const std::string& path, const ReadOptions& options);

// One line per relaxed check of the log, for warnings: "sweep.csv: 3 rows relaxed by
// extra-fields (extra fields ignored); the first: sweep.csv:12:40: row has 9 fields, ...".
std::vector<std::string> RelaxedWarnings(const DynoLog& log);
// The same of every log, appended to `warnings`.
void AddRelaxedWarnings(const std::vector<DynoLog>& logs, std::vector<std::string>* warnings);

// MATLAB .mat logs (data/dynolog/mat_log.h) are read by ReadDynoLog too, by their
// extension. Both readers end here: a log from named columns of numbers, as read (a .mat
// file's vector variables, "s.field" for a struct's fields). The names resolve as a CSV
// header's do (column map, units, unknown and duplicate names), the values get the same
// checks, time order and derived columns; messages name the file, the variable and its row
// (the log's "lines" are the rows, from 1).
struct NamedColumn {
  std::string name;
  std::vector<double> values;
};
DynoLog LogFromColumns(const std::string& path, const std::vector<NamedColumn>& columns,
                       const ReadOptions& options);

// A plain numeric table for user-defined fits: columns by their header names (a header
// "x[m]" may be referred to as "x[m]" or "x"), no units, no physics checks; the same CSV
// conventions and the same errors (file, line, column) for malformed files, non-numeric
// cells, NaN, inf and empty cells in the columns asked for.
struct NumericTable {
  std::string path;
  std::vector<std::string> headers;       // as in the file
  std::map<std::string, Column> columns;  // the requested columns, by requested name
  // With `extended`: the same columns parsed in long double (strtold of the cell text), for
  // residuals near the rounding of double data.
  std::map<std::string, std::vector<long double>> extended;
  std::vector<int> lines;
  size_t rows() const { return lines.size(); }
};
NumericTable ReadNumericTable(const std::string& path, const std::vector<std::string>& columns,
                              bool extended = false);

}  // namespace mvemcal
