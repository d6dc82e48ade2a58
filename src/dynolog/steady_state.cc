#include "dynolog/steady_state.h"

#include <cmath>
#include <algorithm>
#include <deque>

#include <fmt/format.h>

#include "common/error.h"

namespace mvemcal {
namespace {

// Median of five, by a sorting network.
double Median5(double a, double b, double c, double d, double e) {
  auto sort2 = [](double& x, double& y) {
    if (y < x) std::swap(x, y);
  };
  sort2(a, b);
  sort2(d, e);
  sort2(a, d);  // a is now the minimum of a, b, d, e
  sort2(b, e);  // e is now the maximum of a, b, d, e
  // The median of {b, c, d} (with the extremes a and e removed) is the median of five.
  sort2(b, c);
  sort2(c, d);
  sort2(b, c);
  return c;
}

// A 5-point moving median (removes single-sample spikes such as flow-meter outliers), then a
// centred moving average over `half` samples each side (fewer at the ends), by prefix sums.
std::vector<double> Smooth(const std::vector<double>& raw, size_t half) {
  const size_t n = raw.size();
  std::vector<double> x = raw;
  for (size_t i = 2; i + 2 < n; ++i) {
    x[i] = Median5(raw[i - 2], raw[i - 1], raw[i], raw[i + 1], raw[i + 2]);
  }
  std::vector<double> prefix(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + x[i];
  std::vector<double> out(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t lo = i >= half ? i - half : 0;
    const size_t hi = std::min(n, i + half + 1);
    out[i] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return out;
}

// Sliding max and min of one signal over the current window, by monotone deques.
class RangeTracker {
 public:
  RangeTracker(const std::vector<double>* signal, double tolerance, bool relative)
      : x_(signal), tolerance_(tolerance), relative_(relative) {}

  void Push(size_t i) {
    const std::vector<double>& x = *x_;
    while (!max_.empty() && x[max_.back()] <= x[i]) max_.pop_back();
    max_.push_back(i);
    while (!min_.empty() && x[min_.back()] >= x[i]) min_.pop_back();
    min_.push_back(i);
  }
  void PopBefore(size_t begin) {
    while (!max_.empty() && max_.front() < begin) max_.pop_front();
    while (!min_.empty() && min_.front() < begin) min_.pop_front();
  }
  void Clear() {
    max_.clear();
    min_.clear();
  }
  bool Within() const {
    if (max_.empty()) return true;
    const double hi = (*x_)[max_.front()];
    const double lo = (*x_)[min_.front()];
    const double allowed = relative_ ? tolerance_ * std::max(std::abs(lo), 1e-12) : tolerance_;
    return hi - lo <= allowed;
  }

 private:
  const std::vector<double>* x_;
  double tolerance_;
  bool relative_;
  std::deque<size_t> max_;
  std::deque<size_t> min_;
};

}  // namespace

bool SteadyStateOptions::IsValid(std::string* error) const {
  auto bad = [&](const char* what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (!(min_duration > 0.0)) return bad("min_duration must be positive");
  if (!(smoothing >= 0.0)) return bad("smoothing must be zero or positive");
  if (!(speed_tolerance > 0.0) || !(pressure_tolerance > 0.0) || !(throttle_tolerance > 0.0) ||
      !(flow_tolerance > 0.0) || !(lambda_tolerance > 0.0) || !(spark_tolerance > 0.0)) {
    return bad("tolerances must be positive");
  }
  return true;
}

std::vector<SteadyWindow> FindSteadyWindows(const DynoLog& log,
                                            const SteadyStateOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("steady-state options: " + why);
  const std::vector<double>& t = log.at("time");
  const size_t n = t.size();
  if (n < 2) return {};

  // Smoothing width in samples, from the median sampling interval.
  std::vector<double> dt(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) dt[i] = t[i + 1] - t[i];
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double step = dt[dt.size() / 2];
  const size_t half = static_cast<size_t>(std::floor(options.smoothing / step / 2.0 + 0.5));

  struct Signal {
    const char* quantity;
    double tolerance;
    bool relative;
  };
  const Signal signals[] = {{"engine_speed", options.speed_tolerance, false},
                            {"manifold_pressure", options.pressure_tolerance, false},
                            {"throttle_angle", options.throttle_tolerance, false},
                            {"air_mass_flow", options.flow_tolerance, true},
                            {"lambda", options.lambda_tolerance, false},
                            {"spark_advance", options.spark_tolerance, false}};
  std::vector<std::vector<double>> smoothed;
  smoothed.reserve(6);
  std::vector<RangeTracker> trackers;
  for (const Signal& s : signals) {
    if (!log.has(s.quantity)) continue;
    smoothed.push_back(Smooth(log.at(s.quantity), half));
  }
  size_t k = 0;
  for (const Signal& s : signals) {
    if (!log.has(s.quantity)) continue;
    trackers.emplace_back(&smoothed[k++], s.tolerance, s.relative);
  }

  // Slide a window [begin, j] that is always steady (shrinking from the left when row j
  // breaks it) and keep, per episode of overlapping steady windows, the longest one: within
  // one held point the windows overlap, and a transition separates points because no steady
  // window spans it. Keeping the longest (not the first) skips a settling tail at the start
  // of a hold instead of splitting the hold in two.
  std::vector<SteadyWindow> windows;
  auto all_within = [&] {
    for (const RangeTracker& r : trackers) {
      if (!r.Within()) return false;
    }
    return true;
  };
  auto emit = [&](size_t b, size_t e) {
    if (e > b && t[e - 1] - t[b] >= options.min_duration) windows.push_back({b, e, t[b], t[e - 1]});
  };
  size_t begin = 0;
  bool have_best = false;
  size_t best_begin = 0;
  size_t best_end = 0;
  for (size_t j = 0; j < n; ++j) {
    for (RangeTracker& r : trackers) r.Push(j);
    while (begin < j && !all_within()) {
      ++begin;
      for (RangeTracker& r : trackers) r.PopBefore(begin);
    }
    if (have_best && begin >= best_end) {
      emit(best_begin, best_end);
      have_best = false;
    }
    if (!have_best || t[j] - t[begin] > t[best_end - 1] - t[best_begin]) {
      have_best = true;
      best_begin = begin;
      best_end = j + 1;
    }
  }
  if (have_best) emit(best_begin, best_end);
  return windows;
}

std::vector<OperatingPoint> AverageWindows(const DynoLog& log,
                                           const std::vector<SteadyWindow>& windows) {
  std::vector<OperatingPoint> points;
  points.reserve(windows.size());
  for (const SteadyWindow& w : windows) {
    OperatingPoint p;
    p.count = w.end - w.begin;
    p.t_begin = w.t_begin;
    p.t_end = w.t_end;
    p.first_line = log.lines[w.begin];
    p.last_line = log.lines[w.end - 1];
    for (const auto& [q, v] : log.values) {
      double sum = 0.0;
      for (size_t i = w.begin; i < w.end; ++i) sum += v[i];
      const double mean = sum / static_cast<double>(p.count);
      double ss = 0.0;
      for (size_t i = w.begin; i < w.end; ++i) ss += (v[i] - mean) * (v[i] - mean);
      p.mean[q] = mean;
      p.stddev[q] = p.count > 1 ? std::sqrt(ss / static_cast<double>(p.count - 1)) : 0.0;
    }
    points.push_back(std::move(p));
  }
  return points;
}

std::vector<OperatingPoint> OperatingPoints(const DynoLog& log,
                                            const SteadyStateOptions& options) {
  if (log.is_time_series()) return AverageWindows(log, FindSteadyWindows(log, options));
  std::vector<OperatingPoint> points(log.rows());
  for (size_t i = 0; i < log.rows(); ++i) {
    OperatingPoint& p = points[i];
    p.count = 1;
    p.first_line = p.last_line = log.lines[i];
    for (const auto& [q, v] : log.values) {
      p.mean[q] = v[i];
      p.stddev[q] = 0.0;
    }
  }
  return points;
}

}  // namespace mvemcal
