#pragma once
// The checks of one data row of a CSV log: fields beyond the header, then each cell a number
// whose SI value is representable, physically possible and plausible (each of these unless
// relaxed, data/dynolog/relaxations.h). LogFromColumns checks its values the same way.

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "data/dynolog/csv_lexer.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/log_header.h"

namespace mvemcal::dynolog {

// A row with more fields than the header: refused (the values would shift into the wrong
// columns) unless relaxed or every extra field is empty (a trailing separator). A decimal
// comma ("50,0") is named as the likely cause.
void ExtraFields(const std::vector<Field>& fields, const char* line_start, int line_no,
                 const std::string& path, const LogHeader& h, const Relaxations& relax,
                 DynoLog* log);

// Whether an SI value lies outside its quantity's plausible range.
inline bool Impossible(const Source& s, double si) {
  return s.expected != nullptr &&
         (si < s.lower || (s.strict_lower && si <= s.lower) || si > s.upper);
}

// What to say of a value beyond what a test cell logs (`text` as given), naming the units
// that would make it plausible ("did you mean kPa?").
std::string ImplausibleMessage(const Source& s, std::string_view text, double si);

inline bool Implausible(const Source& s, double si) {
  return !(si >= s.plausible_lower && si <= s.plausible_upper);
}

// Whether a value converted to SI is no number a sensor logs: beyond a double (1e306 kPa),
// or subnormal (4e-320 rpm).
inline bool Unrepresentable(double si) {
  return !std::isfinite(si) || (si != 0.0 && !std::isnormal(si));
}

// The shortest time step a log may have [s]: 1 us, a 1 MHz logger. Test cells log mean value
// data at 1 kHz at most, indicating (crank-angle) systems at 10 kHz, 100 us; a smaller step
// is a time column in another unit than its header says (us or ns logged as s), or time
// stamps rounded to nothing.
inline constexpr double kMinTimeStep = 1e-6;

// A step shorter than kMinTimeStep, with room for the rounding of the time stamps' difference
// (10.000001 - 10 is 9.99999997e-7 in double: a 1 MHz log is not refused).
inline bool BelowMinTimeStep(double step) { return step < kMinTimeStep * (1.0 - 1e-6); }

// What to say of a time `step` [s] below kMinTimeStep after the row at `previous` ("line 12",
// "row 11").
std::string TimeStepMessage(double step, const std::string& previous);

// One data row's cells in SI into `row`, in the order of h.sources. False when the row is
// to be dropped (--drop-invalid); an InputError naming the cell otherwise.
// `implausible_kept`: the first source whose implausible value --relax range kept, -1 when
// none (counted by the caller once the row is kept).
bool ParseRow(const LogHeader& h, const std::vector<Field>& fields, const char* line_start,
              int line_no, const std::string& path, const ReadOptions& options, DynoLog* log,
              std::vector<double>* row, int* implausible_kept);

}  // namespace mvemcal::dynolog
