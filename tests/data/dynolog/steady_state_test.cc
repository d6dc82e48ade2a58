// Steady-state detection finds exactly the windows a generated log was built with: one
// window per hold, inside it, covering most of it, averaged to the held values. The log is
// generated from the synthetic truth model (synth::GenerateMapTimeSeries, std::mt19937_64
// seed 4242) with sensor noise, outliers and a lagged flow meter.

#include "data/dynolog/steady_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "common/test_util.h"
#include "data/synth/reference_engine.h"
#include "model/common/error.h"

namespace mvemcal {
namespace {

using testing::ErrorOf;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRpm = 2.0 * kPi / 60.0;
constexpr double kDeg = kPi / 180.0;

struct Built {
  DynoLog log;
  std::vector<synth::HoldInterval> holds;
  std::vector<synth::MapPoint> points;
};

Built BuildLog(uint64_t seed) {
  synth::TruthModel truth;
  truth.engine = synth::ReferenceEngineSpec();
  synth::Random rng(seed);
  std::vector<synth::MapPoint> points;
  // Speed and throttle changes, and lambda and spark sweeps at a fixed point.
  for (double rpm : {1500.0, 3000.0, 4500.0}) {
    for (double deg : {12.0, 25.0, 60.0}) points.push_back({rpm * kRpm, deg * kDeg});
  }
  points.push_back({3000 * kRpm, 25 * kDeg, 0.9, 0.0});
  points.push_back({3000 * kRpm, 25 * kDeg, 1.1, 0.0});
  points.push_back({3000 * kRpm, 25 * kDeg, 1.0, -8 * kDeg});
  const synth::GeneratedLog generated =
      synth::GenerateMapTimeSeries(truth, points, 2.0, 10.0, 10.0, true, &rng, "map.csv");
  const std::string path = ::testing::TempDir() + "/steady_map.csv";
  std::ofstream(path, std::ios::binary) << generated.text;
  static EngineSpec engine = synth::ReferenceEngineSpec();
  ReadOptions options;
  options.engine = &engine;
  return {ReadDynoLog(path, options), generated.holds, points};
}

TEST(SteadyState, FindsExactlyTheBuiltWindows) {
  for (uint64_t seed : {4242u, 7u, 99u}) {
    SCOPED_TRACE(seed);
    const Built b = BuildLog(seed);
    const std::vector<SteadyWindow> windows = FindSteadyWindows(b.log, SteadyStateOptions{});
    ASSERT_EQ(windows.size(), b.holds.size());
    for (size_t k = 0; k < windows.size(); ++k) {
      const SteadyWindow& w = windows[k];
      const synth::HoldInterval& h = b.holds[k];
      // Within one sample (0.1 s at 10 Hz): the last sample of a ramp and the first of the
      // next are already within the tolerances of the point they approach or leave.
      EXPECT_GE(w.t_begin, h.t_begin - 0.1 - 1e-9) << "window " << k << " starts before its hold";
      EXPECT_LE(w.t_end, h.t_end + 0.1 + 1e-9) << "window " << k << " ends after its hold";
      EXPECT_GE(w.t_end - w.t_begin, 0.7 * (h.t_end - h.t_begin)) << "window " << k;
    }
  }
}

TEST(SteadyState, AveragesRecoverTheHeldValues) {
  const Built b = BuildLog(4242);
  const std::vector<OperatingPoint> points = OperatingPoints(b.log, SteadyStateOptions{});
  ASSERT_EQ(points.size(), b.points.size());
  for (size_t k = 0; k < points.size(); ++k) {
    // Speed noise 5 rpm over ~90 samples: the mean is within 3 rpm; throttle within 0.05 deg.
    EXPECT_NEAR(points[k].mean.at("engine_speed"), b.points[k].speed, 3 * kRpm) << k;
    EXPECT_NEAR(points[k].mean.at("throttle_angle"), b.points[k].throttle_angle, 0.05 * kDeg) << k;
    EXPECT_NEAR(points[k].mean.at("lambda"), b.points[k].lambda, 0.003) << k;
    EXPECT_NEAR(points[k].stddev.at("engine_speed"), 5 * kRpm, 1.5 * kRpm) << k;
    EXPECT_GT(points[k].count, 70u);
  }
}

TEST(SteadyState, TablesOfSteadyPointsAreTakenAsTheyAre) {
  const std::string path =
      std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine/throttle_sweep.csv";
  const EngineSpec engine = synth::ReferenceEngineSpec();
  ReadOptions options;
  options.engine = &engine;
  const DynoLog log = ReadDynoLog(path, options);
  const std::vector<OperatingPoint> points = OperatingPoints(log, SteadyStateOptions{});
  ASSERT_EQ(points.size(), log.rows());
  EXPECT_EQ(points[5].mean.at("manifold_pressure"), log.at("manifold_pressure")[5]);
  EXPECT_EQ(points[5].count, 1u);
}

// A log sampled at 1 ns (time written in ns under [s], or a logger's clock gone wrong) and a
// smoothing width of 1e9 s both asked the smoother for a ring without bound; the width is
// now checked against the log's span, and the error names the file and both numbers.
TEST(SteadyState, SmoothingWiderThanTheLogIsRefused) {
  const Built b = BuildLog(4242);
  SteadyStateOptions wide;
  wide.smoothing = 1e9;
  const std::string message = ErrorOf<InputError>([&] { FindSteadyWindows(b.log, wide); });
  EXPECT_NE(message.find("steady_map.csv"), std::string::npos) << message;
  EXPECT_NE(message.find("1e+09 s is longer than the log"), std::string::npos) << message;

  std::vector<double> time(2000), speed(2000, 3000 * kRpm);
  for (size_t i = 0; i < time.size(); ++i) time[i] = 1e-9 * static_cast<double>(i);
  // The readers refuse such a log (a step below kMinTimeStep, 1 us) at its row ...
  const std::string read_message = ErrorOf<InputError>([&] {
    LogFromColumns("ns.csv", {{"time[s]", time}, {"engine_speed[rad/s]", speed}}, ReadOptions{});
  });
  EXPECT_NE(read_message.find("row 2: time step 1e-09 s"), std::string::npos) << read_message;
  // ... and the smoother still bounds its ring on one built in code.
  DynoLog fast;
  fast.path = "ns.csv";
  fast.values["time"].assign(time.begin(), time.end());
  fast.values["engine_speed"].assign(speed.begin(), speed.end());
  for (size_t i = 0; i < time.size(); ++i) fast.lines.push_back(static_cast<int>(i) + 1);
  // Shorter than a held point: no windows, and nothing allocated for the 1 s width.
  EXPECT_TRUE(FindSteadyWindows(fast, SteadyStateOptions{}).empty());
  SteadyStateOptions short_hold;
  short_hold.min_duration = 1e-6;
  const std::string fast_message =
      ErrorOf<InputError>([&] { FindSteadyWindows(fast, short_hold); });
  EXPECT_NE(fast_message.find("median interval 1e-09 s"), std::string::npos) << fast_message;
  EXPECT_NE(fast_message.find("unit"), std::string::npos) << fast_message;

  // A width the log can hold still works on the same data.
  SteadyStateOptions narrow;
  narrow.smoothing = 1e-7;
  narrow.min_duration = 1e-6;
  EXPECT_EQ(FindSteadyWindows(fast, narrow).size(), 1u);
}

TEST(SteadyState, OptionsAreValidated) {
  SteadyStateOptions o;
  o.min_duration = -1.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("min_duration"), std::string::npos);
}

}  // namespace
}  // namespace mvemcal
