#pragma once
// The one writer of a CSV text field, used by every CSV the project writes (a scenario, log
// or file name is the user's, and may hold anything):
// - control characters other than tab and newline are written as \xNN (error.h's
//   Printable), so that no escape sequence or carriage return reaches a terminal or a cell;
// - a field that begins with '=', '+', '-', '@', a tab or a carriage return gets a leading
//   apostrophe (the OWASP rule against CSV injection: a spreadsheet would take it for a
//   formula), unless it is that one character alone, which computes nothing (the unit "-"
//   stays "-");
// - per RFC 4180 the field is then as it is, or in double quotes (doubled inside) when it
//   holds a comma, a quote, a carriage return or a newline.
// Numbers are not text: they are formatted into the row directly (a negative number stays
// -1.5), never through CsvField.

#include <string>

#include "model/common/error.h"

namespace mvemcal {

inline std::string CsvField(const std::string& text) {
  std::string s = Printable(text);
  if (s.size() > 1 && std::string("=+-@\t\r").find(s.front()) != std::string::npos) {
    s.insert(s.begin(), '\'');
  }
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace mvemcal
