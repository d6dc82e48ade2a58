#include "fitters/slots/fit_all.h"

#include <fmt/format.h>

#include <set>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "fitters/select/calibrate.h"
#include "fitters/slots/form_fit.h"
#include "model/common/error.h"

namespace mvemcal {

FitResult FitSparkMap(const Campaign& campaign) {
  const Dataset& dataset = campaign.dataset();
  std::vector<OperatingPoint> points;
  for (OperatingPoint& p : campaign.PointsOf(dataset.LogsFor(SlotDescriptorOf("spark", "spark map").logs_of),
                                                  LogKind::kFired)) {
    if (p.mean.count("spark_advance") != 0) points.push_back(std::move(p));
  }
  if (points.empty()) {
    return NotFitted(InputError(dataset.directory, 0, 0,
                                "no fired steady point logs spark_advance: no spark map"));
  }
  SlotFitRequest r;
  r.slot = "spark";
  return FitSlot(points, dataset.engine, r);
}

FitAllReport FitAll(const std::string& dir) { return FitAll(LoadDataset(dir)); }

FitAllReport FitAll(const Dataset& dataset) { return FitAll(BuildCampaign(dataset)); }

FitAllReport FitAll(const Campaign& campaign) {
  const Dataset& dataset = campaign.dataset();
  CalibrationOptions o;
  o.command_line = "mvemcal fit all --dataset " + dataset.directory;
  const Calibration cal = Calibrate(campaign, o);
  FitAllReport report;
  report.parameter_set = cal.ToParameterSet(dataset.engine, dataset.directory);
  for (const SlotChoice& c : cal.slots) {
    const CandidateScore* p = c.picked();
    report.text += p == nullptr
                       ? fmt::format("{:<10} {}\n", c.slot, c.why)
                       : fmt::format("{:<10} {:<50} CV RMSE {:.4g}  ({} candidates): {}\n", c.slot,
                                     p->id, p->cv_rmse, c.result.ranked.size(), c.why);
  }
  // The fits made without a comparison: the spark map, the dynamics and the fuel film.
  std::set<std::string> of_choices;
  for (const SlotChoice& c : cal.slots) {
    of_choices.insert(SlotDescriptorOf(c.slot, "fit all").parameters);
  }
  for (const auto& [slot, fit] : cal.fits) {
    if (of_choices.count(slot) == 0) {
      report.text += fmt::format("{:<10} {}\n", slot, fit.form_id);
    }
  }
  for (const std::string& w : cal.warnings) report.text += "warning: " + w + "\n";
  report.not_validated = cal.NotValidated();
  return report;
}

}  // namespace mvemcal
