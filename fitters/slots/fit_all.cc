#include "fitters/slots/fit_all.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "data/dynolog/dataset.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/log_uses.h"
#include "fitters/dynamic/fuel_film_fit.h"
#include "fitters/dynamic/manifold_fit.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/common/error.h"
#include "model/common/progress.h"
#include "model/engine/engine_spec.h"
#include "model/forms/plausibility.h"
#include "model/forms/registry.h"
#include "model/params/parameter_set.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

bool Usable(const FitResult& r) {
  const size_t free = std::count_if(r.params.begin(), r.params.end(),
                                    [](const ParameterEstimate& p) { return !p.fixed; });
  return r.converged && r.rank >= static_cast<int>(free) && std::isfinite(r.stats.aicc);
}

}  // namespace

FitResult FitSparkMap(const Dataset& dataset) {
  std::vector<OperatingPoint> points;
  for (OperatingPoint& p : SteadyPointsOf(dataset.LogsFor("thermal"), LogKind::kFired)) {
    if (p.mean.count("spark_advance") != 0) points.push_back(std::move(p));
  }
  if (points.empty()) {
    throw InputError(dataset.directory, 0, 0,
                     "no fired steady point logs spark_advance: no spark map");
  }
  SlotFitRequest r;
  r.slot = "spark";
  r.form = "spark.map";
  return FitSlot(points, dataset.engine, r);
}

FitAllReport FitAll(const std::string& dir) { return FitAll(LoadDataset(dir)); }

FitAllReport FitAll(const Dataset& dataset) {
  const EngineSpec& engine = dataset.engine;
  const Constants c = engine.FormConstants();
  std::map<std::string, std::vector<DynoLog>> by_slot;
  for (const auto& [slot, indices] : dataset.by_slot) by_slot[slot] = dataset.LogsFor(slot);
  FitAllReport report;
  nlohmann::json slots;
  Progress progress("fit all");
  auto keep = [&](const std::string& slot, const FitResult& best, size_t candidates) {
    slots[slot] = ToJson(best);
    report.text += fmt::format("{:<9} {:<45} AICc {:>10.4g}  RMSE {:.4g}  ({} candidates)\n", slot,
                               best.form_id, best.stats.aicc, best.stats.rmse, candidates);
  };

  if (by_slot.count("throttle") != 0) {
    // The first throttle log only (a twin in other names holds the same points).
    const ThrottlePoints points = ThrottlePointsFromLogs(
        {by_slot["throttle"].front()}, engine.ambient_pressure, engine.ambient_temperature, {});
    // Candidates whose fitted g and f pass the physics checks first (a g that is not monotone
    // has two steady throttle angles for one flow), then the lowest AICc.
    FitResult best;
    bool have = false, best_plausible = false;
    size_t tried = 0;
    for (const FormInfo* g : FormsOf(Slot::kThrottleAngle)) {
      for (const FormInfo* f : FormsOf(Slot::kPressure)) {
        ThrottleFitOptions o;
        o.g_form = g->id;
        o.f_form = f->id;
        ++tried;
        progress.Update(0.5 * tried / 28.0, "throttle " + o.g_form + "*" + o.f_form);
        try {
          const FitResult r = FitThrottle(points, c, o);
          std::vector<double> v;
          for (const ParameterEstimate& p : r.params) v.push_back(p.value);
          const auto mid = v.begin() + 1 + static_cast<std::ptrdiff_t>(g->params.size());
          const bool plausible =
              CheckPlausibility(*g, std::vector<double>(v.begin() + 1, mid), c).plausible() &&
              CheckPlausibility(*f, std::vector<double>(mid, v.end()), c).plausible();
          if (Usable(r) && (!have || (plausible && !best_plausible) ||
                            (plausible == best_plausible && r.stats.aicc < best.stats.aicc))) {
            best = r;
            have = true;
            best_plausible = plausible;
          }
        } catch (const std::exception&) {
        }
      }
    }
    if (have && !best_plausible) {
      best.warnings.push_back("no throttle candidate passes the physics checks; lowest AICc kept");
    }
    if (have) keep("throttle", best, tried);
  }

  auto points_of = [&](const std::string& slot) {
    std::vector<OperatingPoint> points;
    for (const DynoLog& log : by_slot[slot]) {
      for (OperatingPoint& p : OperatingPoints(log, {})) points.push_back(std::move(p));
    }
    return points;
  };
  auto best_of = [&](const std::string& slot, Slot form_slot,
                     const std::vector<OperatingPoint>& points,
                     const std::map<std::string, double>& fixed) {
    // The converged candidate of lowest AICc (which counts a rank-deficient fit's
    // identifiable directions, not its parameters: its predictions are fine, its separate
    // parameter values are not, and the fit's rank warning says so).
    FitResult best;
    bool have = false;
    size_t tried = 0;
    for (const FormInfo* f : FormsOf(form_slot)) {
      if (f->params.empty()) continue;
      SlotFitRequest r;
      r.slot = slot;
      r.form = f->id;
      r.fixed = fixed;
      ++tried;
      progress.Update(0.6, slot + " " + f->id);
      try {
        const FitResult fit = FitSlot(points, engine, r);
        if (fit.converged && std::isfinite(fit.stats.aicc) &&
            (!have || fit.stats.aicc < best.stats.aicc)) {
          best = fit;
          have = true;
        }
      } catch (const std::exception&) {
      }
    }
    if (have) {
      if (!Usable(best)) {
        best.warnings.push_back(
            "kept by AICc although not every parameter is identifiable from these data: use "
            "its predictions, not its separate parameter values");
      }
      keep(slot, best, tried);
    } else {
      report.text += fmt::format("{:<9} no candidate converged ({} tried)\n", slot, tried);
    }
    return best;
  };

  std::map<std::string, double> losses;
  if (by_slot.count("friction") != 0) {
    std::vector<DynoLog> motoring;
    for (const DynoLog& log : by_slot["friction"]) {
      if (IsMotoring(log)) motoring.push_back(log);
    }
    if (!motoring.empty()) {
      std::vector<OperatingPoint> points;
      for (const DynoLog& log : motoring) {
        for (OperatingPoint& p : OperatingPoints(log, {})) points.push_back(std::move(p));
      }
      SlotFitRequest r;
      r.slot = "losses";
      const FitResult fit = FitSlot(points, engine, r);
      keep("losses", fit, 1);
      for (const ParameterEstimate& p : fit.params) losses[p.name] = p.value;
    }
  }
  if (by_slot.count("ve") != 0) best_of("ve", Slot::kVolumetricEfficiency, points_of("ve"), {});
  if (by_slot.count("thermal") != 0) {
    best_of("thermal", Slot::kThermalEfficiency, points_of("thermal"), losses);
  }
  if (by_slot.count("load") != 0) best_of("load", Slot::kLoad, points_of("load"), {});
  if (by_slot.count("thermal") != 0) {
    try {
      keep("spark", FitSparkMap(dataset), 1);
    } catch (const InputError& e) {
      report.text += fmt::format("{:<9} not fitted: {}\n", "spark", e.what());
    }
  }
  if (by_slot.count("manifold") != 0 && slots.contains("throttle") && slots.contains("ve")) {
    // The manifold volume from the first throttle-step log, with the throttle and ve just
    // fitted.
    const ParameterSet partial = ParseParameterSet(
        {{"engine", EngineSpecToJson(engine)}, {"slots", slots}}, dataset.directory);
    try {
      const FitResult fit =
          FitManifoldVolume(by_slot["manifold"].front(), Mvem::FromPartialParameterSet(partial));
      keep("manifold", fit, 1);
    } catch (const InputError& e) {
      report.text += fmt::format("{:<9} not fitted: {}\n", "manifold", e.what());
    }
  }
  if (by_slot.count("rotational") != 0) {
    try {
      keep("rotational", FitCrankshaftInertia(by_slot["rotational"].front()), 1);
    } catch (const InputError& e) {
      report.text += fmt::format("{:<9} not fitted: {}\n", "rotational", e.what());
    }
  }
  if (by_slot.count("fuel_film") != 0) {
    try {
      keep("fuel_film", FitFuelFilm(by_slot["fuel_film"].front(), engine), 1);
    } catch (const InputError& e) {
      report.text += fmt::format("{:<9} not fitted: {}\n", "fuel_film", e.what());
    }
  }

  report.parameter_set = {{"engine", EngineSpecToJson(engine)}, {"slots", slots}};
  return report;
}

}  // namespace mvemcal
