// `mvemcal compare`: the files of the contract (compare.csv in rank order naming form ids as
// `mvemcal forms` prints them, compare.md, SVG and PNG figures), every candidate listed, and
// bad usage exiting 2 without writing the directory.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/test_util.h"

namespace mvemcal {
namespace {

using mvemcal::testing::FileExists;
using mvemcal::testing::ReadFile;
using mvemcal::testing::RunMvemcal;

const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(CompareCli, VeWritesRankedCsvMarkdownAndFigures) {
  const std::string dir = ::testing::TempDir() + "/compare_cli_ve";
  std::filesystem::remove_all(dir);
  const auto r = RunMvemcal("compare ve --engine " + kDataset + "/engine.json --data " + kDataset +
                                "/speed_load_map.csv --out " + dir,
                            "compare_ve");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> csv = Lines(ReadFile(dir + "/compare.csv"));
  ASSERT_EQ(csv.size(), 1u + 4u);  // header + ve.taylor, hendricks_linear, hendricks_inverse, map
  EXPECT_EQ(csv[0].rfind("rank,candidate,status,k,cv_rmse", 0), 0u);
  EXPECT_EQ(csv[1].rfind("1,", 0), 0u);
  for (const char* id : {"ve.taylor", "ve.hendricks_linear", "ve.hendricks_inverse", "ve.map"}) {
    EXPECT_NE(ReadFile(dir + "/compare.csv").find(std::string(",") + id + ","), std::string::npos)
        << id;
    EXPECT_NE(r.out.find(id), std::string::npos) << id;
  }
  // Rank order: cv_rmse (column 5) non-decreasing.
  double last = 0.0;
  for (size_t i = 1; i < csv.size(); ++i) {
    std::vector<std::string> f;
    std::istringstream in(csv[i]);
    for (std::string x; std::getline(in, x, ',');) f.push_back(x);
    const double cv = std::stod(f[4]);
    EXPECT_GE(cv, last);
    last = cv;
  }
  EXPECT_NE(ReadFile(dir + "/compare.md").find("ranks first by cv_rmse"), std::string::npos);
  // compare.json: every ranked candidate's scores and its whole fit, parameters with standard
  // errors and their correlations, in the CSV's order.
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/compare.json"));
  ASSERT_EQ(j.at("ranked").size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    const nlohmann::json& c = j["ranked"][i];
    EXPECT_EQ(csv[i + 1].find("," + c.at("id").get<std::string>() + ","), csv[i + 1].find(',', 0))
        << c["id"];
    const nlohmann::json& params = c.at("fit").at("parameters");
    ASSERT_EQ(params.size(), c.at("fit").at("correlation").size()) << c["id"];
    EXPECT_TRUE(params[0].contains("std_error"));
    // Adjusted R^2 never above R^2 (equal for one free parameter).
    EXPECT_LE(c.at("adj_r2").get<double>(), c.at("r2").get<double>() + 1e-12) << c["id"];
  }
  EXPECT_GT(j["ranked"][0].at("r2").get<double>(), 0.99);  // the map, R^2 0.999
  for (const char* fig : {"fit", "residuals"}) {
    EXPECT_TRUE(FileExists(dir + "/" + fig + ".svg")) << fig;
    EXPECT_TRUE(FileExists(dir + "/" + fig + ".png")) << fig;
  }
}

TEST(CompareCli, ThrottleFiguresIncludeGAndFForms) {
  const std::string dir = ::testing::TempDir() + "/compare_cli_thr";
  std::filesystem::remove_all(dir);
  const auto r = RunMvemcal("compare throttle --engine " + kDataset + "/engine.json --data " +
                                kDataset + "/throttle_sweep.csv --forms g.poly2,g.cos3 --expr " +
                                "\"g = a0 + a1*cos(phi)\" --cv 4 --seed 3 --out " + dir,
                            "compare_thr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = ReadFile(dir + "/compare.csv");
  EXPECT_NE(csv.find("g.poly2*f.isentropic"), std::string::npos);
  EXPECT_NE(csv.find("expr{g = a0 + a1*cos(phi)}*f.crossley_cook"), std::string::npos);
  EXPECT_EQ(csv.find("g.hendricks*"), std::string::npos);  // filtered out
  EXPECT_NE(r.out.find("4-fold CV, seed 3"), std::string::npos) << r.out;
  EXPECT_TRUE(FileExists(dir + "/g_forms.svg"));
  EXPECT_TRUE(FileExists(dir + "/f_forms.png"));

  // One candidate, one colour: each plotted series' label and the first colour it is drawn
  // in, read from gnuplot's SVG, agree between the fit and residual figures; the candidates'
  // colours differ; measured points are black.
  auto colours = [](const std::string& svg) {
    std::map<std::string, std::string> out;
    const std::string group = "<g id=\"gnuplot_plot_";
    for (size_t at = svg.find(group); at != std::string::npos; at = svg.find(group, at + 1)) {
      const size_t next = svg.find(group, at + 1);
      const std::string body = svg.substr(at, next == std::string::npos ? next : next - at);
      const size_t text = body.find("<text>");
      const size_t colour = body.find("color='rgb(");
      if (text == std::string::npos || colour == std::string::npos) continue;
      const std::string label = body.substr(text + 6, body.find("</text>", text) - text - 6);
      out[label] = body.substr(colour + 7, body.find(')', colour) - colour - 6);
    }
    return out;
  };
  const auto fit = colours(ReadFile(dir + "/fit.svg"));
  const auto residuals = colours(ReadFile(dir + "/residuals.svg"));
  ASSERT_GE(fit.size(), 4u);
  EXPECT_EQ(fit.at("measured"), "rgb(  0,   0,   0)");
  std::set<std::string> distinct;
  size_t shared = 0;
  for (const auto& [label, colour] : residuals) {
    ASSERT_TRUE(fit.count(label)) << label;
    EXPECT_EQ(fit.at(label), colour) << label;
    distinct.insert(colour);
    ++shared;
  }
  EXPECT_GE(shared, 3u);
  EXPECT_EQ(distinct.size(), shared);
}

TEST(CompareCli, BadUsageExitsTwoAndWritesNothing) {
  const std::string dir = ::testing::TempDir() + "/compare_cli_bad";
  std::filesystem::remove_all(dir);
  const std::string data = " --engine " + kDataset + "/engine.json --data " + kDataset +
                           "/speed_load_map.csv --out " + dir;
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"compare turbo" + data, "unknown slot 'turbo'"},
      {"compare ve --cv 1" + data, "--cv: '1': expected a finite number in [2, 1000]"},
      {"compare ve --rank-by beauty" + data, "unknown column 'beauty'"},
      {"compare ve --forms ve.nope" + data, "no ve form matches"},
      // One unknown id beside a known one is named, not dropped.
      {"compare ve --forms ve.mapp,ve.hendricks_linear" + data, "ve.mapp names no ve candidate"},
      {"compare ve --cv 1000" + data, "--cv 1000: more folds than the 78 points"},
      {"compare ve --expr \"g = a*phi\"" + data, "a ve form is written \"eta_v = ...\""},
      {"compare ve --expr \"eta_v = a*n\" --start b=1" + data, "--start: b is not a parameter"},
      {"compare friction" + data, "no motoring (fuel cut) log"},
  };
  for (const Case& c : cases) {
    const auto r = RunMvemcal(c.args, "compare_bad");
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(FileExists(dir)) << c.args;
  }
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// A user candidate in an engine slot: ranked with the registered forms; the expression
// written as ve.hendricks_linear scores what that form scores (same RSS-based AICc).
TEST(CompareCli, VeTakesAUserExpressionBesideTheRegisteredForms) {
  const std::string dir = ::testing::TempDir() + "/compare_ve_expr";
  std::filesystem::remove_all(dir);
  const auto r = mvemcal::testing::RunMvemcal(
      "compare ve --engine " + kDataset + "/engine.json --data " + kDataset +
          "/speed_load_map.csv --forms ve.hendricks_linear --expr "
          "\"eta_v = a + b*pm_bar + n_krpm*(c + d*n_krpm)\" --start a=0.8 --out " +
          dir,
      "compare_ve_expr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = mvemcal::testing::ReadFile(dir + "/compare.csv");
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 2u) << csv;
  // Columns: find aicc.
  std::vector<std::string> names;
  {
    std::istringstream h(header);
    std::string c;
    while (std::getline(h, c, ',')) names.push_back(c);
  }
  size_t aicc = names.size();
  for (size_t i = 0; i < names.size(); ++i) aicc = names[i] == "aicc" ? i : aicc;
  ASSERT_LT(aicc, names.size()) << header;
  std::vector<double> values;
  bool saw_user = false;
  for (const std::string& row : rows) {
    saw_user = saw_user || row.find("expr{eta_v") != std::string::npos;
    // The expression has commas in none of its text here, so a plain split works.
    std::vector<std::string> cells;
    std::istringstream l(row);
    std::string c;
    while (std::getline(l, c, ',')) cells.push_back(c);
    ASSERT_GT(cells.size(), aicc) << row;  // (getline drops an empty last field)
    values.push_back(std::stod(cells[aicc]));
  }
  EXPECT_TRUE(saw_user) << csv;
  EXPECT_NEAR(values[0], values[1], 1e-6 * std::abs(values[1])) << csv;
}

}  // namespace
}  // namespace mvemcal
