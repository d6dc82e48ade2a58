#include "fitters/select/fit_service.h"

#include <fmt/format.h>

#include <cmath>
#include <deque>
#include <map>

#include "data/dynolog/campaign.h"
#include "data/dynolog/log_uses.h"
#include "fitters/select/candidates.h"
#include "model/common/demand.h"
#include "model/common/error.h"
#include "model/forms/form.h"

namespace mvemcal {
namespace {

// The rows of the points a fit used, in its order: row k is the point whose place is
// fit.points.where[k] (each place taken once, in order, so a file given twice maps row by
// row). Empty, and the report shows no diagnostics, when a place is missing or unknown, or
// the fit kept no residuals.
std::vector<size_t> RowsOfFit(const std::vector<std::string>& where, const FitResult& fit) {
  std::map<std::string, std::deque<size_t>> at;
  for (size_t i = 0; i < where.size(); ++i) at[where[i]].push_back(i);
  std::vector<size_t> rows;
  for (const std::string& w : fit.points.where) {
    auto it = at.find(w);
    if (w.empty() || it == at.end() || it->second.empty()) return {};
    rows.push_back(it->second.front());
    it->second.pop_front();
  }
  if (rows.size() != fit.residuals.size()) return {};
  return rows;
}

FitResult Select(const FitRequest& request, const std::vector<std::string>& where,
                 const FitOfRows& fit) {
  if (request.select) return request.select(where, fit);
  std::vector<size_t> all(where.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  return fit(all);
}

FitOutcome FitThrottleFromLogs(const FitRequest& request) {
  const EngineSpec& engine = request.engine;
  const ThrottlePoints points = ThrottlePointsFromLogs(request.logs, engine.ambient_pressure,
                                                       engine.ambient_temperature, request.steady);
  std::vector<std::string> where(points.size());
  for (size_t i = 0; i < points.size(); ++i) where[i] = ThrottlePointWhere(points, i);
  FitOutcome out;
  out.response = "air mass flow [kg/s]";
  out.result = Select(request, where, [&](const std::vector<size_t>& rows) {
    return FitThrottle(SubsetOf(points, rows), engine.FormConstants(), request.throttle);
  });
  out.result.slot = request.slot->name;
  if (const std::string travel = NoThrottleGeometryWarning(engine); !travel.empty()) {
    out.result.warnings.insert(out.result.warnings.begin(), travel);
  }
  if (!request.report_values) return out;
  if (const std::vector<size_t> rows = RowsOfFit(where, out.result); !rows.empty()) {
    const ThrottlePoints used = SubsetOf(points, rows);
    out.observed = used.flow;
    for (size_t k = 0; k < rows.size(); ++k) {
      out.predicted.push_back(used.flow[k] - out.result.residuals[k]);
    }
    out.inputs = ThrottleInputs(used);
  }
  return out;
}

FitOutcome FitFormsFromLogs(const FitRequest& request) {
  const SlotDescriptor& d = *request.slot;
  const EngineSpec& engine = request.engine;
  for (const DynoLog& log : request.logs) {
    if (d.feed == SlotFeed::kMotoring && !IsMotoring(log)) {
      throw InputError(log.path, 0, 0,
                       fmt::format("the {} fit takes motoring (fuel cut) logs: expected a "
                                   "'# motoring' or '# fuel cut' comment line or a "
                                   "fuel_mass_flow column of zeros",
                                   d.name));
    }
  }
  // The points `compare` takes too (thermal: the fired and the motoring ones).
  const std::vector<OperatingPoint> points = SlotPointsFromLogs(
      d.name, request.logs, CampaignOfLogs(request.logs, engine, request.steady));
  SlotFitRequest forms = request.forms;
  forms.slot = d.fitted_as;
  std::vector<std::string> where;
  for (const OperatingPoint& p : points) where.push_back(p.where());
  FitOutcome out;
  out.response = *d.response != '\0' ? d.response : "response";
  out.result = Select(request, where, [&](const std::vector<size_t>& rows) {
    std::vector<OperatingPoint> subset;
    for (size_t i : rows) subset.push_back(points[i]);
    return FitSlot(subset, engine, forms);
  });
  for (const DynoLog& log : request.logs) {
    if (!log.in_memory) out.result.inputs.push_back({log.path, Sha256OfFile(log.path)});
  }
  if (!request.report_values) return out;
  std::vector<OperatingPoint> used;
  for (size_t i : RowsOfFit(where, out.result)) used.push_back(points[i]);
  if (used.empty()) return out;
  const SlotProblem problem = BuildSlotProblem(used, engine, forms);
  std::vector<double> rpm, kpa;
  for (size_t k = 0; k < used.size(); ++k) {
    out.observed.push_back(problem.model->observed(k));
    out.predicted.push_back(out.observed.back() - out.result.residuals[k]);
    rpm.push_back(MeanOr(used[k], "engine_speed", NAN) * kRadPerSecToRpm);
    kpa.push_back(MeanOr(used[k], "manifold_pressure", NAN) * 1e-3);
  }
  out.inputs = {{"engine speed [rpm]", rpm}, {"manifold pressure [kPa]", kpa}};
  return out;
}

}  // namespace

ReadOptions FitReadOptions(const SlotDescriptor& slot, const EngineSpec& engine) {
  ReadOptions read;
  read.engine = &engine;
  read.use = fmt::format("the {} fit", slot.name);
  if (slot.fitter == SlotFitter::kThrottle) {
    read.required = {"throttle_angle", "manifold_pressure", "air_mass_flow"};
    read.use = "the throttle fit";
  } else {
    // The thermal fit reads motoring logs too: what every log must have is the losses'.
    read.required = slot.feed == SlotFeed::kFiredAndMotoring
                        ? SlotDescriptorOf("losses", "fit").reads
                        : slot.reads;
  }
  return read;
}

FitOutcome FitFromLogs(const FitRequest& request) {
  MVEMCAL_DEMAND(request.slot != nullptr);
  FitOutcome out;
  switch (request.slot->fitter) {
    case SlotFitter::kThrottle:
      out = FitThrottleFromLogs(request);
      break;
    case SlotFitter::kForms:
      out = FitFormsFromLogs(request);
      break;
    default:
      throw InputError(fmt::format(
          "fit: the {} slot is fitted from time series with a parameter set: use `mvemcal fit "
          "{}`",
          request.slot->name, request.slot->name));
  }
  AddRelaxedWarnings(request.logs, &out.result.warnings);
  return out;
}

}  // namespace mvemcal
