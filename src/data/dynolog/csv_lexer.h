#pragma once
// The CSV lexer of dyno logs and numeric tables (the format: data/dynolog/dyno_log.h): a
// file's lines, each line's fields, and the numbers in them.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

// fast-cpp-csv-parser's error classes copy file names with strncpy, which GCC's
// -Wstringop-truncation flags when inlined; the header is third-party.
#pragma GCC diagnostic push
#if !defined( \
    __clang__)  // clang has no such warning (the asan-ubsan and fuzz presets build with it)
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#endif
#include <libfccp/csv.h>
#pragma GCC diagnostic pop

namespace mvemcal::dynolog {

struct Field {
  const char* begin;  // raw text, quotes included
  const char* end;
  std::string_view text;  // trimmed and unquoted
};

std::string_view TrimView(std::string_view s);

// Splits one line at commas outside double quotes. Quoted fields are unquoted in place
// ("" becomes "), which is safe because the unquoted text is never longer.
void SplitFields(char* line, std::vector<Field>* fields);

// Parses a decimal number. Clinger's fast path: when the digits fit in 2^53 and the
// decimal exponent in [-22, 22], one multiplication or division by an exact power of ten
// is correctly rounded; everything else (long mantissas, big exponents, nan, inf) goes to
// std::from_chars. Returns false when the text is not a number.
bool ParseNumber(std::string_view text, double* value);

// The file's lines through fast-cpp-csv-parser; an InputError when it cannot be read.
std::unique_ptr<io::LineReader> OpenLines(const std::string& path, const char* what);

}  // namespace mvemcal::dynolog
