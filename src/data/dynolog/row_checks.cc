#include "data/dynolog/row_checks.h"

#include <fmt/format.h>

#include <cmath>

#include "data/dynolog/relaxations.h"
#include "model/common/error.h"
#include "model/units/units.h"

namespace mvemcal::dynolog {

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

std::string TimeStepMessage(double step, const std::string& previous) {
  return fmt::format(
      "time step {:.3g} s after the previous row's ({}) is below the shortest a log may have, "
      "{:g} s (a 1 MHz logger; test cells log at 1 kHz, indicating systems at 10 kHz at "
      "most): is the time column in another unit than its header says?",
      step, previous, kMinTimeStep);
}

}  // namespace mvemcal::dynolog
