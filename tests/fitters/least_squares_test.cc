// The least-squares core against independent truth: a straight line against the closed-form
// OLS estimates and their textbook standard errors; rank deficiency detected and named;
// fixed parameters, bounds, and a robust loss against gross outliers.

#include "fitters/core/least_squares.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "common/test_util.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Near;

// y = f(p, x) for a generic two-form model.
class LambdaModel : public RowModel {
 public:
  enum Kind { kLine, kProduct, kExponential };
  LambdaModel(Kind kind, std::vector<double> x, std::vector<double> y)
      : kind_(kind), x_(std::move(x)), y_(std::move(y)) {}
  size_t rows() const override { return x_.size(); }
  size_t num_params() const override { return kind_ == kProduct ? 3 : 2; }
  double observed(size_t i) const override { return y_[i]; }
  void Predict(const double* p, size_t b, size_t e, double* out) const override {
    Run(p, b, e, out);
  }
  void Predict(const Jet8* p, size_t b, size_t e, Jet8* out) const override { Run(p, b, e, out); }

 private:
  template <typename T>
  void Run(const T* p, size_t b, size_t e, T* out) const {
    using std::exp;
    for (size_t i = b; i < e; ++i) {
      switch (kind_) {
        case kLine:
          out[i - b] = p[0] + p[1] * x_[i];
          break;
        case kProduct:
          out[i - b] = p[0] * p[1] * x_[i] + p[2];
          break;
        case kExponential:
          out[i - b] = p[0] * exp(-p[1] * x_[i]);
          break;
      }
    }
  }
  Kind kind_;
  std::vector<double> x_, y_;
};

std::vector<ParameterSpec> Specs(std::vector<double> start) {
  std::vector<ParameterSpec> s;
  for (size_t j = 0; j < start.size(); ++j) {
    ParameterSpec p;
    p.name = "p" + std::to_string(j);
    p.start = start[j];
    s.push_back(p);
  }
  return s;
}

TEST(LeastSquares, StraightLineMatchesClosedFormOls) {
  // Data from y = 2 + 0.5 x + N(0, 0.3), std::mt19937 seed 11.
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<double> x, y;
  for (int i = 0; i < 40; ++i) {
    x.push_back(i * 0.25);
    y.push_back(2.0 + 0.5 * x.back() + noise(rng));
  }
  // Closed form: b = Sxy/Sxx, a = ybar - b xbar; s^2 = RSS/(n-2);
  // se(b) = s/sqrt(Sxx), se(a) = s sqrt(1/n + xbar^2/Sxx).
  const double n = static_cast<double>(x.size());
  double xbar = 0, ybar = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    xbar += x[i] / n;
    ybar += y[i] / n;
  }
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - xbar) * (x[i] - xbar);
    sxy += (x[i] - xbar) * (y[i] - ybar);
  }
  const double b = sxy / sxx, a = ybar - b * xbar;
  double rss = 0;
  for (size_t i = 0; i < x.size(); ++i) rss += std::pow(y[i] - a - b * x[i], 2);
  const double s = std::sqrt(rss / (n - 2));
  const FitResult fit = FitLeastSquares(LambdaModel(LambdaModel::kLine, x, y), Specs({0, 0}), {});
  ASSERT_TRUE(fit.converged()) << fit.solver_summary;
  EXPECT_TRUE(Near(fit.params[0].value, a, 1e-10));
  EXPECT_TRUE(Near(fit.params[1].value, b, 1e-10));
  EXPECT_TRUE(Near(fit.params[1].std_error, s / std::sqrt(sxx), 1e-8));
  EXPECT_TRUE(Near(fit.params[0].std_error, s * std::sqrt(1 / n + xbar * xbar / sxx), 1e-8));
  EXPECT_TRUE(Near(fit.stats.rss, rss, 1e-10));
  // t(0.975, 38) = 2.024394164 (tables).
  EXPECT_TRUE(Near(fit.params[1].ci_high - fit.params[1].value,
                   2.024394164 * fit.params[1].std_error, 1e-8));
  EXPECT_EQ(fit.rank, 2);
  EXPECT_TRUE(fit.warnings.empty());
  // AICc and BIC from their definitions.
  EXPECT_TRUE(Near(fit.stats.bic, n * std::log(rss / n) + 2 * std::log(n), 1e-10));
  EXPECT_TRUE(Near(fit.stats.aicc, n * std::log(rss / n) + 4 + 12 / (n - 3), 1e-10));
  // The one-line summary: the closed form's RMSE sqrt(RSS / n), n and k, and a solve that
  // converged (no rank to name).
  const std::string brief = fit.BriefReport();
  EXPECT_NE(brief.find(fmt::format("n = 40, k = 2, RMSE = {:.6g}, ", std::sqrt(rss / n))),
            std::string::npos)
      << brief;
  EXPECT_NE(brief.find("converged in "), std::string::npos) << brief;
  EXPECT_EQ(brief.find("rank"), std::string::npos) << brief;
}

TEST(LeastSquares, ProfileIntervalsEqualWaldIntervalsForALinearModel) {
  // For a model linear in its parameters the profile RSS is exactly quadratic, and with the
  // F(1, n-k) threshold (= t^2) the profile interval is the t interval.
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<double> x, y;
  for (int i = 0; i < 25; ++i) {
    x.push_back(i * 0.4);
    y.push_back(1.0 - 0.3 * x.back() + noise(rng));
  }
  LeastSquaresOptions o;
  o.profile = true;
  const FitResult fit = FitLeastSquares(LambdaModel(LambdaModel::kLine, x, y), Specs({0, 0}), o);
  for (const ParameterEstimate& p : fit.params) {
    EXPECT_TRUE(Near(p.profile_low, p.ci_low, 1e-6, 1e-9)) << p.name;
    EXPECT_TRUE(Near(p.profile_high, p.ci_high, 1e-6, 1e-9)) << p.name;
  }
  // A nonlinear model: the profile interval is asymmetric about the estimate and contains it.
  std::vector<double> xe, ye;
  for (int i = 0; i < 20; ++i) {
    xe.push_back(i * 0.2);
    ye.push_back(5.0 * std::exp(-1.3 * xe.back()) + noise(rng));
  }
  const FitResult e =
      FitLeastSquares(LambdaModel(LambdaModel::kExponential, xe, ye), Specs({4.0, 1.0}), o);
  const ParameterEstimate& k = e.params[1];
  EXPECT_LT(k.profile_low, k.value);
  EXPECT_GT(k.profile_high, k.value);
  EXPECT_GT(std::abs((k.profile_high - k.value) - (k.value - k.profile_low)), 1e-4);
}

TEST(LeastSquares, RankDeficiencyIsDetectedAndNamed) {
  // y = p0 * p1 * x + p2: only the product p0 p1 is determined.
  std::vector<double> x, y;
  for (int i = 0; i < 20; ++i) {
    x.push_back(i);
    y.push_back(3.0 * i + 1.0 + 0.01 * ((i * 7) % 5 - 2));
  }
  const FitResult fit =
      FitLeastSquares(LambdaModel(LambdaModel::kProduct, x, y), Specs({1, 1, 0}), {});
  EXPECT_EQ(fit.rank, 2);
  ASSERT_FALSE(fit.warnings.empty());
  bool named = false;
  for (const std::string& w : fit.warnings) {
    named |= w.find("rank deficient") != std::string::npos && w.find("p0") != std::string::npos &&
             w.find("p1") != std::string::npos;
  }
  EXPECT_TRUE(named);
  EXPECT_TRUE(std::isnan(fit.params[0].std_error));  // no arbitrary numbers
  EXPECT_TRUE(Near(fit.params[0].value * fit.params[1].value, 3.0, 1e-3));
  EXPECT_NE(fit.BriefReport().find("rank 2 of 3 free parameters"), std::string::npos)
      << fit.BriefReport();
}

// What the data cannot carry is an outcome the caller reads (Ceres' termination and message),
// not an exception: as many points as free parameters, a model not finite at its start.
TEST(LeastSquares, DataThatCannotCarryTheFitGiveANotFittedResult) {
  const FitResult two = FitLeastSquares(LambdaModel(LambdaModel::kLine, {1, 2}, {1, 2}),
                                        Specs({0, 0}), {});
  EXPECT_EQ(two.termination, FitTermination::kNotFitted);
  EXPECT_FALSE(two.converged());
  EXPECT_TRUE(two.params.empty());
  EXPECT_EQ(two.message.rfind("2 observations for 2 free parameters", 0), 0u) << two.message;
  std::vector<ParameterSpec> one_free = Specs({0, 1});
  one_free[1].fixed = true;
  EXPECT_TRUE(FitLeastSquares(LambdaModel(LambdaModel::kLine, {1, 2}, {1, 2}), one_free, {})
                  .converged());
  const std::vector<double> x = {0, 1, 2, 3}, y = {1, 0.5, 0.25, 0.125};
  const FitResult nan_start =
      FitLeastSquares(LambdaModel(LambdaModel::kExponential, x, y), Specs({NAN, 1}), {});
  EXPECT_FALSE(nan_start.fitted());
  EXPECT_NE(nan_start.message.find("not finite at its start values on observation 1 of 4"),
            std::string::npos)
      << nan_start.message;
  EXPECT_EQ(FitLeastSquares(LambdaModel(LambdaModel::kExponential, x, y), Specs({1, 0.5}), {})
                .termination,
            FitTermination::kConverged);
}

TEST(LeastSquares, FixedParametersAndBounds) {
  std::vector<double> x, y;
  for (int i = 0; i < 30; ++i) {
    x.push_back(i * 0.1);
    y.push_back(5.0 * std::exp(-1.3 * x.back()));
  }
  auto specs = Specs({4.0, 1.0});
  specs[1].fixed = true;
  specs[1].start = 1.3;
  const FitResult fixed = FitLeastSquares(LambdaModel(LambdaModel::kExponential, x, y), specs, {});
  EXPECT_TRUE(Near(fixed.params[0].value, 5.0, 1e-10));
  EXPECT_EQ(fixed.params[1].value, 1.3);
  EXPECT_TRUE(fixed.params[1].fixed);
  EXPECT_EQ(fixed.stats.k, 1u);
  auto bounded = Specs({4.0, 1.0});
  bounded[0].upper = 4.5;
  const FitResult b = FitLeastSquares(LambdaModel(LambdaModel::kExponential, x, y), bounded, {});
  EXPECT_TRUE(Near(b.params[0].value, 4.5, 1e-9));
  EXPECT_TRUE(b.params[0].at_bound);
}

TEST(LeastSquares, AFitWorseThanAConstantSaysSo) {
  // A line through the origin fitted to y = 5 + 0.3 x +/- 0.1 on x in [-1, 1]: the slope's best value
  // is Sxy/Sxx, and R^2 = 1 - RSS/TSS falls far below 0 (the mean would leave TSS).
  std::vector<double> x, y;
  for (int i = -10; i <= 10; ++i) {
    x.push_back(0.1 * i);
    y.push_back(5.0 + 0.3 * x.back() + (i % 2 == 0 ? 0.1 : -0.1));
  }
  double sxy = 0, sxx = 0, ybar = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    sxy += x[i] * y[i];
    sxx += x[i] * x[i];
    ybar += y[i] / static_cast<double>(x.size());
  }
  double rss = 0, tss = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    rss += std::pow(y[i] - sxy / sxx * x[i], 2);
    tss += std::pow(y[i] - ybar, 2);
  }
  auto through_origin = Specs({0.0, 1.0});
  through_origin[0].fixed = true;
  const FitResult bad =
      FitLeastSquares(LambdaModel(LambdaModel::kLine, x, y), through_origin, {});
  EXPECT_TRUE(Near(bad.stats.r2, 1.0 - rss / tss, 1e-9));
  ASSERT_LT(bad.stats.r2, -100.0);
  ASSERT_EQ(std::count_if(bad.warnings.begin(), bad.warnings.end(),
                          [](const std::string& w) { return w.rfind("R^2 = ", 0) == 0; }),
            1);
  // With its intercept free the same data give R^2 > 0 and no such warning.
  const FitResult good = FitLeastSquares(LambdaModel(LambdaModel::kLine, x, y), Specs({0, 0}), {});
  EXPECT_GT(good.stats.r2, 0.5);
  for (const std::string& w : good.warnings) EXPECT_EQ(w.rfind("R^2 = ", 0), std::string::npos);
}

TEST(LeastSquares, HuberResistsGrossOutliers) {
  // y = 2 + 0.5 x + N(0, 0.1), 2 of 100 points shifted by +5 (seed 5).
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<double> x, y;
  for (int i = 0; i < 100; ++i) {
    x.push_back(i * 0.1);
    y.push_back(2.0 + 0.5 * x.back() + noise(rng) + (i == 90 || i == 95 ? 5.0 : 0.0));
  }
  const FitResult plain = FitLeastSquares(LambdaModel(LambdaModel::kLine, x, y), Specs({0, 0}), {});
  LeastSquaresOptions robust;
  robust.loss = "huber";
  robust.loss_scale = 0.2;
  const FitResult huber =
      FitLeastSquares(LambdaModel(LambdaModel::kLine, x, y), Specs({0, 0}), robust);
  EXPECT_LT(std::abs(huber.params[1].value - 0.5), std::abs(plain.params[1].value - 0.5) / 3);
  EXPECT_THROW(FitLeastSquares(LambdaModel(LambdaModel::kLine, x, y), Specs({0, 0}),
                               [] {
                                 LeastSquaresOptions o;
                                 o.loss = "bogus";
                                 return o;
                               }()),
               std::exception);
}

// The robust loss's intervals from its sandwich covariance: over 400 campaigns of
// y = 5 exp(-0.3 x) + N(0, 0.05) at 100 points with 2 % gross outliers (+1, twenty sigma;
// std::mt19937 seed 20261220), Huber at 1.345 sigma, each 95 % interval covers the truth in
// 90-99 % of them (measured: 92.7 % and 94.3 %), and the mean standard error is within 25 %
// of the estimates' spread (0.97 and 1.02). The plain s^2 (J'J)^-1, which counts the
// outliers in full, covers 100 % at 2.8-2.9x the spread.
TEST(LeastSquares, RobustLossIntervalsCoverUnderOutliers) {
  std::mt19937 rng(20261220);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_int_distribution<int> where(0, 99);
  const double truth[2] = {5.0, 0.3};
  LeastSquaresOptions robust;
  robust.loss = "huber";
  robust.loss_scale = 1.345 * 0.05;
  constexpr int kCampaigns = 400;
  int covered[2] = {0, 0};
  double sum[2] = {0, 0}, sum2[2] = {0, 0}, se[2] = {0, 0};
  bool sandwich_noted = false;
  for (int c = 0; c < kCampaigns; ++c) {
    std::vector<double> x, y;
    for (int i = 0; i < 100; ++i) {
      x.push_back(0.1 * i);
      y.push_back(truth[0] * std::exp(-truth[1] * x.back()) + noise(rng));
    }
    for (int o = 0; o < 2; ++o) y[static_cast<size_t>(where(rng))] += 1.0;
    const FitResult f =
        FitLeastSquares(LambdaModel(LambdaModel::kExponential, x, y), Specs({4, 0.2}), robust);
    ASSERT_TRUE(f.converged());
    for (int j = 0; j < 2; ++j) {
      const ParameterEstimate& e = f.params[static_cast<size_t>(j)];
      covered[j] += e.ci_low <= truth[j] && truth[j] <= e.ci_high;
      sum[j] += e.value;
      sum2[j] += e.value * e.value;
      se[j] += e.std_error;
    }
    for (const std::string& n : f.notes) sandwich_noted |= n.find("sandwich") != std::string::npos;
  }
  EXPECT_TRUE(sandwich_noted);
  for (int j = 0; j < 2; ++j) {
    SCOPED_TRACE(j);
    const double coverage = static_cast<double>(covered[j]) / kCampaigns;
    EXPECT_GE(coverage, 0.90);
    EXPECT_LE(coverage, 0.99);
    const double mean = sum[j] / kCampaigns;
    const double spread = std::sqrt((sum2[j] / kCampaigns - mean * mean) * kCampaigns / (kCampaigns - 1));
    EXPECT_NEAR(se[j] / kCampaigns / spread, 1.0, 0.25);
  }
}

}  // namespace
}  // namespace mvemcal
