#include "report/report_text.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>

#include "report/html.h"

namespace mvemcal {
namespace {

// The exponent of the error's second significant digit (its last shown), after rounding to
// two digits (9.96 becomes 10: one place up); NaN without a finite positive error.
double LastPlace(double std_error) {
  if (!(std::isfinite(std_error) && std_error > 0.0)) return std::nan("");
  double place = std::floor(std::log10(std_error)) - 1.0;
  if (std::round(std_error / std::pow(10.0, place)) >= 100.0) place += 1.0;
  return place;
}

bool NeedsScientific(double place) { return place < -6.0 || place > 4.0; }

double RoundAt(double x, double place) {
  return std::round(x / std::pow(10.0, place)) * std::pow(10.0, place);
}

std::string NoNegativeZero(std::string s) {
  const std::string mantissa = s.substr(0, s.find_first_of("eE"));
  if (!s.empty() && s[0] == '-' && mantissa.find_first_of("123456789") == std::string::npos) {
    s.erase(0, 1);
  }
  return s;
}

// x rounded at 10^place, in fixed notation.
std::string Fixed(double x, double place) {
  return NoNegativeZero(
      fmt::format("{:.{}f}", RoundAt(x, place), static_cast<int>(std::max(0.0, -place))));
}

// x rounded at 10^place, as a mantissa times 10^exponent.
std::string Scientific(double x, double place, double exponent) {
  const int decimals = static_cast<int>(std::max(0.0, exponent - place));
  return NoNegativeZero(fmt::format("{:.{}f}e{:+03d}", RoundAt(x, place) / std::pow(10.0, exponent),
                                    decimals, static_cast<int>(exponent)));
}

// The exponent of x rounded at 10^place (the place's next one up for a value that rounds to 0).
double ExponentOf(double x, double place) {
  const double r = RoundAt(x, place);
  return r != 0.0 ? std::floor(std::log10(std::abs(r))) : place + 1.0;
}

std::string Shown(double x, double place, double exponent) {
  if (!std::isfinite(x)) return fmt::format("{}", x);
  return NeedsScientific(place) ? Scientific(x, place, exponent) : Fixed(x, place);
}

}  // namespace

Rounded RoundToError(double value, double std_error, int digits) {
  const double place = LastPlace(std_error);
  if (std::isnan(place)) {
    return {fmt::format("{:.{}g}", value, digits), std_error == 0.0 ? "0" : "n/a"};
  }
  // Both at the value's exponent, so they read together.
  const double exponent = std::isfinite(value) ? ExponentOf(value, place) : place + 1.0;
  return {Shown(value, place, exponent), Shown(std_error, place, exponent)};
}

std::string RoundLike(double value, double std_error, int digits) {
  const double place = LastPlace(std_error);
  if (std::isnan(place)) return fmt::format("{:.{}g}", value, digits);
  return Shown(value, place, std::isfinite(value) ? ExponentOf(value, place) : place + 1.0);
}

std::string MarkdownInline(const std::string& text) {
  std::string out;
  size_t i = 0;
  while (i < text.size()) {
    if (text.compare(i, 2, "**") == 0) {
      // The closing marker, past any code span (an expression's ** is a power).
      size_t end = i + 2;
      while (end < text.size() && text.compare(end, 2, "**") != 0) {
        if (text[end] == '`') {
          const size_t close = text.find('`', end + 1);
          end = close == std::string::npos ? end + 1 : close + 1;
        } else {
          ++end;
        }
      }
      if (end >= text.size()) end = std::string::npos;
      if (end != std::string::npos && end > i + 2) {
        out += "<strong>" + MarkdownInline(text.substr(i + 2, end - i - 2)) + "</strong>";
        i = end + 2;
        continue;
      }
    } else if (text[i] == '`') {
      const size_t end = text.find('`', i + 1);
      if (end != std::string::npos && end > i + 1) {
        out += "<code>" + MarkupEscape(text.substr(i + 1, end - i - 1)) + "</code>";
        i = end + 1;
        continue;
      }
    }
    // Up to the next marker, escaped; what MarkdownEscape wrote (a backslash escape, &lt;,
    // &gt;, &amp;) read back first.
    std::string plain;
    size_t stop = i;
    while (stop < text.size() &&
           (stop == i || (text[stop] != '`' && text.compare(stop, 2, "**") != 0))) {
      if (text[stop] == '\\' && stop + 1 < text.size() &&
          std::ispunct(static_cast<unsigned char>(text[stop + 1]))) {
        plain += text[stop + 1];
        stop += 2;
        continue;
      }
      const char* entity = text.compare(stop, 4, "&lt;") == 0    ? "<"
                           : text.compare(stop, 4, "&gt;") == 0  ? ">"
                           : text.compare(stop, 5, "&amp;") == 0 ? "&"
                                                                 : nullptr;
      if (entity != nullptr) {
        plain += entity;
        stop += *entity == '&' ? 5 : 4;
        continue;
      }
      plain += text[stop++];
    }
    out += MarkupEscape(plain);
    i = stop;
  }
  return out;
}

}  // namespace mvemcal
