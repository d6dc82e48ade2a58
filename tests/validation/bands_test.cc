// The bands on the sub-models' curves (validation/bands.h) against independent truth:
// - coverage: VE campaigns replicated from a known eta_v (the generator below, seeds
//   7100 + r), each fitted, its band checked against the truth curve (confidence) and against
//   a fresh measurement drawn at every curve point (prediction);
// - sampling: on the bundled engine's fit, the confidence band's standard deviation against
//   a Monte Carlo over the slot's covariance (MonteCarloStd), an independent route to the same
//   number, for the throttle's g and f, eta_v and eta_i.

#include "validation/bands.h"

#include <gtest/gtest.h>

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <random>

#include "data/dynolog/dataset.h"
#include "data/synth/reference_engine.h"
#include "data/dynolog/dyno_log.h"
#include "fitters/select/candidates.h"
#include "common/bundled_fit.h"
#include "fitters/slots/form_fit.h"
#include "validation/validation.h"

namespace mvemcal {
namespace {

constexpr double kRpm = 2.0 * 3.14159265358979323846 / 60.0;
const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

// eta_v = e1 + e2 Pm + e3 n + e4 n^2 (ve.hendricks_linear; e = 0.80, 0.10, 0.02, -0.004), an
// absolute measurement noise of 0.004 on eta_v, 6 speeds x 5 pressures.
constexpr double kNoise = 0.004;
const std::vector<double> kTruth = {0.80, 0.10, 0.02, -0.004};

double TruthEtaV(double n, double pm) {
  return FindForm("ve.hendricks_linear")
      ->Evaluate1(synth::ReferenceEngineSpec().FormConstants(), kTruth, {n, pm});
}

std::vector<OperatingPoint> VePoints(std::mt19937_64* rng) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  std::normal_distribution<double> noise(0.0, kNoise);
  std::vector<OperatingPoint> points;
  for (int rpm = 1000; rpm <= 6000; rpm += 1000) {
    for (int kpa = 30; kpa <= 90; kpa += 15) {
      const double n = rpm * kRpm, pm = kpa * 1e3, tm = 305.0;
      const double eta = TruthEtaV(n, pm) + noise(*rng);
      OperatingPoint p;
      p.mean = {{"engine_speed", n},
                {"manifold_pressure", pm},
                {"manifold_temperature", tm},
                {"air_mass_flow", eta * e.DisplacedVolume() * rpm * pm / (120.0 * e.gas_constant * tm)}};
      points.push_back(p);
    }
  }
  return points;
}

const ParameterSet& BundledFit() {
  return testing::BundledFitAll();
}

BandNoise NoiseOf(const FitResult& fit) {
  return {fit.stats.s2, static_cast<double>(fit.stats.n) - static_cast<double>(fit.stats.k),
          fit.stats.relative};
}

TEST(Bands, VolumetricEfficiencyBandsCoverTheTruthAndNewMeasurements) {
  // Pointwise coverage over 150 replicas x 2 pressures x 21 speeds. Measured: confidence
  // 95.4 %, prediction 95.1 %.
  constexpr int kReplicas = 150;
  std::mt19937_64 rng(7100);
  std::normal_distribution<double> noise(0.0, kNoise);
  int inside_confidence = 0, inside_prediction = 0, total = 0;
  BandRequest request;
  request.speed_low = 1000 * kRpm;
  request.speed_high = 6000 * kRpm;
  request.pressures = {40e3, 80e3};
  request.samples = 21;
  for (int r = 0; r < kReplicas; ++r) {
    SlotFitRequest fit_request;
    fit_request.slot = "ve";
    fit_request.form = "ve.hendricks_linear";
    const FitResult fit = FitSlot(VePoints(&rng), synth::ReferenceEngineSpec(), fit_request);
    ASSERT_TRUE(fit.converged());
    ParameterSet set = BundledFit();
    set.engine = synth::ReferenceEngineSpec();
    set.slots["ve"] = ToSlotParameters(fit);
    request.noise["ve"] = NoiseOf(fit);
    const std::vector<BandFigure> figures = SubModelBands(set, request);
    const auto ve = std::find_if(figures.begin(), figures.end(),
                                 [](const BandFigure& f) { return f.name == "band_ve"; });
    ASSERT_NE(ve, figures.end());
    ASSERT_EQ(ve->curves.size(), 2u);
    for (size_t c = 0; c < 2; ++c) {
      const BandCurve& curve = ve->curves[c];
      ASSERT_EQ(curve.prediction.size(), curve.x.size());
      for (size_t i = 0; i < curve.x.size(); ++i) {
        const double truth = TruthEtaV(curve.x[i] * kRpm, request.pressures[c]);
        const double measured = truth + noise(rng);
        inside_confidence += std::abs(truth - curve.y[i]) <= curve.confidence[i] ? 1 : 0;
        inside_prediction += std::abs(measured - curve.y[i]) <= curve.prediction[i] ? 1 : 0;
        ++total;
      }
    }
  }
  const double confidence = 100.0 * inside_confidence / total;
  const double prediction = 100.0 * inside_prediction / total;
  std::printf("coverage: confidence %.1f %%, prediction %.1f %%\n", confidence, prediction);
  EXPECT_GE(confidence, 92.0);
  EXPECT_LE(confidence, 98.0);
  EXPECT_GE(prediction, 93.0);
  EXPECT_LE(prediction, 97.0);
}

TEST(Bands, ConfidenceBandsAgreeWithMonteCarloOnTheBundledFit) {
  const ParameterSet& set = BundledFit();
  BandRequest request;
  request.speed_low = 1500 * kRpm;
  request.speed_high = 5500 * kRpm;
  request.pressures = {50e3, 80e3};
  request.samples = 9;
  const std::vector<BandFigure> figures = SubModelBands(set, request);
  // Without noise entries the bands are at the normal quantile.
  const double z = 1.959963984540054;
  std::vector<double> delta;
  std::vector<std::string> names;
  for (const BandFigure& f : figures) {
    if (f.name != "band_throttle_g" && f.name != "band_throttle_f" && f.name != "band_ve" &&
        f.name != "band_thermal") {
      continue;
    }
    names.push_back(f.name);
    for (const BandCurve& c : f.curves) {
      for (double h : c.confidence) delta.push_back(h / z);
    }
  }
  ASSERT_EQ(names.size(), 4u);
  // The same values in double, drawn 4000 times from the slots' covariances.
  const std::vector<double> mc = MonteCarloStd(
      set,
      [&](const Mvem& m) {
        std::vector<double> y;
        const Constants& c = m.constants();
        const ThrottleSubmodel& t = m.throttle();
        double sig[kSimSignals] = {};
        sig[static_cast<int>(SimSignal::kAmbientPressure)] = t.reference_pressure;
        sig[static_cast<int>(SimSignal::kThrottleInletPressure)] = t.reference_pressure;
        sig[static_cast<int>(SimSignal::kAmbientTemperature)] = t.reference_temperature;
        sig[static_cast<int>(SimSignal::kThrottleInletTemperature)] = t.reference_temperature;
        sig[static_cast<int>(SimSignal::kExhaustPressure)] = t.reference_pressure;
        for (int i = 0; i < 9; ++i) {
          sig[static_cast<int>(SimSignal::kThrottleAngle)] =
              c.closed_angle + (c.open_angle - c.closed_angle) * i / 8.0;
          y.push_back(t.max_flow * t.g(c, sig));
        }
        sig[static_cast<int>(SimSignal::kThrottleAngle)] = c.open_angle;
        for (int i = 0; i < 9; ++i) {
          sig[static_cast<int>(SimSignal::kPressureRatio)] = i / 8.0;
          sig[static_cast<int>(SimSignal::kManifoldPressure)] = i / 8.0 * t.reference_pressure;
          y.push_back(t.f(c, sig));
        }
        for (auto member : {&MvemSignals<double>::eta_v, &MvemSignals<double>::eta_i}) {
          for (double pm : request.pressures) {
            for (int i = 0; i < 9; ++i) {
              const double w = request.speed_low + (request.speed_high - request.speed_low) * i / 8.0;
              MvemInputs u;
              u.ambient_pressure = m.engine().ambient_pressure;
              u.ambient_temperature = m.engine().ambient_temperature;
              u.throttle_override = c.open_angle;
              u.spark_mbt = true;
              SimState x = m.InitialState(w, u);
              x[kPm] = pm;
              SimState dx;
              MvemSignals<double> s;
              m.CalcTimeDerivatives(x.data(), u, dx.data(), &s);
              y.push_back(s.*member);
            }
          }
        }
        return y;
      },
      4000, 20261220);
  ASSERT_EQ(mc.size(), delta.size());
  // Measured: g 0.98-1.10 (M_thr g is bilinear in M_thr and g's coefficients), eta_v and eta_i
  // 0.97-1.04. f is left out: its p1 sits at its bound with a standard error of 1.3 and a
  // correlation of -0.9999 with p2, where the linearisation is 0-7 % of the spread of draws
  // that leave the bounds; the figure says so (the test below).
  for (size_t i = 0; i < mc.size(); ++i) {
    if (i >= 9 && i < 18) continue;  // f
    EXPECT_NEAR(delta[i] / mc[i], 1.0, i < 9 ? 0.12 : 0.06) << "value " << i;
  }
  const auto f = std::find_if(figures.begin(), figures.end(),
                              [](const BandFigure& b) { return b.name == "band_throttle_f"; });
  ASSERT_NE(f, figures.end());
  bool noted = false;
  for (const std::string& n : f->notes) noted |= n.find("throttle: p1 at a bound") != std::string::npos;
  EXPECT_TRUE(noted) << "f's figure names p1 at its bound";
}

TEST(Bands, StdMapIsSmallestWhereTheDataAre) {
  // A ve fit on points at Pm 30-90 kPa: the standard deviation of eta_v at 20 kPa (outside
  // the data) exceeds that at 60 kPa, at every speed.
  std::mt19937_64 rng(7099);
  SlotFitRequest fit_request;
  fit_request.slot = "ve";
  fit_request.form = "ve.hendricks_linear";
  ParameterSet set = BundledFit();
  set.engine = synth::ReferenceEngineSpec();
  set.slots["ve"] = ToSlotParameters(FitSlot(VePoints(&rng), set.engine, fit_request));
  const std::vector<StdMap> maps = SubModelStdMaps(set, 1000 * kRpm, 6000 * kRpm, 20e3, 60e3, 5);
  ASSERT_FALSE(maps.empty());
  const StdMap& ve = maps.front();
  ASSERT_EQ(ve.slot, "ve");
  ASSERT_EQ(ve.std.size(), 25u);
  for (size_t s = 0; s < 5; ++s) EXPECT_GT(ve.std[s * 5], ve.std[s * 5 + 4]) << s;
}

TEST(Bands, ALossesFitAloneBandsItsOwnCurve) {
  // The bundled motoring points fitted as a losses slot, alone in a parameter set (as `fit
  // friction --report` has it): the band's curve at each point's speed and Pm is the fit's own
  // prediction there (to 1 %: the curve's air flow is the fitted VE's, the point's the
  // measured one), and its confidence band has a width (the slot's
  // covariance reaches it; a thermal placeholder with its own losses once shadowed the slot,
  // drawing the default losses with a band of zero width).
  const EngineSpec engine = LoadDataset(kDataset).engine;
  ReadOptions read;
  read.engine = &engine;
  const std::vector<OperatingPoint> points =
      SlotPointsFromLogs("friction", {ReadDynoLog(kDataset + "/motoring.csv", read)});
  ASSERT_GT(points.size(), 5u);
  SlotFitRequest request;
  request.slot = "losses";
  const FitResult fit = FitSlot(points, engine, request);
  ASSERT_TRUE(fit.converged());
  ParameterSet set;
  set.engine = engine;
  set.slots["losses"] = ToSlotParameters(fit);
  // The gas-exchange pumping reads the engine's air flow: from the bundled VE fit.
  set.slots["ve"] = BundledFit().slots.at("ve");
  const SlotProblem problem = BuildSlotProblem(points, engine, request);
  for (size_t i = 0; i < points.size(); i += 4) {
    BandRequest r;
    r.speed_low = r.speed_high = points[i].mean.at("engine_speed");
    r.pressures = {points[i].mean.at("manifold_pressure")};
    r.samples = 2;
    r.noise["losses"] = NoiseOf(fit);
    const std::vector<BandFigure> figures = SubModelBands(set, r);
    const auto losses = std::find_if(figures.begin(), figures.end(),
                                     [](const BandFigure& f) { return f.name == "band_losses"; });
    ASSERT_NE(losses, figures.end());
    const BandCurve& c = losses->curves.at(0);
    const double predicted = problem.model->observed(i) - fit.residuals[i];
    EXPECT_NEAR(c.y[0] * 1e3, predicted, 1e-2 * std::abs(predicted)) << i;
    EXPECT_GT(c.confidence[0], 0.0) << i;
    EXPECT_GT(c.prediction[0], c.confidence[0]) << i;
  }
}

}  // namespace
}  // namespace mvemcal
