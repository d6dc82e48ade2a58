// The autodiff Jacobian of every registered form, in its parameters and its inputs, against
// central differences. The loop is over the registry, so a new form cannot skip it.
// Points are drawn inside each input's envelope (std::mt19937, seed 20261214); parameters
// are the literature defaults perturbed by up to 2 %. A point where the left and right
// differences disagree is on a kink of a piecewise form (choking, saturation, lambda branch)
// and is skipped; the test requires that most points are kink-free.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "model/forms/registry.h"

namespace mvemcal {
namespace {

struct Differences {
  double central;
  double left;
  double right;
};

Differences Difference(const FormInfo& f, const Constants& c, std::vector<double> p,
                       std::vector<double> x, bool in_params, size_t index, size_t output) {
  double& v = in_params ? p[index] : x[index];
  const double h = 1e-6 * std::max(std::abs(v), in_params ? 1e-3 : 1e-2);
  const double v0 = v;
  std::vector<double> y(f.outputs.size());
  f.evaluate(c, p.data(), x.data(), y.data());
  const double y0 = y[output];
  v = v0 + h;
  f.evaluate(c, p.data(), x.data(), y.data());
  const double yp = y[output];
  v = v0 - h;
  f.evaluate(c, p.data(), x.data(), y.data());
  const double ym = y[output];
  return {(yp - ym) / (2 * h), (y0 - ym) / h, (yp - y0) / h};
}

TEST(Jacobian, EveryFormMatchesCentralDifferences) {
  const Constants c;
  std::mt19937 rng(20261214);
  for (const FormInfo& f : FormRegistry()) {
    SCOPED_TRACE(f.id);
    const size_t np = f.params.size();
    const size_t ni = f.inputs.size();
    const size_t no = f.outputs.size();
    int checked = 0;
    int skipped = 0;
    for (int trial = 0; trial < 25; ++trial) {
      std::vector<double> p = f.DefaultParams();
      for (double& v : p) v *= 1.0 + std::uniform_real_distribution<double>(-0.02, 0.02)(rng);
      std::vector<double> x(ni);
      for (size_t i = 0; i < ni; ++i) {
        x[i] = std::uniform_real_distribution<double>(f.inputs[i].lower, f.inputs[i].upper)(rng);
      }
      std::vector<double> y(no), y_plain(no), dp(no * np), dx(no * ni);
      f.evaluate_with_jacobian(c, p.data(), x.data(), y.data(), dp.data(), dx.data());
      f.evaluate(c, p.data(), x.data(), y_plain.data());
      for (size_t o = 0; o < no; ++o) {
        ASSERT_NEAR(y[o], y_plain[o], 1e-12 * std::abs(y_plain[o]) + 1e-16)
            << "Jet value differs from double value";
      }
      bool kink = false;
      std::vector<std::pair<double, Differences>> pairs;
      for (size_t o = 0; o < no; ++o) {
        for (size_t i = 0; i < np + ni; ++i) {
          const bool in_p = i < np;
          const size_t k = in_p ? i : i - np;
          const double jet = in_p ? dp[o * np + k] : dx[o * ni + k];
          const Differences d = Difference(f, c, p, x, in_p, k, o);
          const double scale = std::max({std::abs(d.left), std::abs(d.right), 1e-12});
          if (std::abs(d.left - d.right) > 1e-3 * scale + 1e-9) kink = true;
          pairs.push_back({jet, d});
        }
      }
      if (kink) {
        ++skipped;
        continue;
      }
      ++checked;
      for (const auto& [jet, d] : pairs) {
        const double tol = 1e-5 * std::max(std::abs(d.central), std::abs(jet)) + 1e-9;
        EXPECT_NEAR(jet, d.central, tol) << "trial " << trial;
      }
    }
    EXPECT_GE(checked, 15) << "too many points on kinks (" << skipped << " skipped)";
  }
}

}  // namespace
}  // namespace mvemcal
