// The ranking's PRESS RMSE against its definition (Allen 1974): the RMSE of the n fits that
// each leave one point out, at that point. Synthetic quadratic data, std::mt19937 seed 61,
// 15 points, 2 % noise: the fit is linear in its parameters, so the leverage formula is exact.

#include "report/compare_report.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "fitters/custom/custom_fit.h"

namespace mvemcal {
namespace {

std::string WriteCsv(const std::vector<double>& x, const std::vector<double>& y, size_t skip,
                     const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name + ".csv";
  std::ofstream out(path);
  out << "y,x\n";
  for (size_t i = 0; i < x.size(); ++i) {
    if (i != skip) out << fmt::format("{:.17g},{:.17g}\n", y[i], x[i]);
  }
  return path;
}

TEST(PressRmse, EqualsTheLeaveOneOutRefits) {
  std::mt19937 rng(61);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<double> x, y;
  for (int i = 0; i < 15; ++i) {
    x.push_back(0.5 * i);
    y.push_back(1.0 + 0.4 * x.back() - 0.05 * x.back() * x.back() + noise(rng));
  }
  CustomFitRequest request;
  request.expression = "y = b1 + b2*x + b3*x^2";
  request.start = {{"b1", 1.0}, {"b2", 0.1}, {"b3", 0.0}};
  request.data = WriteCsv(x, y, x.size(), "press_all");
  const double press = PressRmse(FitCustom(request));
  double sum = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    request.data = WriteCsv(x, y, i, "press_loo");
    const FitResult loo = FitCustom(request);
    const double predicted =
        loo.params[0].value + loo.params[1].value * x[i] + loo.params[2].value * x[i] * x[i];
    sum += std::pow(y[i] - predicted, 2);
  }
  const double direct = std::sqrt(sum / static_cast<double>(x.size()));
  EXPECT_NEAR(press, direct, 1e-6 * direct);
  FitResult no_diagnostics;
  EXPECT_TRUE(std::isnan(PressRmse(no_diagnostics)));
}

}  // namespace
}  // namespace mvemcal
