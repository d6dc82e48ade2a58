// `mvemcal compare`: the files of the contract (compare.csv in rank order naming form ids as
// `mvemcal forms` prints them, compare.md, SVG and PNG figures), every candidate listed, and
// bad usage exiting 2 without writing the directory.

#include <gtest/gtest.h>

#include <filesystem>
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
  EXPECT_NE(csv.find("expr:g = a0 + a1*cos(phi)*f.crossley_cook"), std::string::npos);
  EXPECT_EQ(csv.find("g.hendricks*"), std::string::npos);  // filtered out
  EXPECT_NE(r.out.find("4-fold CV, seed 3"), std::string::npos) << r.out;
  EXPECT_TRUE(FileExists(dir + "/g_forms.svg"));
  EXPECT_TRUE(FileExists(dir + "/f_forms.png"));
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
      {"compare ve --cv 1" + data, "at least 2 folds"},
      {"compare ve --rank-by beauty" + data, "unknown column 'beauty'"},
      {"compare ve --forms ve.nope" + data, "no ve form matches"},
      {"compare ve --expr \"g = a*phi\"" + data, "throttle and pressure slots"},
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
