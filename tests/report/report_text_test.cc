// The report's rounding of a value to its standard error (two significant digits of the
// error, as the GUM, JCGM 100:2008 7.2.6, and the Particle Data Group show uncertainties),
// and its inline Markdown. Expected strings written by hand.

#include "report/report_text.h"
#include "report/html.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace mvemcal {
namespace {

void ExpectRounded(double value, double error, const char* v, const char* e) {
  const Rounded r = RoundToError(value, error);
  EXPECT_EQ(r.value, v) << value << " +/- " << error;
  EXPECT_EQ(r.error, e) << value << " +/- " << error;
}

TEST(RoundToError, TwoSignificantDigitsOfTheError) {
  ExpectRounded(0.084809114, 0.04218, "0.085", "0.042");  // the bundled M_thr at 0.98
  ExpectRounded(18.16391, 10.8, "18", "11");
  ExpectRounded(1234.5, 123.0, "1230", "120");
  ExpectRounded(-33.302234, 18.63, "-33", "19");
  ExpectRounded(0.68230024, 0.008308, "0.6823", "0.0083");
  ExpectRounded(101325.0, 12.0, "101325", "12");
  // An error that rounds up a place: 0.0996 -> 0.10.
  ExpectRounded(1.23456, 0.0996, "1.23", "0.10");
  // A value below its error keeps the error's place, without a "-0".
  ExpectRounded(-0.0004, 0.03, "0.000", "0.030");
}

TEST(RoundToError, ScientificBeyondSixDecimals) {
  // The manifold volume: 1.96e-3 m^3 +/- 1.08e-5.
  ExpectRounded(0.00196, 1.08e-5, "0.001960", "0.000011");
  ExpectRounded(1.962e-9, 1.1e-11, "1.962e-09", "0.011e-09");
  ExpectRounded(6.02214e23, 3.1e19, "6.02214e+23", "0.00031e+23");
  // A decade carry in scientific notation: 9.96e-8 -> 1.0e-7; a value 0 at the error's place.
  ExpectRounded(1.0e-6, 9.96e-8, "1.00e-06", "0.10e-06");
  ExpectRounded(0.0, 2.2e-9, "0.0e-09", "2.2e-09");
}

TEST(RoundToError, WithoutAFiniteError) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ExpectRounded(0.123456789, nan, "0.1235", "n/a");
  ExpectRounded(1.0, 0.0, "1", "0");  // fixed by a normalisation
  EXPECT_EQ(RoundLike(0.00151322, 0.04218), "0.002");
  EXPECT_EQ(RoundLike(0.168105, 0.04218), "0.168");
}

TEST(MarkdownInline, BoldAndCodeAsHtmlEverythingElseEscaped) {
  EXPECT_EQ(MarkdownInline("**g.poly3*f.hendricks** ranks first"),
            "<strong>g.poly3*f.hendricks</strong> ranks first");
  EXPECT_EQ(MarkdownInline("use `--form a<b`"), "use <code>--form a&lt;b</code>");
  EXPECT_EQ(MarkdownInline("M_thr * g & f < 1"), "M_thr * g &amp; f &lt; 1");
  EXPECT_EQ(MarkdownInline("an unpaired ** stays, as does `this"),
            "an unpaired ** stays, as does `this");
  EXPECT_EQ(MarkdownInline("**<b>**"), "<strong>&lt;b&gt;</strong>");
  // A user expression's power inside a code span inside bold (the verdict's id).
  EXPECT_EQ(MarkdownInline("**`expr{g = a*phi**2}`** ranks first"),
            "<strong><code>expr{g = a*phi**2}</code></strong> ranks first");
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// A CSV's quoted fields may hold commas, doubled quotes and line breaks (a scenario named
// "a,\nb" in table 6.1): each record stays one row of the HTML table, escaped, and the
// columns after it stay in place. The expected HTML is written by hand.
TEST(Html, CsvRecordsWithLineBreaksStayOneRow) {
  const std::string csv =
      "scenario,quantity,error_pct\r\n\"step,\r\n<b>\"\"x\"\"</b>\",Pm,1.5\r\nplain,n,2\n";
  const std::string table = CsvToHtmlTable(csv);
  EXPECT_NE(table.find("<td>step,\n&lt;b&gt;&quot;x&quot;&lt;/b&gt;</td><td>Pm</td><td>1.5</td>"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("<td>plain</td><td>n</td><td>2</td>"), std::string::npos) << table;
  EXPECT_EQ(table.find("\r"), std::string::npos);
  const std::string key = CsvColumnsToHtmlTable(csv, {"error_pct", "scenario"});
  EXPECT_NE(key.find("1.5</td><td>step,\n&lt;b&gt;"), std::string::npos) << key;
}

}  // namespace
}  // namespace mvemcal
