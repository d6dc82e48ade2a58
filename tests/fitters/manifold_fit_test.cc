// The manifold volume from throttle steps: recovery from a synthetic log simulated with a
// known volume (6 L) and 0.2 kPa noise (Random seed 31), and the bundled throttle-step log
// against its truth (4 L, datasets/reference-engine/truth.json) with the fitted sub-models.

#include "fitters/dynamic/manifold_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "data/dynolog/dataset.h"
#include "common/bundled_fit.h"
#include "data/synth/reference_engine.h"

namespace mvemcal {
namespace {

const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

TEST(ManifoldFit, RecoversAKnownVolumeAndTheBundledTruth) {
  const Dataset d = LoadDataset(kDataset);
  const ParameterSet& set = testing::BundledFitAll();
  const Mvem model = Mvem::FromPartialParameterSet(set);
  // The bundled log's fit is in the parameter set: within 5 % of the truth.
  const double bundled = set.at("manifold").value("manifold_volume");
  EXPECT_NEAR(bundled, 0.004, 0.05 * 0.004);

  // A synthetic log: the bundled steps' angle and speed, Pm simulated with 6 L plus noise.
  DynoLog log = d.LogsFor("manifold").front();
  log.path = "synthetic";
  const std::vector<double> pm = SimulateManifoldPressure(log, model, 0.006);
  synth::Random rng(31);
  Column& column = log.values.at("manifold_pressure");
  for (size_t i = 0; i < pm.size(); ++i) column[i] = pm[i] + 200.0 * rng.Normal();
  const FitResult fit = FitManifoldVolume(log, model);
  const ParameterEstimate& v = fit.param("manifold_volume");
  EXPECT_NEAR(v.value, 0.006, 3.0 * v.std_error);
  EXPECT_LT(v.ci_low, 0.006);
  EXPECT_GT(v.ci_high, 0.006);
  EXPECT_NEAR(fit.stats.rmse, 0.2, 0.02);  // kPa: the noise

  // A second such log with its own noise: the fit over both logs (each integrated from its
  // own start) recovers 6 L too, about sqrt(2) surer.
  DynoLog second = log;
  second.path = "synthetic 2";
  Column& column2 = second.values.at("manifold_pressure");
  for (size_t i = 0; i < pm.size(); ++i) column2[i] = pm[i] + 200.0 * rng.Normal();
  const FitResult both = FitManifoldVolume(std::vector<DynoLog>{log, second}, model);
  const ParameterEstimate& v2 = both.param("manifold_volume");
  EXPECT_NEAR(v2.value, 0.006, 3.0 * v2.std_error);
  EXPECT_NEAR(v2.std_error / v.std_error, 1.0 / std::sqrt(2.0), 0.1);
  EXPECT_EQ(both.stats.n, 2 * fit.stats.n);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// The crankshaft inertia from the bundled load steps against its truth (0.2 kg m^2).
// Rows [begin, end) of a log.
DynoLog Rows(const DynoLog& log, size_t begin, size_t end, const std::string& path) {
  DynoLog out = log;
  out.path = path;
  for (auto& [q, column] : out.values) {
    column = Column(column.begin() + static_cast<std::ptrdiff_t>(begin),
                    column.begin() + static_cast<std::ptrdiff_t>(end));
  }
  out.lines.assign(log.lines.begin() + static_cast<std::ptrdiff_t>(begin),
                   log.lines.begin() + static_cast<std::ptrdiff_t>(end));
  return out;
}

// A model without the ve (or the throttle) the manifold integrates cannot be fitted: said,
// not an abort on the absent sub-model.
TEST(ManifoldFit, AModelWithoutItsVeIsNotFitted) {
  const Dataset d = LoadDataset(kDataset);
  ParameterSet part;
  part.engine = testing::BundledFitAll().engine;
  part.slots["throttle"] = testing::BundledFitAll().at("throttle");
  const FitResult fit =
      FitManifoldVolume(d.LogsFor("manifold"), Mvem::FromPartialParameterSet(part));
  EXPECT_FALSE(fit.fitted());
  EXPECT_NE(fit.message.find("lacks its ve slot"), std::string::npos) << fit.message;
}

TEST(CrankshaftFit, PoolsTheWindowsOfEveryLog) {
  // The bundled load steps cut in two logs: the fit over both takes the windows of each (one
  // inertia, one bias), recovers the truth's 0.2 kg m^2 and is surer than either half.
  const Dataset d = LoadDataset(kDataset);
  const DynoLog whole = d.LogsFor("rotational").front();
  const size_t half = whole.rows() / 2;
  const std::vector<DynoLog> parts = {Rows(whole, 0, half, "first half"),
                                      Rows(whole, half, whole.rows(), "second half")};
  const FitResult a = FitCrankshaftInertia(parts[0]);
  const FitResult b = FitCrankshaftInertia(parts[1]);
  const FitResult both = FitCrankshaftInertia(parts);
  EXPECT_EQ(both.stats.n, a.stats.n + b.stats.n);
  const ParameterEstimate& i = both.param("inertia");
  EXPECT_NEAR(i.value, 0.2, 3.0 * i.std_error);
  EXPECT_LT(i.std_error, a.param("inertia").std_error);
  EXPECT_LT(i.std_error, b.param("inertia").std_error);
}

TEST(CrankshaftFit, IntegratedSpeedFollowsTheBundledLoadStepsAtTheTruthsInertia) {
  // The bundled load steps come from the truth engine (I = 0.2 kg m^2): integrated open loop
  // from the measured torque and load at the truth's inertia, the speed follows the measured
  // one; at half or twice the inertia each load step moves it visibly away.
  const Dataset d = LoadDataset(kDataset);
  const DynoLog log = d.LogsFor("rotational").front();
  const Column& w = log.at("engine_speed");
  auto rms = [&](double inertia) {
    const std::vector<double> sim = IntegrateCrankshaftSpeed(log, inertia, 0.0);
    double sum = 0.0;
    for (size_t i = 0; i < sim.size(); ++i) sum += (sim[i] - w[i]) * (sim[i] - w[i]);
    return std::sqrt(sum / static_cast<double>(sim.size()));
  };
  const double truth = rms(0.2), half = rms(0.1), twice = rms(0.4);
  std::printf("rms speed error [rad/s]: I 0.2: %.3g, 0.1: %.3g, 0.4: %.3g\n", truth, half, twice);
  EXPECT_LT(truth, 2.0);
  EXPECT_GT(half, 3.0 * truth);
  EXPECT_GT(twice, 3.0 * truth);
}

TEST(CrankshaftFit, RecoversTheBundledInertia) {
  const Dataset d = LoadDataset(kDataset);
  const FitResult fit = FitCrankshaftInertia(d.LogsFor("rotational").front());
  const ParameterEstimate& i = fit.param("inertia");
  EXPECT_NEAR(i.value, 0.2, 0.01);
  EXPECT_LT(i.ci_low, 0.2);
  EXPECT_GT(i.ci_high, 0.2);
  EXPECT_LT(std::abs(fit.param("torque_bias").value), 0.5);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// Interval coverage of the dynamic slots over 200 seeded replicas (synth::Random seeds
// 7000..7199 and 8000..8199): the manifold volume from the bundled steps' angle and speed
// over 4-7 s (the step at 5 s) with Pm simulated at 6 L plus white noise of 0.2 kPa; the inertia
// from a synthetic load-step log (brake torque stepping 80 / 120 N m every 5 s against a cubic dyno
// load, I = 0.2 kg m^2, RK4 at 1 ms, logged at 100 Hz for 60 s, speed noise 0.1 rad/s and torque
// noise 0.5 N m). The 95 % intervals hold the truth 90-99 % of the time.
TEST(DynamicFits, IntervalsCoverTheTruth) {
  const Dataset d = LoadDataset(kDataset);
  const Mvem model =
      Mvem::FromPartialParameterSet(testing::BundledFitAll());
  const DynoLog whole = d.LogsFor("manifold").front();
  DynoLog steps;
  steps.path = "synthetic";
  for (size_t i = 0; i < whole.rows(); ++i) {
    const double t = whole.at("time")[i];
    if (t < 4.0 || t >= 7.0) continue;
    steps.lines.push_back(whole.lines[i]);
    for (const auto& [name, column] : whole.values) steps.values[name].push_back(column[i]);
  }
  const std::vector<double> pm = SimulateManifoldPressure(steps, model, 0.006);
  int covered_volume = 0;
  for (int k = 0; k < 200; ++k) {
    synth::Random rng(7000 + static_cast<uint64_t>(k));
    DynoLog log = steps;
    Column& column = log.values.at("manifold_pressure");
    for (size_t i = 0; i < pm.size(); ++i) column[i] = pm[i] + 200.0 * rng.Normal();
    const FitResult fit = FitManifoldVolume(log, model);
    const ParameterEstimate& v = fit.param("manifold_volume");
    covered_volume += v.ci_low <= 0.006 && 0.006 <= v.ci_high ? 1 : 0;
  }
  EXPECT_GE(covered_volume, 180);
  EXPECT_LE(covered_volume, 198);

  // The load-step trajectory, once; the noise per replica.
  const double inertia = 0.2, p6 = 1.16e3;  // W / krpm^3
  auto load = [&](double w) {
    const double n = w * 30.0 / 3.14159265358979323846 / 1000.0;
    return p6 * n * n * n;
  };
  auto torque = [](double t) { return static_cast<int>(t / 5.0) % 2 == 0 ? 80.0 : 120.0; };
  std::vector<double> time, speed, brake, absorbed;
  double w = 300.0;
  const double h = 1e-3;
  for (int i = 0; i <= 60000; ++i) {
    const double t = i * h;
    if (i % 10 == 0) {
      time.push_back(t);
      speed.push_back(w);
      brake.push_back(torque(t));
      absorbed.push_back(load(w));
    }
    auto f = [&](double tt, double ww) { return (torque(tt) - load(ww) / ww) / inertia; };
    const double k1 = f(t, w), k2 = f(t + h / 2, w + h / 2 * k1), k3 = f(t + h / 2, w + h / 2 * k2),
                 k4 = f(t + h, w + h * k3);
    w += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  int covered_inertia = 0;
  for (int k = 0; k < 200; ++k) {
    synth::Random rng(8000 + static_cast<uint64_t>(k));
    DynoLog log;
    log.path = "synthetic";
    log.lines.resize(time.size());
    log.values["time"] = Column(time.begin(), time.end());
    Column ws, tqs, loads;
    for (size_t i = 0; i < time.size(); ++i) {
      ws.push_back(speed[i] + 0.1 * rng.Normal());
      tqs.push_back(brake[i] + 0.5 * rng.Normal());
      loads.push_back(absorbed[i]);
    }
    log.values["engine_speed"] = ws;
    log.values["brake_torque"] = tqs;
    log.values["load_power"] = loads;
    const FitResult fit = FitCrankshaftInertia(log);
    const ParameterEstimate& i = fit.param("inertia");
    covered_inertia += i.ci_low <= inertia && inertia <= i.ci_high ? 1 : 0;
  }
  EXPECT_GE(covered_inertia, 180);
  EXPECT_LE(covered_inertia, 198);
}

}  // namespace
}  // namespace mvemcal
