#pragma once
// The q-quantile of a sample, linear between order statistics (type 7, as numpy and R
// default); NaN for an empty sample.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace mvemcal {

inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace mvemcal
