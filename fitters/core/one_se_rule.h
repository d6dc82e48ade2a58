#pragma once
// The one-standard-error rule on paired errors (Hastie, Tibshirani & Friedman, The Elements
// of Statistical Learning, 7.10), as the data-driven choices use it (the throttle's
// pressure-ratio cut, a map's node spacing): every candidate is scored on the same held-out
// points, so each candidate's squared errors are compared with the best candidate's point by
// point, and the point-to-point noise cancels.

#include <algorithm>
#include <cmath>
#include <vector>

namespace mvemcal {

struct PairedExcess {
  double mean = 0.0;       // of this candidate's squared errors less the best's (0 for the best)
  double std_error = 0.0;  // of that mean
  bool as_good = false;    // mean <= max(std_error, tolerance x the best's mean squared error)
};

// squared[c][i]: candidate c's squared error at held-out point i, the same points for every
// candidate (at least 2). The best candidate has the lowest mean (the first on a tie); a
// candidate predicts as well as it when its excess is within one standard error, or within
// `tolerance` of the best's mean squared error (negligible, however consistent).
inline std::vector<PairedExcess> PairedOneStandardErrorRule(
    const std::vector<std::vector<double>>& squared, double tolerance) {
  std::vector<PairedExcess> out(squared.size());
  if (squared.empty()) return out;
  const size_t points = squared.front().size();
  const double n = static_cast<double>(points);
  auto mean_of = [&](const std::vector<double>& e) {
    double sum = 0.0;
    for (double v : e) sum += v;
    return sum / n;
  };
  size_t best = 0;
  for (size_t c = 1; c < squared.size(); ++c) {
    if (mean_of(squared[c]) < mean_of(squared[best])) best = c;
  }
  const double best_mse = mean_of(squared[best]);
  for (size_t c = 0; c < squared.size(); ++c) {
    double mean = 0.0, var = 0.0;
    for (size_t i = 0; i < points; ++i) mean += (squared[c][i] - squared[best][i]) / n;
    for (size_t i = 0; i < points; ++i) {
      const double d = squared[c][i] - squared[best][i] - mean;
      var += d * d / (n - 1.0);
    }
    out[c].mean = mean;
    out[c].std_error = std::sqrt(var / n);
    out[c].as_good = mean <= std::max(out[c].std_error, tolerance * best_mse);
  }
  return out;
}

}  // namespace mvemcal
