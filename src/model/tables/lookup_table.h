#pragma once
// 1-D and 2-D lookup tables: linear / bilinear interpolation between nodes, evaluable under
// ceres::Jet both in their inputs and in their cell values, so a table can replace any
// parametric form and its cells can be fitted (the seed's second contribution).
//
// Outside the node range the default is to clamp: the value of the nearest edge, with zero
// derivative in the input (a calibration table should not invent a trend beyond its data).
// Extrapolation::kLinear continues the edge segment instead.

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "model/common/demand.h"
#include "model/forms/form.h"

namespace mvemcal {

enum class Extrapolation { kClamp, kLinear };

namespace table_internal {

// Index i of the segment [nodes[i], nodes[i+1]] used for x, and whether x is beyond an edge.
struct Bracket {
  int index;
  bool below;
  bool above;
};

// A NaN x (a scenario's speed going to 0 upstream, a parameter of 1e308) takes the first
// segment, so the result is NaN and no index leaves the table.
inline Bracket Locate(const double* nodes, int n, double x) {
  if (!(x > nodes[0])) return {0, x < nodes[0], false};
  if (x >= nodes[n - 1]) return {n - 2, false, x > nodes[n - 1]};
  const int i = static_cast<int>(std::upper_bound(nodes, nodes + n, x) - nodes) - 1;
  return {i, false, false};
}

inline void CheckNodes(const std::vector<double>& nodes, const char* axis) {
  if (nodes.size() < 2) {
    throw std::invalid_argument(std::string("lookup table axis ") + axis +
                                " needs at least 2 nodes");
  }
  for (size_t i = 1; i < nodes.size(); ++i) {
    if (!(nodes[i] > nodes[i - 1])) {
      throw std::invalid_argument(std::string("lookup table axis ") + axis +
                                  " must be strictly increasing");
    }
  }
}

}  // namespace table_internal

// Interpolates values[0..n) over nodes[0..n) (strictly increasing, n >= 2) at x. X and V
// may each be double or ceres::Jet; the result has the type of their product.
template <typename X, typename V>
auto Interpolate1D(const double* nodes, int n, const V* values, const X& x,
                   Extrapolation extrapolation = Extrapolation::kClamp) -> decltype(values[0] * x) {
  using R = decltype(values[0] * x);
  const double xs = ScalarPart(x);
  if (extrapolation == Extrapolation::kClamp) {
    if (xs < nodes[0]) return R(values[0] + 0.0 * x);
    if (xs >= nodes[n - 1]) return R(values[n - 1] + 0.0 * x);  // exact at the last node
  }
  const table_internal::Bracket b = table_internal::Locate(nodes, n, xs);
  const int i = b.index;
  const double h = nodes[i + 1] - nodes[i];
  const auto w = (x - nodes[i]) / h;
  return R(values[i] + w * (values[i + 1] - values[i]));
}

// Bilinear interpolation of values (row-major: values[i * ny + j] at (xs[i], ys[j])).
template <typename X, typename Y, typename V>
auto Interpolate2D(const double* xs, int nx, const double* ys, int ny, const V* values, const X& x,
                   const Y& y, Extrapolation extrapolation = Extrapolation::kClamp)
    -> decltype(values[0] * x * y) {
  using R = decltype(values[0] * x * y);
  MVEMCAL_DEMAND(nx >= 1 && ny >= 1 && "Interpolate2D: a table without nodes");
  // Clamping is applied to the coordinates, which makes the table constant (zero slope)
  // beyond every edge and keeps the corners consistent.
  auto clamp = [&](const auto& v, const double* nodes, int n) {
    using T = std::decay_t<decltype(v)>;
    if (extrapolation == Extrapolation::kClamp) {
      if (ScalarPart(v) <= nodes[0]) return T(0.0 * v + nodes[0]);
      if (ScalarPart(v) >= nodes[n - 1]) return T(0.0 * v + nodes[n - 1]);
    }
    return v;
  };
  const auto cx = clamp(x, xs, nx);
  const auto cy = clamp(y, ys, ny);
  const int i = table_internal::Locate(xs, nx, ScalarPart(cx)).index;
  const int j = table_internal::Locate(ys, ny, ScalarPart(cy)).index;
  const auto wx = (cx - xs[i]) / (xs[i + 1] - xs[i]);
  const auto wy = (cy - ys[j]) / (ys[j + 1] - ys[j]);
  const V& v00 = values[i * ny + j];
  const V& v01 = values[i * ny + j + 1];
  const V& v10 = values[(i + 1) * ny + j];
  const V& v11 = values[(i + 1) * ny + j + 1];
  const auto lo = v00 + wy * (v01 - v00);
  const auto hi = v10 + wy * (v11 - v10);
  return R(lo + wx * (hi - lo));
}

// A 1-D table that owns its nodes and values (simulation and reporting use).
class Table1D {
 public:
  Table1D(std::vector<double> nodes, std::vector<double> values,
          Extrapolation extrapolation = Extrapolation::kClamp)
      : nodes_(std::move(nodes)), values_(std::move(values)), extrapolation_(extrapolation) {
    table_internal::CheckNodes(nodes_, "x");
    if (values_.size() != nodes_.size()) {
      throw std::invalid_argument("lookup table needs one value per node");
    }
  }
  template <typename X>
  X operator()(const X& x) const {
    return X(Interpolate1D(nodes_.data(), static_cast<int>(nodes_.size()), values_.data(), x,
                           extrapolation_));
  }
  const std::vector<double>& nodes() const { return nodes_; }
  const std::vector<double>& values() const { return values_; }

 private:
  std::vector<double> nodes_;
  std::vector<double> values_;
  Extrapolation extrapolation_;
};

// A 2-D table that owns its axes and row-major values.
class Table2D {
 public:
  Table2D(std::vector<double> xs, std::vector<double> ys, std::vector<double> values,
          Extrapolation extrapolation = Extrapolation::kClamp)
      : xs_(std::move(xs)),
        ys_(std::move(ys)),
        values_(std::move(values)),
        extrapolation_(extrapolation) {
    table_internal::CheckNodes(xs_, "x");
    table_internal::CheckNodes(ys_, "y");
    if (values_.size() != xs_.size() * ys_.size()) {
      throw std::invalid_argument("2-D lookup table needs nx * ny values");
    }
  }
  template <typename X>
  X operator()(const X& x, const X& y) const {
    return X(Interpolate2D(xs_.data(), static_cast<int>(xs_.size()), ys_.data(),
                           static_cast<int>(ys_.size()), values_.data(), x, y, extrapolation_));
  }
  const std::vector<double>& xs() const { return xs_; }
  const std::vector<double>& ys() const { return ys_; }
  const std::vector<double>& values() const { return values_; }

 private:
  std::vector<double> xs_;
  std::vector<double> ys_;
  std::vector<double> values_;
  Extrapolation extrapolation_;
};

}  // namespace mvemcal
