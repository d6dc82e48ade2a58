// Names from the user in every format the report writes: a CSV field is one field (RFC 4180)
// and never a spreadsheet formula, a number stays a number; Markdown and HTML carry no markup
// and no control character that was not computed.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "common/test_util.h"
#include "fitters/select/calibrate.h"
#include "model/common/csv_field.h"
#include "model/common/text_escape.h"
#include "model/params/parameter_set.h"
#include "report/html.h"
#include "report/report_text.h"
#include "report/run_report.h"
#include "report/validation_tables.h"
#include "sim/simulator.h"

namespace mvemcal {
namespace {

using mvemcal::testing::ParseCsvRfc4180;

const std::string kHyperlink = "=HYPERLINK(\"x\"),a";
const std::string kScript = "<script>alert(1)</script>";
const std::string kImg = "<img src=x onerror=alert(1)>";

// Every row of `csv` with `fields` fields by an RFC 4180 parse.
::testing::AssertionResult FieldsPerRow(const std::string& csv, size_t fields) {
  const std::vector<std::vector<std::string>> rows = ParseCsvRfc4180(csv);
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() != fields) {
      return ::testing::AssertionFailure()
             << "row " << i << " has " << rows[i].size() << " fields, not " << fields << ":\n"
             << csv;
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(CsvField, QuotesNeutralisesFormulasAndEscapesControlCharacters) {
  EXPECT_EQ(CsvField("throttle_sweep.csv"), "throttle_sweep.csv");
  EXPECT_EQ(CsvField(kHyperlink), "\"'=HYPERLINK(\"\"x\"\"),a\"");
  for (const char* formula : {"+1", "-1", "@SUM(A1)", "\tx", "=1"}) {
    EXPECT_EQ(CsvField(formula), "'" + std::string(formula)) << formula;
  }
  EXPECT_EQ(CsvField("\rx"), "\\x0dx");  // a carriage return, as \xNN, begins no formula
  EXPECT_EQ(CsvField("a\x1b[2Jb"), "a\\x1b[2Jb");
  EXPECT_EQ(CsvField("a\nb"), "\"a\nb\"");
}

// logs.csv: a log named =HYPERLINK("x"),a, one with a line break and a comma, one with an
// escape sequence: four fields a row, the formula behind an apostrophe, the ESC as \x1b.
TEST(ReportCsv, LogsCsvKeepsEveryRowToItsFields) {
  const std::string csv = LogsCsv({{kHyperlink, "120", "4", "throttle pressure"},
                                   {"a\nb,c.csv", "5", "0", ""},
                                   {"log\x1b[31m.csv", "7", "1", "ve"}});
  EXPECT_TRUE(FieldsPerRow(csv, 4));
  const std::vector<std::vector<std::string>> rows = ParseCsvRfc4180(csv);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[1][0], "'" + kHyperlink);
  EXPECT_EQ(rows[1][1], "120");
  EXPECT_EQ(rows[2][0], "a\nb,c.csv");
  EXPECT_EQ(rows[3][0], "log\\x1b[31m.csv");
  EXPECT_EQ(csv.find('\x1b'), std::string::npos);
}

// A negative number is a number, not a formula: fit_<slot>.csv, table_6_1.csv and the
// simulate trace write -1.5 as it is, beside a name that is neutralised.
TEST(ReportCsv, NegativeNumbersStayNumbersBesideNeutralisedNames) {
  FitResult fit;
  ParameterEstimate p;
  p.name = "-k";
  p.value = -1.5;
  p.unit = "=1";
  fit.params = {p};
  const std::vector<std::vector<std::string>> f = ParseCsvRfc4180(FitCsv(fit));
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[1][0], "'-k");
  EXPECT_EQ(f[1][1], "-1.5");
  EXPECT_EQ(f[1][5], "'=1");

  Table61Row row;
  row.quantity = "manifold pressure";
  row.unit = "kPa";
  row.scenario = kHyperlink;
  row.phase = "@phase";
  row.simulation = -1.5;
  const std::string table = Table61Csv({row});
  EXPECT_TRUE(FieldsPerRow(table, 15));
  const std::vector<std::vector<std::string>> t = ParseCsvRfc4180(table);
  EXPECT_EQ(t[1][2], "'" + kHyperlink);
  EXPECT_EQ(t[1][3], "'@phase");
  EXPECT_EQ(t[1][5], "-1.5");

  Trace trace;
  trace.name = "+case";
  trace.samples.resize(1);
  trace.samples[0].time = 0.5;
  trace.samples[0].inputs.lambda = 1.0;
  trace.samples[0].signals.brake_torque = -1.5;
  const std::string csv = TraceCsv({trace});
  const std::vector<std::vector<std::string>> r = ParseCsvRfc4180(csv);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[1].size(), r[0].size());
  EXPECT_EQ(r[1][0], "'+case");
  EXPECT_EQ(r[1][24], "-1.5") << r[0][24];
}

// summary.md and index.html of a dataset, engine and log named with markup and an escape
// sequence: no tag of theirs appears raw, the ESC appears as \x1b.
TEST(ReportPages, NamesCarryNoMarkupOrControlCharacters) {
  Dataset d;
  d.name = "campaign " + kScript;
  d.engine.name = "engine " + kImg + " | `x` \x1b[2J";
  ReportPages pages;
  AddHeadAndChoices(d, 5, 1, Calibration{}, ValidationResult{}, {"skipped: " + kImg}, &pages);
  AddDynamicsLogsAndWarnings(Calibration{}, {{"log\x1b[31m" + kScript + ".csv", "7", "1", "ve"}},
                             {"a warning about log\x1b[31m" + kImg + ".csv"}, &pages);
  const std::string html = HtmlPage("mvemcal report: " + d.name, pages.html);
  for (const std::string* text : std::vector<const std::string*>{&pages.md, &html}) {
    EXPECT_EQ(text->find("<script"), std::string::npos) << *text;
    EXPECT_EQ(text->find("<img"), std::string::npos) << *text;
    EXPECT_EQ(text->find('\x1b'), std::string::npos) << *text;
    EXPECT_NE(text->find("log\\x1b"), std::string::npos) << *text;
  }
  EXPECT_NE(html.find("log\\x1b[31m&lt;script&gt;"), std::string::npos) << html;
  EXPECT_NE(pages.md.find("engine &lt;img src=x onerror=alert(1)&gt; \\| \\`x\\` \\x1b\\[2J"),
            std::string::npos)
      << pages.md;
}

// Markdown tables: a scenario's name with a pipe, a backtick and a line break stays in its
// cell (as many unescaped pipes on the row as the header has).
TEST(ReportMarkdown, ANameStaysInItsTableCell) {
  TransientError e;
  e.scenario = "a|b`c\n| forged | row |" + kScript;
  e.quantity = "engine speed";
  e.unit = "rpm";
  const std::string md = TransientMarkdown({e});
  EXPECT_EQ(md.find("<script"), std::string::npos) << md;
  const std::string row = md.substr(md.rfind('\n', md.size() - 2) + 1);
  size_t pipes = 0;
  for (size_t i = 0; i < row.size(); ++i) pipes += row[i] == '|' && (i == 0 || row[i - 1] != '\\');
  EXPECT_EQ(pipes, 6u) << md;
  EXPECT_EQ(std::count(md.begin(), md.end(), '\n'), 3) << md;
  EXPECT_EQ(MarkdownCode("a`b|c"), "``a`b\\|c``");
  EXPECT_EQ(MarkdownInline(MarkdownEscape("a <b> & `c` *d*")), "a &lt;b&gt; &amp; `c` *d*");
}

// parameters.json: a value that is not finite would be written as null (JSON has no inf or
// nan), which the reader refuses; the writer refuses it, naming the slot and parameter.
TEST(ParameterSetJson, RefusesAValueThatIsNotFinite) {
  ParameterSet set;
  SlotParameters load;
  load.slot = "load";
  load.form_id = "load.cubic";
  load.names = {"p6"};
  load.values = {INFINITY};
  set.slots["load"] = load;
  const std::string message =
      mvemcal::testing::ErrorOf<InputError>([&] { ParameterSetToJson(set); });
  EXPECT_NE(message.find("load entry's parameter p6 is inf"), std::string::npos) << message;
}

}  // namespace
}  // namespace mvemcal
