// The fuel-film fit against a synthetic tip-in log from known Aquino parameters (tau = f1
// exp(-f2 Tm) = 0.82 s at 320 K, x = phi/60 deg - 0.05): throttle 10 -> 30 deg at 3 s, -> 12
// at 10 s, -> 25 at 16 s (0.1 s ramps), air flow lagging the throttle by 0.15 s, the
// injectors metering lambda 1 from the air (no film compensation), the film integrated in the
// test by its own RK4 at 1 ms on the exact inputs, lambda logged at 100 Hz with noise 0.003
// (synth::Random seeds 9000..9199). The fit holds f2 (one temperature), recovers f1, f3 and
// f4 within their intervals 90-99 % of the time over 200 replicas, and its RMSE is the noise.

#include "fitters/dynamic/fuel_film_fit.h"

#include <gtest/gtest.h>

#include <cmath>

#include "model/common/error.h"
#include "data/synth/reference_engine.h"

namespace mvemcal {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
// Not the forms' defaults (5e6 s, 46 deg, -0.106), so the fit starts away from the truth.
constexpr double kF1 = 3e6, kF2 = 0.0473, kF3 = 60.0, kF4 = -0.05, kTm = 320.0;

double AngleDeg(double t) {
  auto ramp = [](double t0, double a, double b, double tt) {
    return tt <= t0 ? a : tt >= t0 + 0.1 ? b : a + (b - a) * (tt - t0) / 0.1;
  };
  if (t < 10.0) return ramp(3.0, 10.0, 30.0, t);
  if (t < 16.0) return ramp(10.0, 30.0, 12.0, t);
  return ramp(16.0, 12.0, 25.0, t);
}

// The noiseless log: time, air, injected fuel, lambda, angle, Tm.
DynoLog TruthLog(const EngineSpec& e) {
  const double afr = e.fuel.stoichiometric_afr;
  const double tau = kF1 * std::exp(-kF2 * kTm);
  auto static_air = [](double t) { return 0.005 + 0.0008 * (AngleDeg(t) - 10.0); };
  // States: air (first-order lag 0.15 s) and film mass.
  double air = static_air(0.0);
  double wall0 = AngleDeg(0.0) / kF3 + kF4;
  double film = wall0 * tau * air / afr;
  DynoLog log;
  log.path = "synthetic tip-ins";
  const double h = 1e-3;
  for (int i = 0; i <= 20000; ++i) {
    const double t = i * h;
    if (i % 10 == 0) {
      const double fi = air / afr;
      const double wall = AngleDeg(t) / kF3 + kF4;
      const double fc = (1.0 - wall) * fi + film / tau;
      log.values["time"].push_back(t);
      log.values["air_mass_flow"].push_back(air);
      log.values["fuel_mass_flow"].push_back(fi);
      log.values["lambda"].push_back(air / (fc * afr));
      log.values["throttle_angle"].push_back(AngleDeg(t) * kDeg);
      log.values["manifold_temperature"].push_back(kTm);
      log.lines.push_back(i / 10 + 2);
    }
    auto f = [&](double tt, double a, double m, double* da, double* dm) {
      *da = (static_air(tt) - a) / 0.15;
      *dm = (AngleDeg(tt) / kF3 + kF4) * a / afr - m / tau;
    };
    double a1, m1, a2, m2, a3, m3, a4, m4;
    f(t, air, film, &a1, &m1);
    f(t + h / 2, air + h / 2 * a1, film + h / 2 * m1, &a2, &m2);
    f(t + h / 2, air + h / 2 * a2, film + h / 2 * m2, &a3, &m3);
    f(t + h, air + h * a3, film + h * m3, &a4, &m4);
    air += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    film += h / 6 * (m1 + 2 * m2 + 2 * m3 + m4);
  }
  return log;
}

TEST(FuelFilmFit, RecoversAquinoFromTipInsWithCoverage) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const DynoLog truth = TruthLog(e);
  // The model itself reproduces the noiseless lambda (its RK4 on sampled inputs).
  const std::vector<double> predicted =
      PredictFuelFilmLambda(truth, e, "fuel_film.aquino", {kF1, kF2, kF3, kF4});
  double worst = 0.0, lean = 0.0;
  for (size_t i = 0; i < predicted.size(); ++i) {
    worst = std::max(worst, std::abs(predicted[i] - truth.values.at("lambda")[i]));
    lean = std::max(lean, truth.values.at("lambda")[i]);
  }
  EXPECT_LT(worst, 2e-3);
  EXPECT_GT(lean, 1.05);  // the tip-in leans out: the log carries information

  int covered[3] = {}, converged = 0;
  const double want[3] = {kF1, kF3, kF4};
  for (int k = 0; k < 200; ++k) {
    synth::Random rng(9000 + static_cast<uint64_t>(k));
    DynoLog log = truth;
    for (double& v : log.values.at("lambda")) v += 0.003 * rng.Normal();
    const FitResult fit = FitFuelFilm(log, e);
    converged += fit.converged() ? 1 : 0;
    ASSERT_TRUE(fit.param("f2").fixed);
    const char* names[3] = {"f1", "f3", "f4"};
    for (int j = 0; j < 3; ++j) {
      const ParameterEstimate& p = fit.param(names[j]);
      covered[j] += p.ci_low <= want[j] && want[j] <= p.ci_high ? 1 : 0;
    }
    if (k == 0) {
      EXPECT_NEAR(fit.stats.rmse, 0.003, 0.0005);
      EXPECT_FALSE(fit.warnings.empty());
    }
  }
  EXPECT_GE(converged, 195);
  for (int j = 0; j < 3; ++j) {
    EXPECT_GE(covered[j], 180) << j;
    EXPECT_LE(covered[j], 198) << j;
  }
}

// An unknown parameter is the user's error; a log that lacks what the form needs is an
// outcome: not fitted, with why (the log named), and an InputError only at the boundary.
TEST(FuelFilmFit, UnknownParametersAreInputErrorsAndMissingColumnsAreNotFitted) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  DynoLog log = TruthLog(e);
  log.path = "film.csv";
  FuelFilmFitRequest bad;
  bad.fixed["f9"] = 1.0;
  EXPECT_THROW(FitFuelFilm(log, e, bad), InputError);
  log.values.erase("lambda");
  const FitResult no_lambda = FitFuelFilm(log, e);
  EXPECT_EQ(no_lambda.termination, FitTermination::kNotFitted);
  EXPECT_FALSE(no_lambda.converged());
  EXPECT_EQ(no_lambda.message, "film.csv: the fuel-film fit needs lambda in the log");
  EXPECT_TRUE(no_lambda.params.empty());
  try {
    no_lambda.ThrowIfNotFitted();
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file(), "film.csv");  // the log's own error, file and all
  }
  DynoLog hs = TruthLog(e);
  FuelFilmFitRequest r;
  r.form = "fuel_film.hendricks_sorenson";  // needs engine_speed and manifold_pressure
  const FitResult lacks = FitFuelFilm(hs, e, r);
  EXPECT_FALSE(lacks.fitted());
  EXPECT_NE(lacks.message.find("fuel_film.hendricks_sorenson needs"), std::string::npos)
      << lacks.message;
  EXPECT_NO_THROW(FitFuelFilm(TruthLog(e), e).ThrowIfNotFitted());
}

}  // namespace
}  // namespace mvemcal
