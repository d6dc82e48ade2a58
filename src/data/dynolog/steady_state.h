#pragma once
// Steady-state windows of a time-series dyno log: stretches where engine speed, manifold
// pressure, throttle angle and air flow, and lambda and spark advance when logged (those the
// log has), stay inside tolerances for at least a minimum duration, each averaged into an operating
// point with standard deviations and its sample count; transitions between points are dropped.
//
// The signals are first smoothed, a 5-point moving median against single-sample spikes then a
// centred moving average (sensor noise would otherwise make the spread of a long window grow
// with its length); a window is steady when
// max - min of every smoothed signal stays within its tolerance (relative for air flow).
// Windows are found in one pass with monotone queues (O(n)), on every sample up to 40 Hz
// logging and on every (half-width / 4)-th sample of faster logs, whose window edges are
// resolved to that stride. The averages are of the raw samples.

#include <map>
#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"

namespace mvemcal {

struct SteadyStateOptions {
  double min_duration = 4.0;                   // s, a point must be held this long
  double smoothing = 1.0;                      // s, width of the moving average
  double speed_tolerance = 5.235987755982989;  // rad/s (50 rpm), max - min of smoothed speed
  double pressure_tolerance = 2e3;             // Pa, max - min of smoothed Pm
  double throttle_tolerance = 0.00873;         // rad (0.5 deg)
  double flow_tolerance = 0.03;                // relative, (max - min) / min of smoothed flow
  // Lambda and spark sweeps at a fixed speed and throttle are operating points too.
  double lambda_tolerance = 0.02;    // max - min of smoothed lambda
  double spark_tolerance = 0.01745;  // rad (1 deg)

  // Validates; writes the reason into *error when invalid (Ceres-style).
  bool IsValid(std::string* error) const;
};

struct SteadyWindow {
  size_t begin = 0;  // first row
  size_t end = 0;    // one past the last row
  double t_begin = 0.0;
  double t_end = 0.0;
};

struct OperatingPoint {
  std::map<std::string, double> mean;    // every quantity of the log, SI
  std::map<std::string, double> stddev;  // sample standard deviation
  size_t count = 0;
  double t_begin = 0.0;
  double t_end = 0.0;
  int first_line = 0;  // file lines of the window, for messages
  int last_line = 0;
  std::string file;  // the log's path (empty for points made in code)
  // "FILE:LINE" of the row or the window's first line: how messages, FIT.json and
  // --exclude name the point.
  std::string where() const;
};

// A point's mean of a quantity; an InputError at the point's log saying that `fit` (the fit
// of a slot) needs it when its log lacks it.
double NeedMean(const OperatingPoint& p, const std::string& quantity, const std::string& fit);

// The steady windows of a time-series log (the log must have time).
std::vector<SteadyWindow> FindSteadyWindows(const DynoLog& log, const SteadyStateOptions& options);

// One operating point per window.
std::vector<OperatingPoint> AverageWindows(const DynoLog& log,
                                           const std::vector<SteadyWindow>& windows);

// The operating points of a log: its steady windows when it is a time series, each row as it
// is when it is already a table of steady points (count 1, stddev 0).
std::vector<OperatingPoint> OperatingPoints(const DynoLog& log, const SteadyStateOptions& options);

}  // namespace mvemcal
