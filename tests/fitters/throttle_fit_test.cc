// The throttle slot fitter: parameter recovery from synthetic points with known truth
// (normalised cos^3 g x Crossley-Cook f, 1 % noise, std::mt19937 seed 31, and 200 replicas
// for interval coverage), the fast QR path against the iterative one, the rank-deficient
// M_thr x unnormalised-g case named, and the fit on the bundled sweep.

#include "fitters/slots/throttle_fit.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "common/test_util.h"
#include "data/dynolog/log_uses.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"
#include "model/expression/expression_form.h"
#include "model/forms/pressure_ratio.h"
#include "model/forms/registry.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Near;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A monotone normalised cos^3 g: 1 - cos written as a cubic plus a small cubic term, g(90) = 1.
const std::vector<double> kTruthG = {1.0, -1.3, 0.4, -0.1};
constexpr double kTruthM = 0.128;

ThrottlePoints Synthetic(uint64_t seed, double noise, size_t per_speed = 84,
                         const std::string& f_form = "f.crossley_cook",
                         const std::vector<double>& f_params = {}) {
  const Constants c;
  const FormInfo* g = FindForm("g.cos3");
  const FormInfo* f = FindForm(f_form);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> pr(0.1, 0.98);
  ThrottlePoints points;
  for (int s = 0; s < 4; ++s) {
    for (size_t k = 0; k < per_speed; ++k) {
      const double angle =
          (7.0 + 83.0 * static_cast<double>(k) / static_cast<double>(per_speed - 1)) * kDeg;
      const double r = pr(rng);
      const double m = kTruthM * g->Evaluate1(c, kTruthG, {angle}) * f->Evaluate1(c, f_params, {r});
      points.angle.push_back(angle);
      points.pressure_ratio.push_back(r);
      points.ambient_factor.push_back(1.0);
      points.flow.push_back(m * (1.0 + noise * n01(rng)) + 1e-5 * noise * n01(rng));
    }
  }
  return points;
}

TEST(ThrottleFit, RecoversKnownTruthWithNormalisedG) {
  const ThrottlePoints points = Synthetic(31, 0.01);
  const FitResult fit = FitThrottle(points, Constants{}, {});
  ASSERT_TRUE(fit.converged());
  EXPECT_EQ(fit.params[0].name, "M_thr");
  EXPECT_NEAR(fit.params[0].value, kTruthM, 3 * fit.params[0].std_error);
  for (size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(fit.params[1 + j].value, kTruthG[j], 3 * fit.params[1 + j].std_error + 1e-9) << j;
  }
  // g(open) = 1: cos(90 deg) = 0, so phi14 = 1.
  EXPECT_TRUE(Near(fit.params[1].value, 1.0, 1e-12));
}

TEST(ThrottleFit, FastPathEqualsTheIterativeFit) {
  const ThrottlePoints points = Synthetic(32, 0.01);
  ThrottleFitOptions slow;
  slow.fast_path = false;
  const FitResult a = FitThrottle(points, Constants{}, {});
  const FitResult b = FitThrottle(points, Constants{}, slow);
  for (size_t j = 0; j < a.params.size(); ++j) {
    EXPECT_TRUE(Near(a.params[j].value, b.params[j].value, 1e-6, 1e-9)) << a.params[j].name;
    EXPECT_TRUE(Near(a.params[j].std_error, b.params[j].std_error, 1e-4, 1e-12))
        << a.params[j].name;
  }
  // The fast path sums the normal equations (RSS = y'y - 2a'X'y + a'X'Xa): ~1e-8 relative.
  EXPECT_TRUE(Near(a.stats.rss, b.stats.rss, 1e-7));
}

// Points above the informative pressure ratio are left out of the fast path's sums whether
// its blocks are read in place or gathered: 60 000 points (both threads, blocks of 512) with
// every 7th of the first half moved to Pm/P0 = 0.99 fit as the points that remain, and as
// the iterative fit does.
TEST(ThrottleFit, FastPathLeavesOutTheWideOpenPointsInEveryBlock) {
  ThrottlePoints all = Synthetic(34, 0.01, 15000);
  ThrottlePoints kept;
  for (size_t i = 0; i < all.size(); ++i) {
    if (i % 7 == 3 && i < 30000) {
      all.pressure_ratio[i] = 0.99;  // the first half only: some blocks stay whole
      continue;
    }
    kept.angle.push_back(all.angle[i]);
    kept.pressure_ratio.push_back(all.pressure_ratio[i]);
    kept.ambient_factor.push_back(all.ambient_factor[i]);
    kept.flow.push_back(all.flow[i]);
  }
  ASSERT_EQ(all.size(), 60000u);
  ThrottleFitOptions at98;  // the cut is given: its choice is pressure_cut_test's
  at98.max_pressure_ratio = 0.98;
  const FitResult a = FitThrottle(all, Constants{}, at98);
  const FitResult b = FitThrottle(kept, Constants{}, at98);
  ThrottleFitOptions slow = at98;
  slow.fast_path = false;
  const FitResult c = FitThrottle(all, Constants{}, slow);
  EXPECT_EQ(a.stats.n, kept.size());
  for (size_t j = 0; j < a.params.size(); ++j) {
    // Other block boundaries round the normal equations differently (cos^3's basis is
    // ill-conditioned, ~1e6): 1e-8; one wide-open point let in moves them by ~1e-4.
    EXPECT_TRUE(Near(a.params[j].value, b.params[j].value, 1e-8, 1e-12)) << a.params[j].name;
    EXPECT_TRUE(Near(a.params[j].value, c.params[j].value, 1e-6, 1e-9)) << a.params[j].name;
  }
}

// A linear g with a parametrised f is separable: variable projection over f's parameters
// (then the joint problem from its optimum) reaches the joint fit's optimum and statistics,
// for cos^3 x Cho-Hedrick (k = 6) and cos^3 x Hendricks (p1 0.5, p2 2.6).
TEST(ThrottleFit, VariableProjectionEqualsTheJointFit) {
  for (const auto& [form, params] : std::vector<std::pair<std::string, std::vector<double>>>{
           {"f.cho_hedrick", {6.0}}, {"f.hendricks", {0.50, 2.6}}}) {
    const ThrottlePoints points = Synthetic(35, 0.01, 84, form, params);
    ThrottleFitOptions o;
    o.f_form = form;
    o.max_pressure_ratio = 0.98;  // one cut for both paths: its choice is pressure_cut_test's
    ThrottleFitOptions joint = o;
    joint.fast_path = false;
    const FitResult a = FitThrottle(points, Constants{}, o);
    const FitResult b = FitThrottle(points, Constants{}, joint);
    ASSERT_TRUE(a.converged()) << form;
    EXPECT_LE(a.stats.rss, b.stats.rss * (1.0 + 1e-9)) << form;
    for (size_t j = 0; j < a.params.size(); ++j) {
      EXPECT_TRUE(Near(a.params[j].value, b.params[j].value, 1e-6, 1e-9))
          << form << " " << a.params[j].name;
      EXPECT_TRUE(Near(a.params[j].std_error, b.params[j].std_error, 1e-4, 1e-12))
          << form << " " << a.params[j].name;
    }
  }
}

// Relative flow errors weighed by the measured flow favour the points measured low, which
// biases the fit; weighed by the fit's own flow (one refit) they do not. Over
// 150 replicas (seeds 3000..3149) of 3 % noise with 2 % of the points read 25 % low or high
// (as many of each), the mean error of the fitted flow at 30 deg and Pm/P0 = 0.5 against
// the truth is within 0.1 % and a third or less of the measured weights' (measured: +0.004 %
// against +0.43 %).
TEST(ThrottleFit, ModelWeightsRemoveTheMeasuredWeightsBias) {
  const Constants c;
  ThrottleFitOptions measured;
  measured.max_pressure_ratio = 0.95;
  measured.model_weights = false;
  ThrottleFitOptions model = measured;
  model.model_weights = true;
  ThrottlePoints at;
  at.angle = {30 * kDeg};
  at.pressure_ratio = {0.5};
  at.ambient_factor = {1.0};
  at.flow = {0.0};
  const double truth = kTruthM * FindForm("g.cos3")->Evaluate1(c, kTruthG, {30 * kDeg}) *
                       FindForm("f.crossley_cook")->Evaluate1(c, {}, {0.5});
  double bias_measured = 0.0, bias_model = 0.0;
  constexpr int kReplicas = 150;
  for (int r = 0; r < kReplicas; ++r) {
    ThrottlePoints points = Synthetic(3000 + r, 0.03, 50);
    for (size_t i = 0; i < points.size(); i += 50) points.flow[i] *= i % 100 == 0 ? 0.75 : 1.25;
    auto error = [&](const ThrottleFitOptions& o) {
      const FitResult fit = FitThrottle(points, c, o);
      std::vector<double> values;
      for (const ParameterEstimate& p : fit.params) values.push_back(p.value);
      return PredictThrottle(at, c, o, values)[0] / truth - 1.0;
    };
    bias_measured += error(measured) / kReplicas;
    bias_model += error(model) / kReplicas;
  }
  EXPECT_LT(std::abs(bias_model), 1e-3) << bias_model;
  EXPECT_LT(std::abs(bias_model), std::abs(bias_measured) / 3) << bias_model << " vs " << bias_measured;
}

TEST(ThrottleFit, IntervalsCoverTheTruth) {
  // 200 seeded replicas (seeds 1000..1199): the 95 % intervals of M_thr and of g's free
  // coefficients phi15-phi17 (phi14 = 1 is fixed by g(open) = 1, cos(90 deg) = 0) contain
  // the truth between 90 % and 99 % of the time.
  int covered[4] = {};
  const int replicas = 200;
  for (int r = 0; r < replicas; ++r) {
    const FitResult fit = FitThrottle(Synthetic(1000 + r, 0.01, 30), Constants{}, {});
    const double truth[4] = {kTruthM, kTruthG[1], kTruthG[2], kTruthG[3]};
    for (size_t j = 0; j < 4; ++j) {
      const ParameterEstimate& p = fit.params[j == 0 ? 0 : j + 1];
      if (p.ci_low <= truth[j] && truth[j] <= p.ci_high) ++covered[j];
    }
  }
  for (int j = 0; j < 4; ++j) {
    EXPECT_GE(covered[j], 180) << j;
    EXPECT_LE(covered[j], 198) << j;
  }
}

// The pressure slot: f's own parameters through the joint (iterative) throttle fit. Cho and
// Hedrick's f = 1 - exp(k (pr - 1)) with k = 6 (not its default 9), cos^3 g, 1 % noise; over
// 200 replicas (seeds 1200..1399) the 95 % intervals of k and M_thr hold the truth 90-99 %.
TEST(ThrottleFit, PressureFormIntervalsCoverTheTruth) {
  int covered_k = 0, covered_m = 0, converged = 0;
  ThrottleFitOptions o;
  o.f_form = "f.cho_hedrick";
  for (int r = 0; r < 200; ++r) {
    const FitResult fit =
        FitThrottle(Synthetic(1200 + r, 0.01, 30, "f.cho_hedrick", {6.0}), Constants{}, o);
    converged += fit.converged() ? 1 : 0;
    const ParameterEstimate& k = fit.params.back();
    ASSERT_EQ(k.name, "k");
    covered_k += k.ci_low <= 6.0 && 6.0 <= k.ci_high ? 1 : 0;
    covered_m += fit.params[0].ci_low <= kTruthM && kTruthM <= fit.params[0].ci_high ? 1 : 0;
  }
  EXPECT_GE(converged, 195);
  EXPECT_GE(covered_k, 180);
  EXPECT_LE(covered_k, 198);
  EXPECT_GE(covered_m, 180);
  EXPECT_LE(covered_m, 198);
}

TEST(ThrottleFit, UnnormalisedPolynomialGIsRankDeficientAndNamed) {
  ThrottleFitOptions o;
  o.normalise = false;
  const FitResult fit = FitThrottle(Synthetic(33, 0.01), Constants{}, o);
  bool named = false;
  for (const std::string& w : fit.warnings) {
    named |= w.find("rank deficient") != std::string::npos &&
             w.find("M_thr") != std::string::npos && w.find("phi14") != std::string::npos;
  }
  EXPECT_TRUE(named);
  EXPECT_TRUE(std::isnan(fit.params[0].std_error));
}

TEST(ThrottleFit, NonlinearFormsAndTheBundledSweep) {
  const EngineSpec engine = LoadEngineSpec(std::string(MVEMCAL_TEST_DATA_DIR) +
                                           "/../datasets/reference-engine/engine.json");
  ReadOptions read;
  read.engine = &engine;
  const DynoLog sweep = ReadDynoLog(
      std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine/throttle_sweep.csv",
      read);
  const ThrottlePoints points =
      ThrottlePointsFromLogs({sweep}, engine.ambient_pressure, engine.ambient_temperature, {});
  EXPECT_EQ(points.size(), 336u);
  for (const char* g : {"g.cos3", "g.hendricks_cos2", "g.cho_hedrick", "g.one_minus_cos"}) {
    for (const char* f : {"f.crossley_cook", "f.isentropic", "f.hendricks"}) {
      ThrottleFitOptions o;
      o.g_form = g;
      o.f_form = f;
      const FitResult fit = FitThrottle(points, engine.FormConstants(), o);
      // The truth is no g x f product (physical area, angle-dependent C_d), and the points
      // near Pm = P0 are left out, so M_thr is an extrapolation for the polynomials: a fit
      // that describes the data (relative RMSE under 4 %: the sweep's noise is 0.3 %, these
      // forms' misfit 2-3 %) with a positive M_thr is asserted, converged
      // or said not to be (every unconverged fit carries the solver's warning). Hendricks' f
      // has a kink at its critical ratio, where the joint problem can creep without
      // converging; the fit then says so (and `fit` exits 3)
      // rather than fall back to a "converged" fit 20 times worse, as it once did (RSS 1.0
      // against 0.047 for g.cos3 x f.hendricks).
      const std::string what = std::string(g) + " x " + f + ": " + fit.solver_summary;
      if (std::string(f) != "f.hendricks") {
        EXPECT_TRUE(fit.converged()) << what;
      }
      EXPECT_GT(fit.params[0].value, 0.0) << what;
      // Relative residuals; 1 - cos(phi) has no shape parameter to follow the truth's area
      // and C_d (18-27 %).
      EXPECT_LT(fit.stats.rmse, std::string(g) == "g.one_minus_cos" ? 0.3 : 0.04) << what;
      std::printf("%s x %s: rmse %.4f %s\n", g, f, fit.stats.rmse,
                  fit.converged() ? "converged" : "not converged");
    }
  }
}

TEST(ThrottleFit, PhysicalFormRecoversTheDischargeCoefficient) {
  // m = 0.7 * A_moskwa(phi) * P0/sqrt(R T0) * Psi(pr) with 1 % noise (seed 35).
  const Constants c;
  std::mt19937 rng(35);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::uniform_real_distribution<double> pr(0.1, 0.97);
  ThrottlePoints points;
  points.reference_pressure = 1e5;
  points.reference_temperature = 300.0;
  const FormInfo* area = FindForm("area.moskwa");
  for (int k = 0; k < 200; ++k) {
    const double angle = (10.0 + 75.0 * k / 199.0) * kDeg;
    const double r = pr(rng);
    const double a = area->Evaluate1(c, {}, {angle});
    points.angle.push_back(angle);
    points.pressure_ratio.push_back(r);
    points.ambient_factor.push_back(1.0);
    points.flow.push_back(OrificeMassFlow(0.7 * a, 1e5, 300.0, r * 1e5, c.gamma, c.gas_constant) *
                          (1.0 + noise(rng)));
  }
  ThrottleFitOptions o;
  o.physical = true;
  o.cd_form = "cd.constant";
  o.area_form = "area.moskwa";
  const FitResult fit = FitThrottle(points, c, o);
  ASSERT_TRUE(fit.converged());
  EXPECT_EQ(fit.form_id, "cd.constant*area.moskwa");
  EXPECT_NEAR(fit.params[0].value, 0.7, 3 * fit.params[0].std_error);
  EXPECT_LT(fit.params[0].std_error, 0.002);
}

TEST(ThrottleFit, UserExpressionFormEqualsTheBuiltInForm) {
  // "g = 1 - a*cos(phi) + b*cos(phi)^2" is eq 4.15 written by hand: same fit, same errors.
  const ThrottlePoints points = Synthetic(34, 0.01);
  ThrottleFitOptions builtin;
  builtin.g_form = "g.hendricks_cos2";
  ThrottleFitOptions user;
  user.g_custom = MakeExpressionForm("g = 1 - a*cos(phi) + b*cos(phi)^2", Slot::kThrottleAngle,
                                     {{"a", 1.4073}, {"b", 0.4087}});
  const FitResult x = FitThrottle(points, Constants{}, builtin);
  const FitResult y = FitThrottle(points, Constants{}, user);
  ASSERT_EQ(x.params.size(), y.params.size());
  for (size_t j = 0; j < x.params.size(); ++j) {
    EXPECT_TRUE(Near(x.params[j].value, y.params[j].value, 1e-7)) << j;
    EXPECT_TRUE(Near(x.params[j].std_error, y.params[j].std_error, 1e-5)) << j;
  }
  EXPECT_THROW(MakeExpressionForm("h = phi", Slot::kThrottleAngle, {}), InputError);
  EXPECT_THROW(MakeExpressionForm("g = a*phi", Slot::kThrottleAngle, {{"zz", 1.0}}), InputError);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// A boosted engine's throttle sweep (synthetic, no noise): the throttle inlet at 100-200 kPa
// (after the compressor), Pm up to 1.9 x the 100 kPa ambient, the flow from the truth
// M_thr g(phi) f(Pm/P_in) with the inlet state as upstream. With throttle_inlet_pressure and
// throttle_inlet_temperature logged the fit recovers the truth; without them the log warns.
TEST(ThrottleFit, BoostedEngineTakesTheThrottleInletAsUpstream) {
  const Constants c;
  const FormInfo* g = FindForm("g.cos3");
  const FormInfo* f = FindForm("f.crossley_cook");
  const std::string path = ::testing::TempDir() + "boosted_throttle.csv";
  {
    std::FILE* out = std::fopen(path.c_str(), "w");
    ASSERT_NE(out, nullptr);
    std::fprintf(out,
                 "throttle_angle[deg],manifold_pressure[kPa],air_mass_flow[kg/s],"
                 "ambient_pressure[kPa],ambient_temperature[K],throttle_inlet_pressure[kPa],"
                 "throttle_inlet_temperature[K]\n");
    for (int k = 0; k < 60; ++k) {
      const double angle_deg = 8.0 + 80.0 * k / 59.0;
      const double p_in = 100.0 + 100.0 * (k % 6) / 5.0;  // kPa
      const double t_in = 300.0 + 30.0 * (k % 6) / 5.0;   // K, after the intercooler
      const double pr = 0.2 + 0.75 * ((k * 7) % 11) / 10.0;
      const double factor = p_in / 100.0 * std::sqrt(300.0 / t_in);
      const double m = kTruthM * g->Evaluate1(c, kTruthG, {angle_deg * kDeg}) *
                       f->Evaluate1(c, {}, {pr}) * factor;
      std::fprintf(out, "%.10g,%.10g,%.10g,100,300,%.10g,%.10g\n", angle_deg, pr * p_in, m, p_in,
                   t_in);
    }
    std::fclose(out);
  }
  const DynoLog log = ReadDynoLog(path, {});
  EXPECT_GT(log.at("manifold_pressure").back(), 0.0);
  EXPECT_EQ(BoostWarning(log), "");  // the inlet pressure is logged
  const ThrottlePoints points = ThrottlePointsFromLogs({log}, 100e3, 300.0, {});
  ASSERT_EQ(points.size(), 60u);
  double highest_pm_over_ambient = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_LE(points.pressure_ratio[i], 0.95 + 1e-9);  // Pm / P_in, not Pm / P_ambient
    highest_pm_over_ambient =
        std::max(highest_pm_over_ambient, log.at("manifold_pressure")[i] / 100e3);
  }
  EXPECT_GT(highest_pm_over_ambient, 1.8);
  const FitResult fit = FitThrottle(points, c, {});
  ASSERT_TRUE(fit.converged());
  EXPECT_TRUE(Near(fit.params[0].value, kTruthM, 1e-6)) << fit.params[0].value;

  // The same log without the inlet columns: the manifold pressure above ambient is named.
  DynoLog ambient_only = log;
  ambient_only.values.erase("throttle_inlet_pressure");
  ambient_only.values.erase("throttle_inlet_temperature");
  const std::string warning = BoostWarning(ambient_only);
  EXPECT_NE(warning.find("above 1.05 x ambient"), std::string::npos) << warning;
  EXPECT_NE(warning.find("throttle_inlet_pressure"), std::string::npos) << warning;
  std::remove(path.c_str());
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// Outlier diagnostics of the iterative fits. The leverages are the diagonal of a projection:
// each in [0, 1], summing to the number of parameters. On clean synthetic points (1 % noise,
// seed 31) nothing is flagged; on the bundled sweep the +8 % outlier planted in data row 204
// (file line 207) is flagged, and at most one other point. (The other planted outlier, data
// row 58, lies at Pm/P0 = 0.999, outside the throttle fit's points.)
TEST(ThrottleFit, OutlierDiagnosticsFlagThePlantedPointAndLittleElse) {
  ThrottleFitOptions o;
  o.f_form = "f.hendricks";  // f with free parameters: the joint, iterative path
  const FitResult clean = FitThrottle(Synthetic(31, 0.01), Constants{}, o);
  ASSERT_FALSE(clean.points.empty());
  double trace = 0.0;
  for (double h : clean.points.leverage) {
    EXPECT_GE(h, -1e-12);
    EXPECT_LE(h, 1.0 + 1e-12);
    trace += h;
  }
  EXPECT_NEAR(trace, static_cast<double>(clean.stats.k), 1e-8);
  EXPECT_TRUE(clean.points.flagged.empty());

  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const EngineSpec engine = LoadEngineSpec(dataset + "/engine.json");
  ReadOptions read;
  read.engine = &engine;
  const ThrottlePoints sweep =
      ThrottlePointsFromLogs({ReadDynoLog(dataset + "/throttle_sweep.csv", read)},
                             engine.ambient_pressure, engine.ambient_temperature, {});
  ThrottleFitOptions chosen;
  chosen.g_form = "g.poly3";  // the run's choice
  chosen.f_form = "f.hendricks";
  chosen.max_pressure_ratio = 0.98;  // the planted points are fitted (the chosen cut may not)
  const FitResult fit = FitThrottle(sweep, engine.FormConstants(), chosen);
  ASSERT_FALSE(fit.points.empty());
  std::string warning;
  for (const std::string& w : fit.warnings) {
    if (w.find("studentized") != std::string::npos) warning = w;
  }
  EXPECT_NE(warning.find("throttle_sweep.csv:207 (+"), std::string::npos) << warning;
  EXPECT_GE(fit.points.flagged.size(), 1u);
  EXPECT_LE(fit.points.flagged.size(), 2u) << warning;
}

// The streamed direct solve (path 2) never stores its rows, so its diagnostics come from a
// second pass: they equal those of the iterative joint fit of the same model (path 4).
TEST(ThrottleFit, StreamedDiagnosticsEqualTheIterativeFits) {
  const ThrottlePoints points = Synthetic(32, 0.01);
  ThrottleFitOptions direct;  // g.cos3 x f.crossley_cook: the streamed solve
  ThrottleFitOptions joint = direct;
  joint.fast_path = false;
  const FitResult a = FitThrottle(points, Constants{}, direct);
  const FitResult b = FitThrottle(points, Constants{}, joint);
  ASSERT_EQ(a.iterations, 0);
  ASSERT_GT(b.iterations, 0);
  ASSERT_EQ(a.points.leverage.size(), points.size());
  ASSERT_EQ(b.points.leverage.size(), points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(a.points.leverage[i], b.points.leverage[i], 1e-7) << i;
    EXPECT_NEAR(a.points.studentized[i], b.points.studentized[i], 1e-5) << i;
  }
  EXPECT_EQ(a.points.flagged, b.points.flagged);
  // Large enough for two threads, with points left out (above the cut) in the first half
  // only, so the second thread's rows start past them.
  ThrottlePoints big = Synthetic(35, 0.01, 15000);
  ASSERT_GE(big.size(), 50000u);
  for (size_t i = 0; i < big.size() / 2; i += 7) big.pressure_ratio[i] = 0.995;
  const FitResult c = FitThrottle(big, Constants{}, direct);
  const FitResult d = FitThrottle(big, Constants{}, joint);
  ASSERT_EQ(c.points.leverage.size(), d.points.leverage.size());
  ASSERT_LT(c.points.leverage.size(), big.size());
  for (size_t i = 0; i < c.points.leverage.size(); i += 97) {
    ASSERT_NEAR(c.points.leverage[i], d.points.leverage[i], 1e-8) << i;
    ASSERT_NEAR(c.points.studentized[i], d.points.studentized[i], 1e-5) << i;
  }
}

// g is normalised at the open angle; data that stop at 47 deg (the turbocharged map of
// issue 13) leave it unidentified, and the fit says so. The full sweep does not.
TEST(ThrottleFit, ANormalisationBeyondTheDataIsWarnedAbout) {
  const ThrottlePoints all = Synthetic(33, 0.01);
  std::vector<size_t> below;
  for (size_t i = 0; i < all.size(); ++i) {
    if (all.angle[i] <= 47.0 * 3.14159265358979323846 / 180.0) below.push_back(i);
  }
  ASSERT_GT(below.size(), 20u);
  auto warned = [](const FitResult& r) {
    return std::any_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
      return w.find("beyond the data (the widest fitted point is at") != std::string::npos;
    });
  };
  ThrottleFitOptions o;
  o.g_form = "g.poly3";
  EXPECT_TRUE(warned(FitThrottle(SubsetOf(all, below), Constants{}, o)));
  EXPECT_FALSE(warned(FitThrottle(all, Constants{}, o)));
}

// A position sensor without the throttle's geometry: the bundled sweep's angle rewritten as
// the position in % of its 7-90 deg travel, read with an engine.json without a throttle
// section, is fitted over the equivalent angle (0-90 deg). A cubic in the angle is a cubic
// in any affine function of it, so g.poly3 x f.hendricks fits the same flows as with the
// geometry: the same RSS and M_thr (g(open) = 1 at the same, wide-open point). The physical
// form, which needs the bore, is refused, and the warning says what the travel is.
TEST(ThrottleFit, PositionWithoutGeometryFitsTheSameFlowsAsTheAngle) {
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const EngineSpec with = LoadEngineSpec(dataset + "/engine.json");
  std::string engine_text = testing::ReadFile(dataset + "/engine.json");
  nlohmann::json j = nlohmann::json::parse(engine_text);
  j.erase("throttle");
  const EngineSpec without = ParseEngineSpec(j.dump(), "no_throttle_engine.json");
  EXPECT_FALSE(without.throttle.geometry_given);
  EXPECT_NE(NoThrottleGeometryWarning(without).find("0-90 deg"), std::string::npos);
  EXPECT_TRUE(NoThrottleGeometryWarning(with).empty());

  const std::string position = ::testing::TempDir() + "/throttle_position_sweep.csv";
  {
    std::ifstream in(dataset + "/throttle_sweep.csv");
    std::ofstream out(position);
    std::string line;
    const double closed = with.throttle.closed_angle * 180.0 / 3.14159265358979323846;
    const double open = with.throttle.open_angle * 180.0 / 3.14159265358979323846;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      const size_t a = line.find(','), b = line.find(',', a + 1);
      if (line.rfind("engine_speed", 0) == 0) {
        out << line.substr(0, a) << ",throttle_position[%]" << line.substr(b) << '\n';
        continue;
      }
      const double phi = std::stod(line.substr(a + 1, b - a - 1));
      out << line.substr(0, a) << ',' << fmt::format("{:.12g}", (phi - closed) / (open - closed) * 100)
          << line.substr(b) << '\n';
    }
  }
  ReadOptions r_with, r_without;
  r_with.engine = &with;
  r_without.engine = &without;
  const ThrottlePoints angle_points =
      ThrottlePointsFromLogs({ReadDynoLog(dataset + "/throttle_sweep.csv", r_with)},
                             with.ambient_pressure, with.ambient_temperature, {});
  const ThrottlePoints position_points = ThrottlePointsFromLogs(
      {ReadDynoLog(position, r_without)}, without.ambient_pressure, without.ambient_temperature, {});
  ThrottleFitOptions o;
  o.g_form = "g.poly3";
  o.f_form = "f.hendricks";
  o.max_pressure_ratio = 0.98;  // one cut for both
  const FitResult a = FitThrottle(angle_points, with.FormConstants(), o);
  const FitResult p = FitThrottle(position_points, without.FormConstants(), o);
  EXPECT_NEAR(p.stats.rss, a.stats.rss, 1e-6 * a.stats.rss);
  EXPECT_NEAR(p.params[0].value, a.params[0].value, 1e-5 * a.params[0].value);
  ThrottleFitOptions physical;
  physical.physical = true;
  physical.cd_form = "cd.constant";
  physical.area_form = "area.moskwa";
  EXPECT_THROW(FitThrottle(position_points, without.FormConstants(), physical), InputError);
}

}  // namespace
}  // namespace mvemcal
