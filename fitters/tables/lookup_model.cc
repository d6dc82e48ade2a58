#include "fitters/tables/lookup_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/steady_state.h"
#include "fitters/core/penalised.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/common/error.h"
#include "model/forms/maps.h"
#include "model/tables/lookup_table.h"

namespace mvemcal {
namespace {

std::vector<double> Linspace(double a, double b, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(a + (b - a) * i / (n - 1));
  return v;
}

}  // namespace

namespace {

SlotParameters TableSlot(const std::string& slot, TableAxes axes, const Eigen::VectorXd& cells) {
  SlotParameters s;
  s.slot = slot;
  s.form_id = kTableFormId;
  s.table = std::move(axes);
  s.values.assign(cells.data(), cells.data() + cells.size());
  // A reference, not an estimate to propagate: no covariance (zero), nothing undetermined.
  s.covariance = Eigen::MatrixXd::Zero(cells.size(), cells.size());
  for (size_t i = 0; i < s.values.size(); ++i) s.names.push_back(fmt::format("cell_{}", i));
  return s;
}

}  // namespace

namespace {

std::vector<OperatingPoint> MotoringPoints(const Campaign& campaign) {
  const Dataset& dataset = campaign.dataset();
  std::vector<OperatingPoint> motoring =
      campaign.PointsOf(dataset.LogsFor("friction"), LogKind::kMotoring);
  if (motoring.empty()) {
    motoring = campaign.PointsOf(dataset.LogsFor("pumping"), LogKind::kMotoring);
  }
  return motoring;
}

}  // namespace

std::string LookupTableModelLacks(const Campaign& campaign) {
  for (const char* slot : {"throttle", "ve", "thermal"}) {
    if (campaign.dataset().LogsFor(slot).empty()) return fmt::format("a log feeding {}", slot);
  }
  if (MotoringPoints(campaign).empty()) return "a motoring (fuel cut) log for the losses";
  return "";
}

namespace {

// The logs feeding `slot`; an InputError when there are none.
std::vector<DynoLog> NeededLogs(const Dataset& dataset, const std::string& slot) {
  const std::vector<DynoLog> logs = dataset.LogsFor(slot);
  if (logs.empty()) {
    throw InputError(dataset.directory, 0, 0,
                     fmt::format("the lookup-table model needs a log feeding {}", slot));
  }
  return logs;
}

// The throttle: the flow at the reference inlet over (angle, pressure ratio), a smoothed
// table of every distinct throttle log's points.
SlotParameters ThrottleTable(const Campaign& campaign) {
  const Dataset& dataset = campaign.dataset();
  const EngineSpec& e = dataset.engine;
  const Constants c = e.FormConstants();
  // Every throttle log, each set of measurements once (a twin would count its points twice).
  const ThrottlePoints tp =
      ThrottlePointsFromLogs(dataset.DistinctLogsFor("throttle", nullptr), campaign,
                             e.ambient_pressure, e.ambient_temperature);
  std::vector<double> z, w;
  for (size_t i = 0; i < tp.size(); ++i) {
    z.push_back(tp.flow[i] / tp.ambient_factor[i]);
    const double f = std::max(std::abs(tp.flow[i]), 1e-3);
    w.push_back(1.0 / (f * f));
  }
  // The angle axis spans the engine's throttle travel (engine.json), the pressure ratio its
  // physical range [0, 1], denser towards 1 where the flow function is steep.
  TableAxes axes{"throttle_angle",
                 "pressure_ratio",
                 Linspace(c.closed_angle, c.open_angle, 15),
                 {0.0, 0.2, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.94, 0.97, 0.99, 1.0}};
  const PenalisedFit t =
      SmoothTable2D(axes.x_nodes, axes.y_nodes, tp.angle, tp.pressure_ratio, z, w);
  return TableSlot("throttle", std::move(axes), t.beta);
}

// eta_v: the cells of the ve.map form fitted to the fired points of `logs`.
SlotParameters VeTable(const Campaign& campaign, const std::vector<DynoLog>& logs) {
  SlotFitRequest r;
  r.slot = "ve";
  r.form = "ve.map";
  const FitResult fit =
      FitSlot(campaign.PointsOf(logs, LogKind::kFired), campaign.dataset().engine, r);
  fit.ThrowIfNotFitted();  // LookupTableModelLacks says first what the campaign lacks
  Eigen::VectorXd cells(static_cast<Eigen::Index>(fit.params.size()));
  for (size_t i = 0; i < fit.params.size(); ++i) {
    cells(static_cast<Eigen::Index>(i)) = fit.params[i].value;
  }
  return TableSlot("ve", {"engine_speed", "manifold_pressure", fit.grid.speed, fit.grid.pressure},
                   cells);
}

// The loss power over (speed, Pm) of the motoring points.
SlotParameters LossesTable(const std::vector<OperatingPoint>& motoring, const MapGrid& grid,
                           const TableAxes& speed_pm) {
  std::vector<double> x, y, z;
  for (const OperatingPoint& p : motoring) {
    x.push_back(p.mean.at("engine_speed"));
    y.push_back(p.mean.at("manifold_pressure"));
    z.push_back(-p.mean.at("brake_torque") * p.mean.at("engine_speed"));
  }
  const PenalisedFit t = SmoothTable2D(grid.speed, grid.pressure, x, y, z, {});
  return TableSlot("losses", speed_pm, t.beta);
}

// eta_i over (speed, Pm) of the fired points: brake power plus the losses table's loss, over
// the fuel's power.
SlotParameters ThermalTable(const std::vector<OperatingPoint>& fired, const MapGrid& grid,
                            const TableAxes& speed_pm, const SlotParameters& losses,
                            const EngineSpec& e) {
  std::vector<double> x, y, z;
  for (const OperatingPoint& p : fired) {
    const double n = p.mean.at("engine_speed"), pm = p.mean.at("manifold_pressure");
    const double lambda = MeanOr(p, "lambda", 1.0);
    const double fuel = p.mean.count("fuel_mass_flow") != 0
                            ? p.mean.at("fuel_mass_flow")
                            : p.mean.at("air_mass_flow") / (lambda * e.fuel.stoichiometric_afr);
    const double loss = Interpolate2D(
        grid.speed.data(), static_cast<int>(grid.speed.size()), grid.pressure.data(),
        static_cast<int>(grid.pressure.size()), losses.values.data(), n, pm);
    x.push_back(n);
    y.push_back(pm);
    z.push_back((p.mean.at("brake_torque") * n + loss) / (fuel * e.fuel.lower_heating_value));
  }
  const PenalisedFit t = SmoothTable2D(grid.speed, grid.pressure, x, y, z, {});
  return TableSlot("thermal", speed_pm, t.beta);
}

// The dyno's load power over speed: the mean of the points at each logged speed.
SlotParameters LoadTable(const Campaign& campaign, const std::vector<DynoLog>& logs) {
  std::map<double, std::pair<double, int>> by_speed;
  for (const OperatingPoint& p : campaign.PointsOf(logs, LogKind::kAll)) {
    auto& [sum, count] = by_speed[p.mean.at("engine_speed")];
    sum += p.mean.at("load_power");
    ++count;
  }
  TableAxes axes;
  axes.x = "engine_speed";
  Eigen::VectorXd values(static_cast<Eigen::Index>(by_speed.size()));
  for (const auto& [n, sc] : by_speed) {
    values(static_cast<Eigen::Index>(axes.x_nodes.size())) = sc.first / sc.second;
    axes.x_nodes.push_back(n);
  }
  if (axes.x_nodes.size() < 2) {
    throw InputError(campaign.dataset().directory, 0, 0,
                     "the load table needs at least two speeds");
  }
  return TableSlot("load", std::move(axes), values);
}

}  // namespace

ParameterSet LookupTableParameters(const Campaign& campaign) {
  const Dataset& dataset = campaign.dataset();
  const EngineSpec& e = dataset.engine;
  ParameterSet set;
  set.engine = e;
  set.source = dataset.directory + " (lookup tables)";
  NeededLogs(dataset, "throttle");
  set.slots["throttle"] = ThrottleTable(campaign);
  set.slots["ve"] = VeTable(campaign, NeededLogs(dataset, "ve"));
  // Losses from motoring: the loss power over (speed, Pm).
  const std::vector<OperatingPoint> motoring = MotoringPoints(campaign);
  if (motoring.empty()) {
    throw InputError(dataset.directory, 0, 0,
                     "the lookup-table model needs a motoring (fuel cut) log for the losses");
  }
  // The loss and eta_i tables cover the fired envelope (the penalty extends the motoring
  // points' losses there linearly).
  const std::vector<OperatingPoint> fired =
      campaign.PointsOf(NeededLogs(dataset, "thermal"), LogKind::kFired);
  std::vector<OperatingPoint> envelope = fired;
  envelope.insert(envelope.end(), motoring.begin(), motoring.end());
  const MapGrid grid = MapGridOf(envelope, e.map_grid);
  const TableAxes speed_pm{"engine_speed", "manifold_pressure", grid.speed, grid.pressure};
  set.slots["losses"] = LossesTable(motoring, grid, speed_pm);
  set.slots["thermal"] = ThermalTable(fired, grid, speed_pm, set.slots.at("losses"), e);
  set.slots["load"] = LoadTable(campaign, NeededLogs(dataset, "load"));
  return set;
}

}  // namespace mvemcal
