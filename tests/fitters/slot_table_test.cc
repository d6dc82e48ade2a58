// Every slot of the slot table, fitted as the table declares it (its fitter, its logs, the
// default forms of its families) on the bundled campaign, against the engine that generated
// the campaign (src/data/synth: the truth, seed 20261214, richer than every default form).
// The test walks the table as the calibration does, so a slot added to the table without
// logs, fitter or truth here fails it.

#include "data/dynolog/slot_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/bundled_fit.h"
#include "data/dynolog/log_uses.h"
#include "data/synth/reference_engine.h"
#include "fitters/dynamic/fuel_film_fit.h"
#include "fitters/dynamic/manifold_fit.h"
#include "fitters/select/candidates.h"
#include "fitters/select/fit_service.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/forms/form_parts.h"
#include "model/params/parameter_set.h"
#include "sim/mvem.h"

namespace mvemcal {
namespace {

std::vector<double> ValuesOf(const FitResult& fit) {
  std::vector<double> v;
  for (const ParameterEstimate& p : fit.params) v.push_back(p.value);
  return v;
}

// RMS of (predicted - truth) over RMS of the truth.
double RelativeRms(const std::vector<double>& predicted, const std::vector<double>& truth) {
  double e = 0.0, t = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    e += (predicted[i] - truth[i]) * (predicted[i] - truth[i]);
    t += truth[i] * truth[i];
  }
  return std::sqrt(e / t);
}

// The truth of each form-fitted problem's response at a point (its fitted_as name).
double TruthResponse(const std::string& problem, const OperatingPoint& p,
                     const synth::TruthModel& truth) {
  const double w = p.mean.at("engine_speed"), pm = p.mean.at("manifold_pressure");
  if (problem == "ve") return truth.VolumetricEfficiency(w, pm);
  if (problem == "load") return truth.RoadLoad(w);
  if (problem == "losses") return truth.FrictionPower(w) + truth.PumpingPower(w, pm);
  if (problem == "thermal") {
    const bool fired = p.mean.at("fuel_mass_flow") > 0.0;
    return truth.BrakePower(w, pm, MeanOr(p, "lambda", 1.0), MeanOr(p, "spark_advance", 0.0),
                            fired);
  }
  // The spark map: the schedule the campaign ran, MBT (the logs at MBT offsets are few).
  if (problem == "spark") return truth.MbtAdvance(w, pm);
  ADD_FAILURE() << "no truth for the " << problem << " problem";
  return NAN;
}

// How close each problem's default forms come to the truth (RMS over the fitted points,
// relative to the truth's RMS), about twice what was measured: ve 0.0150, losses 0.0005,
// thermal 0.0007 (brake power, fired and motoring), load 0.0007, spark 0.0356 (the map also
// fits the logs' spark sweeps off MBT); the throttle 0.0122.
const std::map<std::string, double> kTolerance = {
    {"ve", 0.03}, {"load", 0.0015}, {"losses", 0.001}, {"thermal", 0.0015}, {"spark", 0.07}};

TEST(SlotTable, EverySlotFitsTheBundledCampaignAsDeclaredAndPredictsTheTruth) {
  const Dataset& d = testing::BundledDataset();
  synth::TruthModel truth;
  truth.engine = synth::ReferenceEngineSpec();
  const Constants c = d.engine.FormConstants();
  ParameterSet set;  // the fits so far, in table order: the manifold fit takes throttle and ve
  set.engine = d.engine;
  std::set<std::string> without_logs;
  for (const SlotDescriptor& s : SlotTable()) {
    SCOPED_TRACE(s.name);
    // Every row names rows of the table as its problem and its logs, and fits into a slot
    // of the parameter set that a row of its own fills.
    ASSERT_NE(FindSlotDescriptor(s.fitted_as), nullptr);
    ASSERT_NE(FindSlotDescriptor(s.logs_of), nullptr);
    const std::vector<DynoLog> logs = d.LogsFor(s.logs_of);
    if (logs.empty()) {
      without_logs.insert(s.name);
      continue;
    }
    FitResult fit;
    // The steady slots through the fit service, as `mvemcal fit <slot>` and Python fit them.
    FitRequest service;
    service.slot = &s;
    service.engine = d.engine;
    // A motoring slot is given its motoring logs, as `mvemcal fit friction --data` takes them.
    for (const DynoLog& log : logs) {
      if (s.feed != SlotFeed::kMotoring || IsMotoring(log)) service.logs.push_back(log);
    }
    FitOutcome outcome;
    if (s.fitter == SlotFitter::kForms || s.fitter == SlotFitter::kThrottle) {
      outcome = FitFromLogs(service);
      // Its report's values are the fit's: measured minus fitted is each residual.
      ASSERT_EQ(outcome.observed.size(), outcome.result.residuals.size());
      ASSERT_EQ(outcome.predicted.size(), outcome.observed.size());
      for (size_t k = 0; k < outcome.observed.size(); ++k) {
        EXPECT_NEAR(outcome.observed[k] - outcome.predicted[k], outcome.result.residuals[k],
                    1e-12 * std::abs(outcome.observed[k]));
      }
      // Named as the slot it fits (friction and pumping: the losses fit that holds both).
      EXPECT_EQ(outcome.result.slot, s.fitter == SlotFitter::kThrottle ? s.name : s.fitted_as);
    }
    switch (s.fitter) {
      case SlotFitter::kForms: {
        const SlotDescriptor& problem = FittedAs(s);
        ASSERT_FALSE(problem.terms.empty());
        ASSERT_NE(problem.response_at, nullptr);
        SlotFitRequest r;
        r.slot = s.fitted_as;
        const std::vector<OperatingPoint> points = SlotPointsFromLogs(s.name, logs);
        ASSERT_GE(points.size(), s.min_rows);
        fit = outcome.result;
        EXPECT_EQ(outcome.observed.size(), points.size());
        // The default of each family, composed as the problem's terms are.
        std::vector<std::string> ids;
        for (const SlotTerm& t : problem.terms) ids.push_back(DefaultFormId(t.family));
        EXPECT_EQ(FormParts::Parse(fit.form_id).ids, ids);
        const std::vector<double> predicted = PredictSlot(points, d.engine, r, ValuesOf(fit));
        std::vector<double> want;
        for (const OperatingPoint& p : points)
          want.push_back(TruthResponse(problem.name, p, truth));
        const double error = RelativeRms(predicted, want);
        std::printf("%-9s %-62s %zu points, relative RMS error against the truth %.4f\n", s.name,
                    fit.form_id.c_str(), points.size(), error);
        EXPECT_LT(error, kTolerance.at(problem.name));
        break;
      }
      case SlotFitter::kThrottle: {
        const ThrottlePoints points = ThrottlePointsFromLogs(logs, d.engine.ambient_pressure,
                                                             d.engine.ambient_temperature, {});
        ASSERT_GE(points.size(), s.min_rows);
        const ThrottleFitOptions o;
        fit = outcome.result;
        EXPECT_EQ(fit.form_id, FormParts::Throttle(DefaultFormId(Slot::kThrottleAngle),
                                                   DefaultFormId(Slot::kPressure))
                                   .id());
        // At the fitted angles and ratios, at the reference inlet (ambient factor 1).
        ThrottlePoints at_reference = points;
        std::vector<double> want;
        for (size_t i = 0; i < points.size(); ++i) {
          at_reference.ambient_factor[i] = 1.0;
          const double p0 = points.reference_pressure;
          want.push_back(truth.ThrottleFlowFrom(points.angle[i], points.pressure_ratio[i] * p0, p0,
                                                points.reference_temperature));
        }
        // Up to Pm/P0 0.95, the cut the fit chooses on this campaign: above it the flow
        // hardly depends on the angle, and no throttle form is fitted there.
        const std::vector<double> all = PredictThrottle(at_reference, c, o, ValuesOf(fit));
        std::vector<double> predicted, below;
        for (size_t i = 0; i < points.size(); ++i) {
          if (points.pressure_ratio[i] > 0.95) continue;
          predicted.push_back(all[i]);
          below.push_back(want[i]);
        }
        const double error = RelativeRms(predicted, below);
        std::printf("%-9s %-62s %zu points, relative RMS error against the truth %.4f\n", s.name,
                    fit.form_id.c_str(), points.size(), error);
        EXPECT_LT(error, 0.025);
        break;
      }
      case SlotFitter::kManifold:
        fit = FitManifoldVolume(logs, Mvem::FromPartialParameterSet(set));
        EXPECT_NEAR(fit.param("manifold_volume").value, 0.004, 0.05 * 0.004);  // truth.json
        break;
      case SlotFitter::kRotational:
        fit = FitCrankshaftInertia(logs);
        EXPECT_NEAR(fit.param("inertia").value, truth.inertia, 0.05 * truth.inertia);
        break;
      case SlotFitter::kFuelFilm:
        fit = FitFuelFilm(logs.front(), d.engine);
        break;
    }
    EXPECT_TRUE(fit.converged());
    if (*s.parameters != '\0' && std::string(s.parameters) == s.name) {
      set.slots[s.name] = ToSlotParameters(fit);
      set.slots[s.name].slot = s.name;
    }
  }
  // The bundled campaign has no tip-in transients: only the fuel film goes without logs.
  EXPECT_EQ(without_logs, std::set<std::string>{"fuel_film"});
}

// A row's options on the command line follow from its terms: the losses name no --form (both
// forms are companions), a loss form takes the other as its companion, eta_i both.
TEST(SlotTable, CompanionsFollowTheTerms) {
  auto takes = [](const char* slot) {
    const SlotDescriptor& d = SlotDescriptorOf(slot, "test");
    return std::vector<bool>{d.NamesOneForm(), d.TakesCompanion(Slot::kFriction),
                             d.TakesCompanion(Slot::kPumping)};
  };
  EXPECT_EQ(takes("losses"), (std::vector<bool>{false, true, true}));
  EXPECT_EQ(takes("friction"), (std::vector<bool>{true, false, true}));
  EXPECT_EQ(takes("pumping"), (std::vector<bool>{true, true, false}));
  EXPECT_EQ(takes("thermal"), (std::vector<bool>{true, true, true}));
  EXPECT_EQ(takes("ve"), (std::vector<bool>{true, false, false}));
  EXPECT_EQ(takes("throttle"), (std::vector<bool>{true, false, false}));
}

}  // namespace
}  // namespace mvemcal
