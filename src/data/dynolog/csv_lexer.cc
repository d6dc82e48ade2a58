#include "data/dynolog/csv_lexer.h"

#include <fmt/format.h>

#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "model/common/error.h"
#include "model/common/read_file.h"

namespace mvemcal::dynolog {

std::string_view TrimView(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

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

std::unique_ptr<io::LineReader> OpenLines(const std::string& path, const char* what) {
  UniqueFile file = OpenInputFile(path, what, kMaxLogFileBytes);
  try {
    return std::make_unique<io::LineReader>(path, file.release());
  } catch (const io::error::base& e) {
    throw InputError(path, 0, 0, e.what());
  }
}

}  // namespace mvemcal::dynolog
