// The report page's structure, without a browser (scripts/screenshot renders it in headless
// Chromium): index.html of the bundled engine, figures drawn, is one self-contained document
// (no external URL, every figure an inline SVG), its tables within the page's column budget,
// its Markdown rendered, its contents and file links resolving, and at most 5 MB.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app/pipeline/pipeline.h"
#include "common/bundled_report.h"
#include "common/test_util.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// The 1200 px body holds 11 columns of 4-significant-digit numbers (about 100 px each).
constexpr size_t kColumnBudget = 11;

TEST(ReportPage, OneSelfContainedDocumentWithinItsBudgets) {
  const fs::path out = fs::path(::testing::TempDir()) / "report_page";
  fs::remove_all(out);
  RunOptions o;
  o.dataset = (fs::path(MVEMCAL_TEST_DATA_DIR) / ".." / "datasets" / "reference-engine").string();
  o.out = out.string();
  RunPipeline(o);
  std::ifstream in(out / "index.html");
  std::stringstream all;
  all << in.rdbuf();
  const std::string page = all.str();
  ASSERT_FALSE(page.empty());
  EXPECT_LE(page.size(), 5u << 20);

  // One document.
  EXPECT_EQ(page.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(Count(page, "<html"), 1u);
  EXPECT_EQ(Count(page, "</html>"), 1u);
  EXPECT_EQ(page.substr(page.size() - 8), "</html>\n");

  // Nothing fetched: the only URLs are the SVG namespaces; no src= or <link.
  for (size_t at = page.find("http"); at != std::string::npos; at = page.find("http", at + 1)) {
    if (page.compare(at, 7, "http://") != 0 && page.compare(at, 8, "https://") != 0) continue;
    EXPECT_EQ(page.compare(at, 18, "http://www.w3.org/"), 0) << page.substr(at, 60);
  }
  EXPECT_EQ(Count(page, " src="), 0u);
  EXPECT_EQ(Count(page, "<link"), 0u);
  EXPECT_EQ(Count(page, "<script"), 0u);

  // Every figure an inline SVG, with a caption that says more than a file name.
  const size_t figures = Count(page, "<figure>");
  EXPECT_GE(figures, 15u);
  EXPECT_EQ(Count(page, "figure not drawn"), 0u);
  for (size_t at = page.find("<figure>"); at != std::string::npos;
       at = page.find("<figure>", at + 1)) {
    const size_t end = page.find("</figure>", at);
    ASSERT_NE(end, std::string::npos);
    const std::string figure = page.substr(at, end - at);
    EXPECT_NE(figure.find("<svg"), std::string::npos);
    const size_t caption = figure.find("<figcaption>");
    ASSERT_NE(caption, std::string::npos);
    // A sentence, not a file name ("fig_6_1_throttle_angle", "throttle: fit").
    const std::string text_of = figure.substr(caption + 12);
    EXPECT_EQ(text_of.find("fig_"), std::string::npos) << text_of;
    EXPECT_GE(std::count(text_of.begin(), text_of.end(), ' '), 6) << text_of;
  }

  // The page outside its figures: tables, Markdown, links.
  std::string text;  // (std::regex recurses per character: not on a page of megabytes)
  for (size_t from = 0;;) {
    const size_t at = page.find("<svg", from);
    text += page.substr(from, at == std::string::npos ? std::string::npos : at - from);
    if (at == std::string::npos) break;
    const size_t end = page.find("</svg>", at);
    ASSERT_NE(end, std::string::npos);
    from = end + 6;
  }
  size_t tables = 0;
  for (size_t at = text.find("<table>"); at != std::string::npos;
       at = text.find("<table>", at + 1)) {
    ++tables;
    const size_t head_end = text.find("</tr>", at);
    EXPECT_LE(Count(text.substr(at, head_end - at), "<th>"), kColumnBudget)
        << text.substr(at, std::min<size_t>(300, head_end - at));
  }
  EXPECT_GE(tables, 10u);
  EXPECT_EQ(Count(text, "**"), 0u);
  EXPECT_EQ(Count(text, "`"), 0u);

  // Contents: every section linked, every link to an id that is there; every file link to a
  // file of the report.
  auto values_of = [&text](const std::string& attribute) {
    std::vector<std::string> values;
    const std::string key = " " + attribute + "=\"";
    for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
      const size_t begin = at + key.size();
      values.push_back(text.substr(begin, text.find('"', begin) - begin));
    }
    return values;
  };
  std::set<std::string> ids;
  for (const std::string& id : values_of("id")) ids.insert(id);
  EXPECT_EQ(Count(text, "<h2 id="), Count(text, "<h2"));
  size_t internal = 0, files = 0;
  for (const std::string& target : values_of("href")) {
    ASSERT_FALSE(target.empty());
    if (target[0] == '#') {
      ++internal;
      EXPECT_TRUE(ids.count(target.substr(1))) << target;
    } else {
      ++files;
      EXPECT_TRUE(fs::exists(out / target)) << target;
    }
  }
  EXPECT_GE(internal, 8u);
  EXPECT_GE(files, 15u);  // every CSV and JSON, parameters.json
  EXPECT_NE(text.find("href=\"parameters.json\""), std::string::npos);

  // The parameter set records every comparison's choice, the pressure slot's (whose f the
  // throttle slot carries) among them.
  std::ifstream params_in(out / "parameters.json");
  const nlohmann::json params = nlohmann::json::parse(params_in);
  const nlohmann::json& choices = params.at("provenance").at("choices");
  for (const char* slot : {"throttle", "pressure", "ve", "thermal", "load"}) {
    ASSERT_TRUE(choices.contains(slot)) << slot;
    EXPECT_FALSE(choices[slot].at("why").get<std::string>().empty()) << slot;
  }
  EXPECT_EQ(choices["pressure"].at("form").get<std::string>().rfind("f.", 0), 0u);

  // Every chosen form's diagnostics: measured against predicted, residuals, a QQ plot, and its
  // per-point table, a row per fitted point, whose leverages sum to the fit's free parameters
  // (the hat matrix's trace; the throttle is not smoothed).
  for (const auto& [slot, choice] : choices.items()) {
    for (const char* what : {"measured against predicted", "residuals against predicted",
                             "the studentized residuals' quantiles"}) {
      EXPECT_NE(page.find(slot + ": " + std::string(what)), std::string::npos) << slot << what;
    }
    EXPECT_TRUE(fs::exists(out / ("points_" + slot + ".csv"))) << slot;
  }
  auto rows_of = [](const fs::path& csv) {
    std::ifstream f(csv);
    std::vector<std::vector<std::string>> rows;
    for (std::string line; std::getline(f, line);) {
      std::vector<std::string> fields;
      std::stringstream fields_in(line);
      for (std::string x; std::getline(fields_in, x, ',');) fields.push_back(x);
      rows.push_back(fields);
    }
    return rows;
  };
  const nlohmann::json& throttle = params.at("slots").at("throttle").at("statistics");
  const double free = throttle.at("k").get<double>();
  double trace = 0.0;
  const auto points = rows_of(out / "points_throttle.csv");
  ASSERT_EQ(points.size(), 1 + throttle.at("n").get<size_t>());
  for (size_t r = 1; r < points.size(); ++r) {
    const double h = std::stod(points[r].at(3));
    EXPECT_GE(h, 0.0);
    EXPECT_LE(h, 1.0);
    trace += h;
  }
  EXPECT_NEAR(trace, free, 1e-3);

  // The manifold fit's figure: measured Pm over the throttle steps against the fitted model.
  EXPECT_NE(page.find("The manifold fit: the measured manifold pressure over the throttle"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(out / "figures" / "dynamics_manifold_1.svg"));
  // ... and the crankshaft fit's: measured speed over the load steps.
  EXPECT_NE(page.find("The crankshaft fit: the measured speed over the load steps"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(out / "figures" / "dynamics_rotational_1.svg"));

  // Bands on every fitted curve the set has, the standard deviation over (speed, Pm) of eta_v
  // and eta_i, and every diagnosed slot's residuals against each input.
  for (const char* f : {"band_throttle_g", "band_throttle_f", "band_ve", "band_thermal",
                        "band_losses", "band_load", "pev_ve", "pev_thermal",
                        "diag_throttle_inputs", "diag_ve_inputs", "diag_thermal_inputs"}) {
    EXPECT_TRUE(fs::exists(out / "figures" / (std::string(f) + ".svg"))) << f;
  }
  EXPECT_NE(page.find("Fitted curves, with 95 % bands"), std::string::npos);
  EXPECT_NE(page.find("no prediction band: eta_i is not measured"), std::string::npos);

  // --no-figures: fewer files, no figure on the page, and no staging path in its notes.
  const fs::path& bare = testing::BundledReportWithoutFigures();
  auto count = [](const fs::path& dir) {
    size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file() ? 1 : 0;
    return n;
  };
  EXPECT_LT(count(bare), count(out));
  std::ifstream bare_in(bare / "index.html");
  std::stringstream bare_page;
  bare_page << bare_in.rdbuf();
  EXPECT_EQ(Count(bare_page.str(), "<svg"), 0u);
  EXPECT_EQ(Count(bare_page.str(), ".partial"), 0u);
  EXPECT_NE(bare_page.str().find("figure not drawn"), std::string::npos);
}

// Every CSV of the bundled report, parsed by RFC 4180 apart from the writers: each row as
// wide as its header; no number neutralised as a formula (a negative one stays -1.5, and the
// points tables have some).
TEST(ReportPage, EveryCsvKeepsItsRowsToTheHeaderAndItsNumbersNumeric) {
  const fs::path& report = testing::BundledReportWithoutFigures();
  size_t negative = 0, files = 0;
  for (const auto& e : fs::recursive_directory_iterator(report)) {
    if (e.path().extension() != ".csv") continue;
    SCOPED_TRACE(e.path().filename().string());
    ++files;
    const auto rows = testing::ParseCsvRfc4180(testing::ReadFile(e.path().string()));
    ASSERT_FALSE(rows.empty());
    for (const std::vector<std::string>& row : rows) {
      ASSERT_EQ(row.size(), rows.front().size());
      for (const std::string& cell : row) {
        EXPECT_FALSE(cell.size() > 2 && cell[0] == '\'' && cell[1] == '-' &&
                     std::isdigit(static_cast<unsigned char>(cell[2])))
            << cell;
        const bool points = e.path().filename().string().rfind("points_", 0) == 0;
        negative += points && cell.size() > 1 && cell[0] == '-' &&
                    std::isdigit(static_cast<unsigned char>(cell[1]));
      }
    }
  }
  EXPECT_GT(files, 10u);
  EXPECT_GT(negative, 0u);
}

}  // namespace
}  // namespace mvemcal
