// Slot fits from operating points: recovery of known parameters from synthetic points
// (std::mt19937 seeds given per test), the robust loss against 2 % gross outliers, and the
// bundled engine's logs (truth in datasets/reference-engine/truth.json).

#include "fitters/slots/form_fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "model/common/error.h"
#include "data/dynolog/dyno_log.h"
#include "model/expression/expression_form.h"
#include "model/forms/registry.h"
#include "model/params/parameter_set.h"
#include "model/forms/thermal_efficiency.h"
#include "data/synth/reference_engine.h"

namespace mvemcal {
namespace {

constexpr double kRpm = 2.0 * 3.14159265358979323846 / 60.0;
const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

// Points whose air flow follows eta_v = e1 + e2 Pm + e3 n + e4 n^2 (Hendricks 4.40 with
// e = 0.80, 0.10, 0.02, -0.004) times speed-density, 0.5 % noise; `outliers` of them +30 %.
std::vector<OperatingPoint> VePoints(uint64_t seed, double outlier_fraction) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const FormInfo* ve = FindForm("ve.hendricks_linear");
  const std::vector<double> truth = {0.80, 0.10, 0.02, -0.004};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.005);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<OperatingPoint> points;
  for (int rpm = 1000; rpm <= 6000; rpm += 250) {
    for (int kpa = 25; kpa <= 100; kpa += 15) {
      OperatingPoint p;
      const double n = rpm * kRpm, pm = kpa * 1e3, tm = 305.0;
      const double eta = ve->Evaluate1(e.FormConstants(), truth, {n, pm});
      double flow = eta * e.DisplacedVolume() * rpm * pm / (120.0 * e.gas_constant * tm);
      flow *= 1.0 + noise(rng);
      if (u(rng) < outlier_fraction) flow *= 1.3;
      p.mean = {{"engine_speed", n},
                {"manifold_pressure", pm},
                {"manifold_temperature", tm},
                {"air_mass_flow", flow}};
      points.push_back(p);
    }
  }
  return points;
}

// A map's grid from its points: the logged speed levels and the logged Pm range.
std::vector<OperatingPoint> GridPoints(const std::vector<std::pair<double, double>>& rpm_kpa) {
  std::vector<OperatingPoint> out;
  for (const auto& [rpm, kpa] : rpm_kpa) {
    OperatingPoint p;
    p.mean["engine_speed"] = rpm * 2.0 * 3.14159265358979323846 / 60.0;
    p.mean["manifold_pressure"] = kpa * 1e3;
    out.push_back(p);
  }
  return out;
}

std::vector<double> Rpm(const std::vector<double>& rad_per_s) {
  std::vector<double> out;
  for (double w : rad_per_s) out.push_back(std::round(w * 60.0 / (2.0 * 3.14159265358979323846)));
  return out;
}

TEST(MapGrid, NodesAtTheLoggedSpeedsAcrossTheLoggedPressures) {
  // Two points 8 rpm apart are one level (its mean, to 10 rpm); 3500 rpm gets its own nodes;
  // Pm runs from the lowest (6.2 -> 6 kPa) to the highest logged (100), 8 steps of 11.75.
  const MapGrid g = MapGridOf(
      GridPoints({{1000, 40}, {1008, 100}, {2000, 6.2}, {3500, 50}, {3500, 99.6}, {6000, 30}}));
  EXPECT_EQ(Rpm(g.speed), (std::vector<double>{1000, 2000, 3500, 6000}));
  ASSERT_EQ(g.pressure.size(), 9u);
  EXPECT_DOUBLE_EQ(g.pressure.front(), 6e3);
  EXPECT_DOUBLE_EQ(g.pressure.back(), 100e3);
  EXPECT_NEAR(g.pressure[1], 17.8e3, 1e-9);  // 6 + 11.75, to 0.1 kPa
  // Names hold no delimiter a CSV or a report splits at.
  const std::shared_ptr<const FormInfo> map =
      MapFormOnGrid(RequireForm("ve.map", Slot::kVolumetricEfficiency), g);
  EXPECT_EQ(map->params.size(), 4u * 9u);
  EXPECT_EQ(map->params[1].name, "cell_1000rpm_17.8kPa");
  // The defaults on the new grid are the registry map's own values there.
  const FormInfo& registry = RequireForm("ve.map", Slot::kVolumetricEfficiency);
  const std::vector<double> x = {g.speed[2], g.pressure[4]};
  EXPECT_NEAR(map->Evaluate1(Constants{}, map->DefaultParams(), x),
              registry.Evaluate1(Constants{}, registry.DefaultParams(), x), 1e-12);
}

// engine.json's map_grid steps: nodes at 500 rpm and 10 kPa from the step at or below the
// lowest point to the one at or above the highest, and a ve.map fit on them.
TEST(MapGrid, StepsFromTheEngineSpanTheEnvelope) {
  MapSpacing spacing;
  spacing.speed_step = 500.0 * 3.14159265358979323846 / 30.0;
  spacing.pressure_step = 10e3;
  const std::vector<OperatingPoint> points =
      GridPoints({{1480, 13.9}, {2000, 60}, {3500, 120}, {5520, 243}});
  const MapGrid g = MapGridOf(points, spacing);
  EXPECT_EQ(Rpm(g.speed), (std::vector<double>{1000, 1500, 2000, 2500, 3000, 3500, 4000, 4500,
                                               5000, 5500, 6000}));
  ASSERT_EQ(g.pressure.size(), 25u);  // 10 to 250 kPa
  EXPECT_DOUBLE_EQ(g.pressure.front(), 10e3);
  EXPECT_NEAR(g.pressure.back(), 250e3, 1e-6);
  // A value on a node is the node itself (no extra node beyond it).
  EXPECT_EQ(MapGridOf(GridPoints({{1000, 20}, {2000, 40}}), spacing).pressure.size(), 3u);
}

TEST(MapGrid, ASweepGetsTenEvenNodesAndBadInputAnError) {
  std::vector<std::pair<double, double>> sweep;
  for (int i = 0; i <= 50; ++i) sweep.push_back({1000.0 + 80.0 * i, 20.0 + i});
  const MapGrid g = MapGridOf(GridPoints(sweep));
  // 1000-5000 rpm by 80: 51 levels, so 10 even nodes over the range.
  EXPECT_EQ(Rpm(g.speed), (std::vector<double>{1000, 1444, 1889, 2333, 2778, 3222, 3667, 4111,
                                               4556, 5000}));
  EXPECT_EQ(g.pressure.size(), 5u);  // 20-70 kPa, 12.5 apart
  EXPECT_THROW(MapGridOf({}), InputError);
  EXPECT_THROW(MapGridOf(GridPoints({{2000, NAN}})), InputError);
  // The same as an outcome: no grid, and why.
  const Expected<MapGrid> none = TryMapGridOf({});
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(std::string(none.why().what()), "a map grid needs operating points");
  MapSpacing fine;
  fine.pressure_step = 100.0;  // 1 kPa over 20-70 kPa is fine, 100 Pa is 501 nodes
  const Expected<MapGrid> too_fine = TryMapGridOf(GridPoints(sweep), fine);
  ASSERT_FALSE(too_fine.ok());
  EXPECT_NE(std::string(too_fine.why().what()).find("gives 501 nodes"), std::string::npos)
      << too_fine.why().what();
  EXPECT_TRUE(TryMapGridOf(GridPoints(sweep)).ok());
  EXPECT_THROW(MapFormOnGrid(RequireForm("ve.map", Slot::kVolumetricEfficiency),
                             {{100.0, 100.0}, {20e3, 40e3}}),
               InputError);
  // The parameter set's form of a grid, and a unit it does not take.
  const nlohmann::json j = GridToJson(g);
  EXPECT_EQ(GridFromJson(j, "test").pressure, g.pressure);
  nlohmann::json kpa = j;
  kpa["units"]["manifold_pressure"] = "kPa";
  EXPECT_THROW(GridFromJson(kpa, "test"), InputError);
}

TEST(FormFit, VolumetricEfficiencyRecoversKnownTruth) {
  SlotFitRequest r;
  r.slot = "ve";
  r.form = "ve.hendricks_linear";
  const FitResult fit = FitSlot(VePoints(41, 0.0), synth::ReferenceEngineSpec(), r);
  ASSERT_TRUE(fit.converged());
  const double truth[] = {0.80, 0.10, 0.02, -0.004};
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(fit.params[static_cast<size_t>(j)].value, truth[j],
                3 * fit.params[static_cast<size_t>(j)].std_error)
        << j;
  }
}

TEST(FormFit, VolumetricEfficiencyIntervalsCoverTheTruth) {
  // 200 replicas (seeds 2000..2199): each parameter's 95 % interval holds the truth 90-99 %
  // of the time.
  const double truth[] = {0.80, 0.10, 0.02, -0.004};
  int covered[4] = {0, 0, 0, 0};
  SlotFitRequest r;
  r.slot = "ve";
  r.form = "ve.hendricks_linear";
  const EngineSpec e = synth::ReferenceEngineSpec();
  for (int k = 0; k < 200; ++k) {
    const FitResult fit = FitSlot(VePoints(2000 + k, 0.0), e, r);
    for (size_t j = 0; j < 4; ++j) {
      covered[j] += fit.params[j].ci_low <= truth[j] && truth[j] <= fit.params[j].ci_high ? 1 : 0;
    }
  }
  for (int j = 0; j < 4; ++j) {
    EXPECT_GE(covered[j], 180) << "e" << j + 1;
    EXPECT_LE(covered[j], 198) << "e" << j + 1;
  }
}

// Motoring points from friction (4.81) and pumping (4.82) with known coefficients, noise
// 100 W, 6 speeds x 4 pressures; the 95 % intervals hold the truth 90-99 % of the time over 200
// replicas (seeds 3000..3199). The same for the load p6 n^3 (noise 0.5 %).
TEST(FormFit, LossAndLoadIntervalsCoverTheTruth) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  const Constants c = e.FormConstants();
  const FormInfo* fr = FindForm("friction.hendricks");
  const FormInfo* pu = FindForm("pumping.hendricks");
  const FormInfo* ld = FindForm("load.cubic");
  const std::vector<double> friction = {1.2, 0.3, 0.02}, pumping = {0.4, 0.05};
  const double p6 = 0.42;
  int covered_losses[5] = {0, 0, 0, 0, 0};
  int covered_load = 0;
  for (int k = 0; k < 200; ++k) {
    std::mt19937 rng(3000 + k);
    std::normal_distribution<double> n100(0.0, 100.0), rel(0.0, 0.005);
    std::vector<OperatingPoint> motoring, load;
    for (int rpm = 1000; rpm <= 6000; rpm += 1000) {
      const double w = rpm * kRpm;
      for (double kpa : {20.0, 40.0, 70.0, 95.0}) {
        const double loss =
            fr->Evaluate1(c, friction, {w}) + pu->Evaluate1(c, pumping, {w, kpa * 1e3}) + n100(rng);
        OperatingPoint p;
        p.mean = {
            {"engine_speed", w}, {"manifold_pressure", kpa * 1e3}, {"brake_torque", -loss / w}};
        motoring.push_back(p);
      }
      OperatingPoint q;
      q.mean = {{"engine_speed", w},
                {"load_power", ld->Evaluate1(c, {p6}, {w}) * (1.0 + rel(rng))}};
      load.push_back(q);
    }
    SlotFitRequest losses;
    losses.slot = "losses";
    losses.pumping_form = "pumping.hendricks";  // the data's form
    const FitResult l = FitSlot(motoring, e, losses);
    const double truth[] = {friction[0], friction[1], friction[2], pumping[0], pumping[1]};
    for (size_t j = 0; j < 5; ++j) {
      covered_losses[j] +=
          l.params[j].ci_low <= truth[j] && truth[j] <= l.params[j].ci_high ? 1 : 0;
    }
    SlotFitRequest r;
    r.slot = "load";
    const FitResult fit = FitSlot(load, e, r);
    covered_load += fit.params[0].ci_low <= p6 && p6 <= fit.params[0].ci_high ? 1 : 0;
  }
  for (int j = 0; j < 5; ++j) {
    EXPECT_GE(covered_losses[j], 180) << j;
    EXPECT_LE(covered_losses[j], 198) << j;
  }
  // The load fit weights by 1/P^2 (relative power errors), so its interval is nominal too.
  EXPECT_GE(covered_load, 180);
  EXPECT_LE(covered_load, 198);
}

TEST(FormFit, HuberStaysNearTheCleanFitWithGrossOutliers) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  SlotFitRequest clean_request;
  clean_request.slot = "ve";
  clean_request.form = "ve.hendricks_linear";
  const FitResult clean = FitSlot(VePoints(42, 0.0), e, clean_request);
  const std::vector<OperatingPoint> dirty = VePoints(42, 0.02);
  const FitResult plain = FitSlot(dirty, e, clean_request);
  SlotFitRequest robust = clean_request;
  robust.least_squares.loss = "huber";
  robust.least_squares.loss_scale = 0.01;  // ~2 sigma of the eta_v noise
  const FitResult huber = FitSlot(dirty, e, robust);
  int huber_within = 0, plain_within = 0;
  for (size_t j = 0; j < 4; ++j) {
    const double se = clean.params[j].std_error;
    huber_within += std::abs(huber.params[j].value - clean.params[j].value) <= 2 * se ? 1 : 0;
    plain_within += std::abs(plain.params[j].value - clean.params[j].value) <= 2 * se ? 1 : 0;
  }
  EXPECT_EQ(huber_within, 4);
  EXPECT_LT(plain_within, 4);
}

DynoLog Bundled(const std::string& file, const EngineSpec& engine) {
  ReadOptions read;
  read.engine = &engine;
  return ReadDynoLog(kDataset + "/" + file, read);
}

TEST(FormFit, BundledLoadCurveRecoversTheRoadLoad) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  SlotFitRequest r;
  r.slot = "load";
  const FitResult fit = FitSlot(OperatingPoints(Bundled("load_curve.csv", engine), {}), engine, r);
  ASSERT_TRUE(fit.converged());
  // Truth: p6 = 0.42 kW/krpm^3 (truth.json); noise 0.3 % on power.
  EXPECT_NEAR(fit.params[0].value, 0.42, 3 * fit.params[0].std_error + 1e-3);
}

// The penalised map's diagnostics: its hat matrix is X (X'WX + S)^-1 X'W, so the leverages
// lie in [0, 1] and sum to the effective number of parameters. The bundled sweep's two +8 %
// flow outliers (data rows 58 and 204, file lines 61 and 207; truth.json) are flagged by the
// ve.map fit, and at most one other point.
TEST(FormFit, PenalisedMapFlagsThePlantedOutliers) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  SlotFitRequest ve;
  ve.slot = "ve";
  ve.form = "ve.map";
  const FitResult v = FitSlot(OperatingPoints(Bundled("throttle_sweep.csv", engine), {}), engine, ve);
  ASSERT_FALSE(v.points.empty());
  ASSERT_EQ(v.points.where.size(), v.points.leverage.size());
  double trace = 0.0;
  for (double h : v.points.leverage) {
    EXPECT_GE(h, 0.0);
    EXPECT_LE(h, 1.0);
    trace += h;
  }
  EXPECT_NEAR(trace, static_cast<double>(v.stats.k), 0.5);  // k is the edf, rounded
  std::vector<std::string> flagged;
  for (size_t row : v.points.flagged) flagged.push_back(v.points.where[row]);
  const auto has = [&](const std::string& line) {
    return std::any_of(flagged.begin(), flagged.end(), [&](const std::string& w) {
      return w.size() > line.size() && w.compare(w.size() - line.size(), line.size(), line) == 0;
    });
  };
  EXPECT_TRUE(has("throttle_sweep.csv:61")) << FlaggedPointsWarning(v.points);
  EXPECT_TRUE(has("throttle_sweep.csv:207")) << FlaggedPointsWarning(v.points);
  EXPECT_LE(flagged.size(), 3u) << FlaggedPointsWarning(v.points);
}

// A map without spark_advance: a form that needs it names the file and the forms that do
// not (no meaningless line number).
TEST(FormFit, AMissingInputNamesTheFormsThatDoWithoutIt) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  std::vector<OperatingPoint> map = OperatingPoints(Bundled("speed_load_map.csv", engine), {});
  for (OperatingPoint& p : map) p.mean.erase("spark_advance");
  SlotFitRequest thermal;
  thermal.slot = "thermal";
  thermal.form = "eta_i.hendricks_normalised";
  // An outcome, not an exception: not fitted, and why; an InputError at the user's boundary.
  const FitResult lacks = FitSlot(map, engine, thermal);
  EXPECT_EQ(lacks.termination, FitTermination::kNotFitted);
  const std::string& what = lacks.message;
  EXPECT_NE(what.find("speed_load_map.csv"), std::string::npos) << what;
  EXPECT_NE(what.find("needs spark_advance"), std::string::npos) << what;
  EXPECT_NE(what.find("eta_i.chang"), std::string::npos) << what;
  EXPECT_EQ(what.find("line"), std::string::npos) << what;
  EXPECT_THROW(lacks.ThrowIfNotFitted(), InputError);
  // Too few points for the free parameters: not fitted, with the counts.
  const FitResult few = FitSlot({map.begin(), map.begin() + 3}, engine, thermal);
  EXPECT_FALSE(few.fitted());
  thermal.form = "eta_i.chang";  // takes no spark
  const FitResult chang = FitSlot(map, engine, thermal);
  EXPECT_TRUE(chang.converged()) << chang.BriefReport();
  const FitResult chang_few = FitSlot({map.begin(), map.begin() + 3}, engine, thermal);
  EXPECT_FALSE(chang_few.fitted());
  EXPECT_NE(chang_few.message.find("needs more than"), std::string::npos) << chang_few.message;
  EXPECT_NE(chang_few.BriefReport().find("NOT fitted: " + chang_few.message), std::string::npos);
}

TEST(FormFit, BundledMotoringAndMapFitsConverge) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  SlotFitRequest losses;
  losses.slot = "losses";
  losses.pumping_form = "pumping.hendricks";  // the data's form
  const FitResult l = FitSlot(OperatingPoints(Bundled("motoring.csv", engine), {}), engine, losses);
  EXPECT_TRUE(l.converged()) << l.solver_summary;
  EXPECT_GT(l.stats.r2, 0.95);
  // The truth's friction at 3000 rpm: FMEP (0.55 + 0.33 + 0.252) bar * 2.27 L * 25 rev/s / 2
  // = 1.132e5 * 2.2698e-3 * 12.5 = 3.21 kW. (Friction and pumping share n-only terms, so the
  // split is only as good as the throttle variation of the motoring runs allows.)
  const FormInfo* fr = FindForm("friction.hendricks");
  std::vector<double> pf = {l.params[0].value, l.params[1].value, l.params[2].value};
  EXPECT_GT(fr->Evaluate1(engine.FormConstants(), pf, {3000 * kRpm}), 0.0);

  const std::vector<OperatingPoint> map =
      OperatingPoints(Bundled("speed_load_map.csv", engine), {});
  SlotFitRequest ve;
  ve.slot = "ve";
  const FitResult v = FitSlot(map, engine, ve);
  EXPECT_TRUE(v.converged());
  EXPECT_GT(v.stats.r2, 0.5);
  SlotFitRequest thermal;
  thermal.slot = "thermal";
  thermal.pumping_form = "pumping.hendricks";
  thermal.form = "eta_i.chang";
  // Losses from the motoring fit, held fixed.
  for (const ParameterEstimate& p : l.params) thermal.fixed[p.name] = p.value;
  const FitResult t = FitSlot(map, engine, thermal);
  EXPECT_TRUE(t.converged() || !t.warnings.empty()) << t.solver_summary;
  EXPECT_GT(t.stats.r2, 0.9);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// A user expression written as a registered form is that form: on the same data (VePoints
// seed 43; motoring points from friction and pumping with known coefficients, seed 44) the
// fit of "eta_v = ..." or "friction_power = ..." (kW) gives the registered form's values,
// standard errors and RSS, so the expression's variables (n_krpm, pm_bar) and units are
// those of the forms.
TEST(FormFit, UserExpressionsReproduceTheRegisteredForms) {
  const EngineSpec e = synth::ReferenceEngineSpec();
  auto same = [](const FitResult& a, const FitResult& b) {
    ASSERT_EQ(a.params.size(), b.params.size());
    for (size_t j = 0; j < a.params.size(); ++j) {
      // Both stop at the solver's tolerance from different starts: 1e-6.
      EXPECT_NEAR(a.params[j].value, b.params[j].value, 1e-6 * std::abs(b.params[j].value)) << j;
      EXPECT_NEAR(a.params[j].std_error, b.params[j].std_error, 1e-6 * b.params[j].std_error) << j;
    }
    EXPECT_NEAR(a.stats.rss, b.stats.rss, 1e-9 * b.stats.rss);
  };
  const std::vector<OperatingPoint> ve_points = VePoints(43, 0.0);
  // Two forms equal as functions reach the same optimum: solved to the NIST tolerances
  // (1e-15), not to the slot fits' 1e-10, so that 1e-6 separates "the same" from not.
  const LeastSquaresOptions tight;
  SlotFitRequest registered;
  registered.slot = "ve";
  registered.form = "ve.hendricks_linear";
  registered.least_squares = tight;
  SlotFitRequest user;
  user.slot = "ve";
  user.least_squares = tight;
  user.custom_form = MakeExpressionForm("eta_v = a + b*pm_bar + n_krpm*(c + d*n_krpm)",
                                        Slot::kVolumetricEfficiency, {{"a", 0.8}});
  const FitResult ve_user = FitSlot(ve_points, e, user);
  same(ve_user, FitSlot(ve_points, e, registered));
  EXPECT_EQ(ve_user.form_id, "expr{eta_v = a + b*pm_bar + n_krpm*(c + d*n_krpm)}");

  const Constants c = e.FormConstants();
  std::mt19937 rng(44);
  std::normal_distribution<double> noise(0.0, 100.0);
  std::vector<OperatingPoint> motoring;
  for (int rpm = 1000; rpm <= 6000; rpm += 500) {
    for (double kpa : {20.0, 40.0, 70.0, 95.0}) {
      const double w = rpm * kRpm;
      const double loss = FindForm("friction.hendricks")->Evaluate1(c, {1.2, 0.3, 0.02}, {w}) +
                          FindForm("pumping.hendricks")->Evaluate1(c, {0.4, 0.05}, {w, kpa * 1e3}) +
                          noise(rng);
      OperatingPoint p;
      p.mean = {{"engine_speed", w}, {"manifold_pressure", kpa * 1e3}, {"brake_torque", -loss / w}};
      motoring.push_back(p);
    }
  }
  SlotFitRequest losses;
  losses.slot = "losses";
  losses.pumping_form = "pumping.hendricks";  // the data's form
  losses.least_squares = tight;
  SlotFitRequest user_losses = losses;
  user_losses.custom_friction = MakeExpressionForm(
      "friction_power = n_krpm*(f0 + n_krpm*(f1 + n_krpm*f2))", Slot::kFriction, {});
  user_losses.custom_pumping =
      MakeExpressionForm("pumping_power = n*1e-3*(q0 + q1*n/1000)*pm/100", Slot::kPumping, {});
  same(FitSlot(motoring, e, user_losses), FitSlot(motoring, e, losses));
}

TEST(FormFit, UserExpressionErrorsNameTheSlotAndTarget) {
  EXPECT_THROW(MakeExpressionForm("y = a*n", Slot::kVolumetricEfficiency, {}), InputError);
  EXPECT_THROW(MakeExpressionForm("eta_v = a*n", Slot::kVolumetricEfficiency, {{"b", 1.0}}),
               InputError);
  EXPECT_THROW(MakeExpressionForm("m = a", Slot::kManifold, {}), InputError);
  try {
    MakeExpressionForm("eta_i = a*n", Slot::kVolumetricEfficiency, {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("\"eta_v = ...\""), std::string::npos) << err.what();
  }
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// The thermal slot's joint (Willans) fit: P_b = H_f eta_i m_f - P_friction - P_pumping with
// eta_i Hendricks' product model. Fired points from known parameters (Hendricks' literature
// eta_i at MBT, friction 1.2, 0.3, 0.02 and pumping 0.4, 0.05), 6 speeds x 5 pressures,
// noise 50 W on the brake power; h1-h3 (eta_n), the three friction and the two pumping
// coefficients free, the rest of eta_i held at the truth (on one map the full 22 are not
// identifiable, which the rank check reports). Over 200 replicas (seeds 5000..5199) every
// free parameter's 95 % interval holds the truth 90-99 % of the time (187-192 of 200 here).
// At 150 W the linearised intervals of eta_n's shape h2 and exponent h3 drift to 89 % and
// 99.5 % (the model is far from linear in them at that noise); the others stay at 92-96 %.
TEST(FormFit, ThermalWillansIntervalsCoverTheTruth) {
  const double kNoise = 50.0;  // W
  const EngineSpec e = synth::ReferenceEngineSpec();
  const Constants c = e.FormConstants();
  const FormInfo* th = FindForm("eta_i.hendricks");
  const FormInfo* fr = FindForm("friction.hendricks");
  const FormInfo* pu = FindForm("pumping.hendricks");
  const std::vector<double> h = th->DefaultParams();
  const std::vector<double> friction = {1.2, 0.3, 0.02}, pumping = {0.4, 0.05};
  int covered[8] = {};
  int converged = 0;
  for (int k = 0; k < 200; ++k) {
    std::mt19937 rng(5000 + k);
    std::normal_distribution<double> noise(0.0, kNoise);
    std::vector<OperatingPoint> points;
    for (int rpm = 1000; rpm <= 6000; rpm += 1000) {
      for (double kpa : {30.0, 45.0, 60.0, 80.0, 95.0}) {
        const double w = rpm * kRpm, pm = kpa * 1e3;
        const double spark = HendricksThermalEfficiency::MbtAdvanceDeg(
                                 h.data(), w * kRadPerSecToKrpm, pm * kPaToBar) *
                             kDegToRad;
        const double eta = th->Evaluate1(c, h, {w, pm, 1.0, spark});
        // Air by speed density at eta_v 0.85, fuel at lambda 1.
        const double air = 0.85 * e.DisplacedVolume() * rpm * pm / (120.0 * e.gas_constant * 305.0);
        const double fuel = air / e.fuel.stoichiometric_afr;
        const double brake = e.fuel.lower_heating_value * eta * fuel -
                             fr->Evaluate1(c, friction, {w}) - pu->Evaluate1(c, pumping, {w, pm}) +
                             noise(rng);
        OperatingPoint p;
        p.mean = {{"engine_speed", w},        {"manifold_pressure", pm}, {"lambda", 1.0},
                  {"spark_advance", spark},   {"fuel_mass_flow", fuel},  {"air_mass_flow", air},
                  {"brake_torque", brake / w}};
        points.push_back(p);
      }
    }
    SlotFitRequest r;
    r.slot = "thermal";
    r.pumping_form = "pumping.hendricks";  // the data's form
    r.form = "eta_i.hendricks";
    for (size_t j = 0; j < th->params.size(); ++j) {
      const std::string& name = th->params[j].name;
      if (name != "h1" && name != "h2" && name != "h3") r.fixed[name] = h[j];
    }
    const FitResult fit = FitSlot(points, e, r);
    converged += fit.converged() ? 1 : 0;
    const double truth[] = {h[0],        h[1],        h[2],       friction[0],
                            friction[1], friction[2], pumping[0], pumping[1]};
    // The free parameters in the fit's order: h1-h3, then the losses'.
    std::vector<const ParameterEstimate*> free;
    for (const ParameterEstimate& p : fit.params) {
      if (!p.fixed) free.push_back(&p);
    }
    ASSERT_EQ(free.size(), 8u) << "replica " << k;
    for (size_t j = 0; j < 8; ++j) {
      covered[j] += free[j]->ci_low <= truth[j] && truth[j] <= free[j]->ci_high ? 1 : 0;
    }
  }
  EXPECT_GE(converged, 195);
  for (int j = 0; j < 8; ++j) {
    EXPECT_GE(covered[j], 180) << "free parameter " << j;
    EXPECT_LE(covered[j], 198) << "free parameter " << j;
  }
}

}  // namespace
}  // namespace mvemcal
