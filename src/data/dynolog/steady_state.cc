#include "data/dynolog/steady_state.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "model/common/error.h"

namespace mvemcal {
namespace {

// Median of five, by a branch-free selection network.
double Median5(double a, double b, double c, double d, double e) {
  // f and g bracket the median of {a, b, d, e} (the larger of the pair minima and the
  // smaller of the pair maxima); the median of five is then the median of {c, f, g}.
  // (Checked against sorting on all 120 orderings.)
  const double f = std::max(std::min(a, b), std::min(d, e));
  const double g = std::min(std::max(a, b), std::max(d, e));
  return std::max(std::min(c, std::max(f, g)), std::min(f, g));
}

// The smoothed signal, produced one sample at a time: a 5-point moving median (removes
// single-sample spikes such as flow-meter outliers), then a centred moving average over
// `half` medians each side (fewer at the ends). Each median is computed once and kept in a
// small power-of-two ring until it leaves the average.
class StreamingSmoother {
 public:
  StreamingSmoother(const Column* signal, size_t half)
      : x_(signal->data()),
        n_(signal->size()),
        half_(half),
        full_(2 * half + 1),
        inverse_full_(1.0 / static_cast<double>(2 * half + 1)) {
    size_t size = 1;
    while (size < full_ + 1) size <<= 1;
    ring_.assign(size, 0.0);
    mask_ = size - 1;
    hi_ = std::min(n_, half_ + 1);
    for (size_t k = 0; k < hi_; ++k) sum_ += Add(k);
  }

  // The smoothed value at the next index (0, 1, 2, ...).
  double Next() {
    const size_t i = next_++;
    const size_t lo = i >= half_ ? i - half_ : 0;
    const size_t count = hi_ - lo;
    const double value = count == full_ ? sum_ * inverse_full_ : sum_ / static_cast<double>(count);
    if (hi_ < n_) sum_ += Add(hi_++);
    if (i >= half_) sum_ -= ring_[(i - half_) & mask_];
    return value;
  }

 private:
  // Computes the median at k and remembers it.
  double Add(size_t k) {
    const double m =
        (k >= 2 && k + 2 < n_) ? Median5(x_[k - 2], x_[k - 1], x_[k], x_[k + 1], x_[k + 2]) : x_[k];
    ring_[k & mask_] = m;
    return m;
  }

  const double* x_;
  size_t n_;
  size_t half_;
  size_t full_;
  double inverse_full_;
  std::vector<double> ring_;
  size_t mask_ = 0;
  size_t next_ = 0;
  size_t hi_ = 0;
  double sum_ = 0.0;
};

// A monotone queue of (index, value), indices and values in separate arrays (an array of
// 16-byte pairs costs a store-forwarding stall per push). Indices only enter at the back and
// leave at the front, so the queue is a pair of vectors with a head.
class MonotoneQueue {
 public:
  // Keeps the front the maximum (kMax) or the minimum of the window.
  template <bool kMax>
  void Push(size_t i, double v) {
    while (value_.size() > head_ && (kMax ? value_.back() <= v : value_.back() >= v)) {
      value_.pop_back();
      index_.pop_back();
    }
    value_.push_back(v);
    index_.push_back(i);
  }
  void PopBefore(size_t begin) {
    while (head_ < index_.size() && index_[head_] < begin) ++head_;
    if (head_ > 4096 && head_ * 2 > index_.size()) {  // keep memory bounded
      index_.erase(index_.begin(), index_.begin() + static_cast<std::ptrdiff_t>(head_));
      value_.erase(value_.begin(), value_.begin() + static_cast<std::ptrdiff_t>(head_));
      head_ = 0;
    }
  }
  bool empty() const { return head_ == value_.size(); }
  double front() const { return value_[head_]; }

 private:
  std::vector<size_t> index_;
  std::vector<double> value_;
  size_t head_ = 0;
};

// Sliding max and min of one smoothed signal over the current window.
class RangeTracker {
 public:
  RangeTracker(double tolerance, bool relative) : tolerance_(tolerance), relative_(relative) {}

  void Push(size_t i, double v) {
    max_.Push<true>(i, v);
    min_.Push<false>(i, v);
  }
  void PopBefore(size_t begin) {
    max_.PopBefore(begin);
    min_.PopBefore(begin);
  }
  bool Within() const {
    if (max_.empty()) return true;
    const double hi = max_.front();
    const double lo = min_.front();
    const double allowed = relative_ ? tolerance_ * std::max(std::abs(lo), 1e-12) : tolerance_;
    return hi - lo <= allowed;
  }

 private:
  double tolerance_;
  bool relative_;
  MonotoneQueue max_;
  MonotoneQueue min_;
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

std::vector<SteadyWindow> FindSteadyWindows(const DynoLog& log, const SteadyStateOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("steady-state options: " + why);
  const Column& t = log.at("time");
  const size_t n = t.size();
  if (n < 2) return {};

  // Smoothing width in samples, from the median sampling interval (of up to 10001 intervals
  // spread over the log).
  std::vector<double> dt;
  const size_t every = std::max<size_t>(1, (n - 1) / 10001);
  for (size_t i = 0; i + 1 < n; i += every) dt.push_back(t[i + 1] - t[i]);
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double step = dt[dt.size() / 2];
  // Widths are checked against the log's own span, which also bounds the smoother's ring by
  // the number of rows whatever the sampling interval (a log in ns under [s] would otherwise
  // ask for a ring of 1e9 samples per second of smoothing).
  const double span = t[n - 1] - t[0];
  if (span < options.min_duration) return {};  // no point can be held long enough
  if (options.smoothing > span) {
    throw InputError(fmt::format(
        "{}: a smoothing width of {:g} s is longer than the log, which spans {:g} s in {} rows "
        "(median interval {:g} s): give --smoothing below the log's span, or check the time "
        "column's unit",
        log.path, options.smoothing, span, n, step));
  }
  // (Capped in double: a width over a median interval of 1e-300 s is not a size_t.)
  const auto half = static_cast<size_t>(
      std::min(static_cast<double>(n), std::floor(options.smoothing / step / 2.0 + 0.5)));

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
  std::vector<StreamingSmoother> smoothers;
  std::vector<RangeTracker> trackers;
  for (const Signal& s : signals) {
    if (!log.has(s.quantity)) continue;
    smoothers.emplace_back(&log.at(s.quantity), half);
    trackers.emplace_back(s.tolerance, s.relative);
  }
  const size_t m = trackers.size();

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
  // The smoothed signals vary over the smoothing width, so the ranges are tracked on every
  // `stride`-th sample (a quarter of the half-width; every sample at 10 Hz and 1 s), which
  // resolves window edges to that stride.
  const size_t stride = std::max<size_t>(1, half / 4);
  for (size_t j = 0; j < n; j += stride) {
    for (size_t k = 0; k < m; ++k) {
      double v = smoothers[k].Next();
      for (size_t skip = 1; skip < stride && j + skip < n; ++skip) smoothers[k].Next();
      trackers[k].Push(j, v);
    }
    while (begin < j && !all_within()) {
      begin += stride;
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
    p.file = log.path;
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

double NeedMean(const OperatingPoint& p, const std::string& quantity, const std::string& fit) {
  const auto it = p.mean.find(quantity);
  if (it == p.mean.end()) {
    throw InputError(p.file, 0, 0,
                     fmt::format("the {} fit needs {}, which this log lacks", fit, quantity));
  }
  return it->second;
}

std::string OperatingPoint::where() const {
  return file.empty() ? std::string() : file + ":" + std::to_string(first_line);
}

std::vector<OperatingPoint> OperatingPoints(const DynoLog& log, const SteadyStateOptions& options) {
  if (log.is_time_series()) return AverageWindows(log, FindSteadyWindows(log, options));
  std::vector<OperatingPoint> points(log.rows());
  for (size_t i = 0; i < log.rows(); ++i) {
    OperatingPoint& p = points[i];
    p.count = 1;
    p.first_line = p.last_line = log.lines[i];
    p.file = log.path;
    for (const auto& [q, v] : log.values) {
      p.mean[q] = v[i];
      p.stddev[q] = 0.0;
    }
  }
  return points;
}

}  // namespace mvemcal
