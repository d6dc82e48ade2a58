// NIST StRD nonlinear regression: all 27 problems from both starting points through
// `fit custom` (FitCustom: expression parser, Jet derivatives, Ceres LM). Every parameter and
// the RSS are scored by LRE = -log10(|estimate - certified| / |certified|), capped at 11.
// Required: LRE >= 4 from Start 1 and >= 6 from Start 2 for every problem; the average is
// printed and compared with Ceres' published 9.4.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "model/common/error.h"
#include "fitters/custom/custom_fit.h"

namespace mvemcal {
namespace {

const std::string kDir = std::string(MVEMCAL_TEST_DATA_DIR) + "/fitters/nist";

struct NistProblem {
  std::string name;
  std::vector<std::string> params;
  std::vector<double> start1, start2, certified;
  double certified_rss = 0.0;
  std::vector<std::vector<std::string>> rows;  // y, x... as printed (no double rounding)
};

NistProblem Load(const std::string& name) {
  std::ifstream in(kDir + "/" + name + ".dat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.erase(std::remove(text.begin(), text.end(), '\r'), text.end());
  std::istringstream lines(text);
  NistProblem p;
  p.name = name;
  std::string line;
  std::vector<std::string> all;
  while (std::getline(lines, line)) all.push_back(line);
  size_t data_line = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    std::istringstream s(all[i]);
    std::string first, eq;
    s >> first >> eq;
    if (first.size() >= 2 && first[0] == 'b' && std::isdigit(static_cast<unsigned char>(first[1])) && eq == "=") {
      double a, b, c;
      s >> a >> b >> c;
      p.params.push_back(first);
      p.start1.push_back(a);
      p.start2.push_back(b);
      p.certified.push_back(c);
    }
    if (all[i].rfind("Residual Sum of Squares:", 0) == 0) {
      p.certified_rss = std::stod(all[i].substr(all[i].find(':') + 1));
    }
    if (all[i].rfind("Data:", 0) == 0) data_line = i;
  }
  for (size_t i = data_line + 1; i < all.size(); ++i) {
    std::istringstream s(all[i]);
    std::vector<std::string> row;
    std::string v;
    while (s >> v) row.push_back(v);
    if (!row.empty()) p.rows.push_back(row);
  }
  return p;
}

// The models, transcribed from each file's "Model:" section.
const std::map<std::string, std::string> kModels = {
    {"Bennett5", "y = b1 * (b2+x)**(-1/b3)"},
    {"BoxBOD", "y = b1*(1-exp[-b2*x])"},
    {"Chwirut1", "y = exp[-b1*x]/(b2+b3*x)"},
    {"Chwirut2", "y = exp(-b1*x)/(b2+b3*x)"},
    {"DanWood", "y = b1*x**b2"},
    {"ENSO", "y = b1 + b2*cos( 2*pi*x/12 ) + b3*sin( 2*pi*x/12 ) + b5*cos( 2*pi*x/b4 ) + "
             "b6*sin( 2*pi*x/b4 ) + b8*cos( 2*pi*x/b7 ) + b9*sin( 2*pi*x/b7 )"},
    {"Eckerle4", "y = (b1/b2) * exp[-0.5*((x-b3)/b2)**2]"},
    {"Gauss1", "y = b1*exp( -b2*x ) + b3*exp( -(x-b4)**2 / b5**2 ) + b6*exp( -(x-b7)**2 / b8**2 )"},
    {"Gauss2", "y = b1*exp( -b2*x ) + b3*exp( -(x-b4)**2 / b5**2 ) + b6*exp( -(x-b7)**2 / b8**2 )"},
    {"Gauss3", "y = b1*exp( -b2*x ) + b3*exp( -(x-b4)**2 / b5**2 ) + b6*exp( -(x-b7)**2 / b8**2 )"},
    {"Hahn1", "y = (b1+b2*x+b3*x**2+b4*x**3) / (1+b5*x+b6*x**2+b7*x**3)"},
    {"Kirby2", "y = (b1 + b2*x + b3*x**2) / (1 + b4*x + b5*x**2)"},
    {"Lanczos1", "y = b1*exp(-b2*x) + b3*exp(-b4*x) + b5*exp(-b6*x)"},
    {"Lanczos2", "y = b1*exp(-b2*x) + b3*exp(-b4*x) + b5*exp(-b6*x)"},
    {"Lanczos3", "y = b1*exp(-b2*x) + b3*exp(-b4*x) + b5*exp(-b6*x)"},
    {"MGH09", "y = b1*(x**2+x*b2) / (x**2+x*b3+b4)"},
    {"MGH10", "y = b1 * exp[b2/(x+b3)]"},
    {"MGH17", "y = b1 + b2*exp[-x*b4] + b3*exp[-x*b5]"},
    {"Misra1a", "y = b1*(1-exp[-b2*x])"},
    {"Misra1b", "y = b1 * (1-(1+b2*x/2)**(-2))"},
    {"Misra1c", "y = b1 * (1-(1+2*b2*x)**(-.5))"},
    {"Misra1d", "y = b1*b2*x*((1+b2*x)**(-1))"},
    {"Nelson", "log[y] = b1 - b2*x1 * exp[-b3*x2]"},
    {"Rat42", "y = b1 / (1+exp[b2-b3*x])"},
    {"Rat43", "y = b1 / ((1+exp[b2-b3*x])**(1/b4))"},
    {"Roszman1", "y = b1 - b2*x - arctan[b3/(x-b4)]/pi"},
    {"Thurber", "y = (b1 + b2*x + b3*x**2 + b4*x**3) / (1 + b5*x + b6*x**2 + b7*x**3)"},
};

double Lre(double estimate, double certified) {
  const double rel = std::abs(estimate - certified) / std::abs(certified);
  if (rel == 0.0) return 11.0;
  return std::clamp(-std::log10(rel), 0.0, 11.0);
}

std::string WriteCsv(const NistProblem& p) {
  // Named by the test too: ctest runs the tests that write these files side by side.
  const std::string path = ::testing::TempDir() + "/nist_" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                           p.name + ".csv";
  std::ofstream out(path);
  out << (p.rows[0].size() == 3 ? "y,x1,x2\n" : "y,x\n");
  for (const auto& row : p.rows) {
    for (size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << row[c];
    out << '\n';
  }
  return path;
}

TEST(Nist, EveryProblemFromBothStarts) {
  double total_lre = 0.0;
  int counted = 0;
  std::string table = "\nproblem     start  min LRE  RSS LRE  iterations\n";
  for (const auto& [name, expr] : kModels) {
    const NistProblem p = Load(name);
    ASSERT_FALSE(p.rows.empty()) << name;
    ASSERT_EQ(p.params.size(), p.certified.size()) << name;
    const std::string csv = WriteCsv(p);
    for (int start = 1; start <= 2; ++start) {
      CustomFitRequest request;
      request.data = csv;
      request.expression = expr;
      const std::vector<double>& s = start == 1 ? p.start1 : p.start2;
      for (size_t j = 0; j < p.params.size(); ++j) request.start.push_back({p.params[j], s[j]});
      request.options.max_iterations = 10000;
      const FitResult fit = FitCustom(request);
      double min_lre = 11.0;
      for (size_t j = 0; j < p.params.size(); ++j) {
        const double lre = Lre(fit.params[j].value, p.certified[j]);
        min_lre = std::min(min_lre, lre);
        total_lre += lre;
        ++counted;
      }
      const double rss_lre = Lre(fit.stats.rss, p.certified_rss);
      min_lre = std::min(min_lre, rss_lre);
      table += fmt::format("{:<11} {:>5} {:>8.2f} {:>8.2f}  {}\n", name, start, min_lre, rss_lre,
                           fit.solver_summary.substr(fit.solver_summary.find("Iterations")));
      EXPECT_GE(min_lre, start == 1 ? 4.0 : 6.0) << name << " from start " << start;
    }
  }
  const double average = total_lre / counted;
  std::cout << table << fmt::format("average parameter LRE {:.2f} over {} estimates (Ceres "
                                    "publishes 9.4)\n",
                                    average, counted);
  EXPECT_GT(average, 9.4);  // the goal: above Ceres' published average
}

TEST(Nist, MultistartIsDeterministicAndNeedsBounds) {
  // BoxBOD from a start in the flat valley (b2 large), with the global search over bounds.
  const NistProblem p = Load("BoxBOD");
  CustomFitRequest request;
  request.data = WriteCsv(p);
  request.expression = kModels.at("BoxBOD");
  request.start = {{"b1", 1.0}, {"b2", 5.0}};
  request.bounds = {{"b1", {0.0, 1000.0}}, {"b2", {0.0, 10.0}}};
  request.options.multistart = 10;
  request.options.seed = 7;
  const FitResult a = FitCustom(request);
  const FitResult b = FitCustom(request);
  EXPECT_EQ(a.params[0].value, b.params[0].value);  // same seed, same result, bit for bit
  EXPECT_EQ(a.params[1].value, b.params[1].value);
  EXPECT_GE(Lre(a.params[0].value, p.certified[0]), 6.0);
  EXPECT_GE(Lre(a.params[1].value, p.certified[1]), 6.0);
  EXPECT_NE(a.solver_summary.find("global search"), std::string::npos);
  request.bounds.erase("b2");
  EXPECT_THROW(FitCustom(request), InputError);
}

}  // namespace
}  // namespace mvemcal
