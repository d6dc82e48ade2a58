// The committed report of the bundled engine (reports/reference-engine/, the README's main
// command's run, written there by `mvemcal run --out reports/reference-engine`) against what
// the code produces now: every table (CSV) must have the same rows, columns and text, and
// numbers equal to 1e-6 relative. When the code changes a result on purpose, regenerate the
// report with that command and commit it.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/pipeline/pipeline.h"
#include "common/bundled_report.h"
#include "common/test_util.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

const fs::path kRoot = fs::path(MVEMCAL_TEST_DATA_DIR) / "..";

// The committed version of a file: `git show HEAD:path` when the tree is a git checkout (the
// main command may have regenerated the working copy, as the README's setup does), else
// the working copy.
std::string Committed(const fs::path& rel) {
  const std::string command =
      "git -C '" + kRoot.string() + "' show 'HEAD:" + rel.string() + "' 2>/dev/null";
  std::string text;
  if (FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[4096];
    size_t n;
    while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, n);
    if (pclose(pipe) == 0 && !text.empty()) return text;
  }
  std::ifstream in(kRoot / rel);
  std::stringstream all;
  all << in.rdbuf();
  return all.str();
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream all;
  all << in.rdbuf();
  return all.str();
}

std::vector<std::vector<std::string>> ParseCsv(const std::string& text) {
  return mvemcal::testing::ParseCsvRfc4180(text);
}

bool Number(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != nullptr && *end == '\0';
}

TEST(ReportDrift, CommittedTablesMatchTheCode) {
  const fs::path committed = kRoot / "reports" / "reference-engine";
  ASSERT_TRUE(fs::exists(committed / "table_6_1.csv"))
      << "no committed report: run `mvemcal run --out reports/reference-engine` and commit it";
  const fs::path& fresh = testing::BundledReportWithoutFigures();
  size_t tables = 0;
  for (const auto& entry : fs::recursive_directory_iterator(committed)) {
    if (entry.path().extension() != ".csv") continue;
    ++tables;
    const fs::path rel = fs::relative(entry.path(), committed);
    ASSERT_TRUE(fs::exists(fresh / rel)) << rel << " is no longer produced";
    const auto a = ParseCsv(Committed(fs::path("reports") / "reference-engine" / rel));
    const auto b = ParseCsv(ReadText(fresh / rel));
    ASSERT_EQ(a.size(), b.size()) << rel << ": row count drifted";
    for (size_t r = 0; r < a.size(); ++r) {
      ASSERT_EQ(a[r].size(), b[r].size()) << rel << " line " << r + 1 << ": columns drifted";
      for (size_t c = 0; c < a[r].size(); ++c) {
        double x = 0.0, y = 0.0;
        if (Number(a[r][c], &x) && Number(b[r][c], &y)) {
          EXPECT_LE(std::abs(x - y), 1e-6 * std::max(std::abs(x), std::abs(y)) + 1e-12)
              << rel << " line " << r + 1 << " column " << c + 1 << ": committed " << a[r][c]
              << ", now " << b[r][c];
        } else {
          EXPECT_EQ(a[r][c], b[r][c]) << rel << " line " << r + 1 << " column " << c + 1;
        }
      }
    }
  }
  EXPECT_GE(tables, 10u);
}

}  // namespace
}  // namespace mvemcal
