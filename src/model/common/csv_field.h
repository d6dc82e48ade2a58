#pragma once
// One CSV field per RFC 4180: as it is, or in double quotes (doubled inside) when it holds a
// comma, a quote, a carriage return or a newline. Every CSV the project writes puts its text
// fields through it (a scenario or log name is the user's, and may hold any of them).

#include <string>

namespace mvemcal {

inline std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace mvemcal
