#pragma once
// Numbers and text as the report shows them: a value rounded to its standard error's
// precision, and the little inline Markdown the verdicts use, as HTML.

#include <string>

namespace mvemcal {

// A value and its standard error as shown: the error to two significant digits, the value to
// the same decimal place (0.084809 +/- 0.04218 -> "0.085", "0.042"; 18.16 +/- 10.8 -> "18",
// "11"; 1234.5 +/- 123 -> "1230", "120"). Beyond 6 decimals or 5 integer digits both are in
// scientific notation at the value's exponent ("1.962e-03", "0.011e-03"). Without a finite
// positive error the value keeps `digits` significant digits and the error is "n/a" (or "0"
// for a fixed parameter, error 0).
struct Rounded {
  std::string value;
  std::string error;
};
Rounded RoundToError(double value, double std_error, int digits = 4);

// `value` to the decimal place RoundToError gives `std_error` (an interval's ends).
std::string RoundLike(double value, double std_error, int digits = 4);

// Text with inline Markdown (**bold**, `code`) as escaped HTML (<strong>, <code>); anything
// else is escaped as it is, what MarkdownEscape wrote (model/common/text_escape.h: a
// backslash escape, &lt;, &gt;, &amp;) read back first. An unpaired marker stays literal.
std::string MarkdownInline(const std::string& text);

}  // namespace mvemcal
