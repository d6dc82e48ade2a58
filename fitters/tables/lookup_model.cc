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

namespace mvemcal {
namespace {

std::vector<double> Linspace(double a, double b, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(a + (b - a) * i / (n - 1));
  return v;
}

}  // namespace

Mvem LookupTableModel(const Dataset& dataset) {
  const EngineSpec& e = dataset.engine;
  Mvem m = Mvem::FromEngine(e);
  const Constants c = e.FormConstants();
  auto need = [&](const std::string& slot) {
    const std::vector<DynoLog> logs = dataset.LogsFor(slot);
    if (logs.empty()) {
      throw InputError(dataset.directory, 0, 0,
                       fmt::format("the lookup-table model needs a log feeding {}", slot));
    }
    return logs;
  };
  {
    need("throttle");
    // Every throttle log, each set of measurements once (a twin would count its points twice).
    const ThrottlePoints tp = ThrottlePointsFromLogs(dataset.DistinctLogsFor("throttle", nullptr),
                                                     e.ambient_pressure, e.ambient_temperature, {});
    std::vector<double> z, w;
    for (size_t i = 0; i < tp.size(); ++i) {
      z.push_back(tp.flow[i] / tp.ambient_factor[i]);
      const double f = std::max(std::abs(tp.flow[i]), 1e-3);
      w.push_back(1.0 / (f * f));
    }
    // The angle axis spans the engine's throttle travel (engine.json), the pressure ratio its
    // physical range [0, 1], denser towards 1 where the flow function is steep.
    const std::vector<double> angles = Linspace(c.closed_angle, c.open_angle, 15);
    const std::vector<double> prs = {0.0,  0.2, 0.4,  0.5,  0.6,  0.7, 0.8,
                                     0.85, 0.9, 0.94, 0.97, 0.99, 1.0};
    const PenalisedFit t = SmoothTable2D(angles, prs, tp.angle, tp.pressure_ratio, z, w);
    m.throttle().kind = ThrottleSubmodel::Kind::kTable;
    m.throttle().id = "table(angle, Pm/P0)";
    m.throttle().table = SlotFunction::Table2D(
        "throttle table", SimSignal::kThrottleAngle, SimSignal::kPressureRatio, angles, prs,
        std::vector<double>(t.beta.data(), t.beta.data() + t.beta.size()));
  }
  {
    SlotFitRequest r;
    r.slot = "ve";
    r.form = "ve.map";
    const FitResult fit = FitSlot(SteadyPointsOf(need("ve"), LogKind::kFired), e, r);
    std::vector<double> cells;
    for (const ParameterEstimate& p : fit.params) cells.push_back(p.value);
    m.ve() =
        SlotFunction::Table2D("eta_v table", SimSignal::kEngineSpeed, SimSignal::kManifoldPressure,
                              fit.grid.speed, fit.grid.pressure, cells);
  }
  // Losses from motoring: the loss power over (speed, Pm).
  std::vector<OperatingPoint> motoring =
      SteadyPointsOf(dataset.LogsFor("friction"), LogKind::kMotoring);
  if (motoring.empty()) motoring = SteadyPointsOf(dataset.LogsFor("pumping"), LogKind::kMotoring);
  if (motoring.empty()) {
    throw InputError(dataset.directory, 0, 0,
                     "the lookup-table model needs a motoring (fuel cut) log for the losses");
  }
  // The loss and eta_i tables cover the fired envelope (the penalty extends the motoring
  // points' losses there linearly).
  const std::vector<OperatingPoint> fired = SteadyPointsOf(need("thermal"), LogKind::kFired);
  std::vector<OperatingPoint> envelope = fired;
  envelope.insert(envelope.end(), motoring.begin(), motoring.end());
  const MapGrid grid = MapGridOf(envelope);
  const std::vector<double>& speed_nodes = grid.speed;
  const std::vector<double>& pm_nodes = grid.pressure;
  {
    std::vector<double> x, y, z;
    for (const OperatingPoint& p : motoring) {
      x.push_back(p.mean.at("engine_speed"));
      y.push_back(p.mean.at("manifold_pressure"));
      z.push_back(-p.mean.at("brake_torque") * p.mean.at("engine_speed"));
    }
    const PenalisedFit t = SmoothTable2D(speed_nodes, pm_nodes, x, y, z, {});
    m.friction() = SlotFunction::Table2D(
        "loss table", SimSignal::kEngineSpeed, SimSignal::kManifoldPressure, speed_nodes, pm_nodes,
        std::vector<double>(t.beta.data(), t.beta.data() + t.beta.size()));
    m.pumping() = SlotFunction();
  }
  {
    std::vector<double> x, y, z;
    double signals[kSimSignals] = {};
    for (const OperatingPoint& p : fired) {
      const double n = p.mean.at("engine_speed"), pm = p.mean.at("manifold_pressure");
      const double lambda = MeanOr(p, "lambda", 1.0);
      const double fuel = p.mean.count("fuel_mass_flow") != 0
                              ? p.mean.at("fuel_mass_flow")
                              : p.mean.at("air_mass_flow") / (lambda * e.fuel.stoichiometric_afr);
      signals[static_cast<int>(SimSignal::kEngineSpeed)] = n;
      signals[static_cast<int>(SimSignal::kManifoldPressure)] = pm;
      const double loss = m.friction()(c, signals);
      x.push_back(n);
      y.push_back(pm);
      z.push_back((p.mean.at("brake_torque") * n + loss) / (fuel * e.fuel.lower_heating_value));
    }
    const PenalisedFit t = SmoothTable2D(speed_nodes, pm_nodes, x, y, z, {});
    m.eta_i() = SlotFunction::Table2D(
        "eta_i table", SimSignal::kEngineSpeed, SimSignal::kManifoldPressure, speed_nodes, pm_nodes,
        std::vector<double>(t.beta.data(), t.beta.data() + t.beta.size()));
  }
  {
    std::map<double, std::pair<double, int>> by_speed;
    for (const OperatingPoint& p : SteadyPointsOf(need("load"), LogKind::kAll)) {
      auto& [sum, count] = by_speed[p.mean.at("engine_speed")];
      sum += p.mean.at("load_power");
      ++count;
    }
    std::vector<double> xs, ys;
    for (const auto& [n, sc] : by_speed) {
      xs.push_back(n);
      ys.push_back(sc.first / sc.second);
    }
    if (xs.size() < 2) {
      throw InputError(dataset.directory, 0, 0, "the load table needs at least two speeds");
    }
    m.load() = SlotFunction::Table1D("load table", SimSignal::kEngineSpeed, xs, ys);
  }
  return m;
}

}  // namespace mvemcal
