#include "data/dynolog/slot_table.h"

#include <fmt/format.h>

#include <algorithm>

#include "model/common/demand.h"
#include "model/common/error.h"

namespace mvemcal {
namespace {

std::vector<std::string> ThrottleReads() {
  return {"throttle_angle", "manifold_pressure", "air_mass_flow", "ambient_pressure",
          "ambient_temperature"};
}
std::vector<std::string> LossReads() { return {"engine_speed", "manifold_pressure", "brake_torque"}; }

// The slots of the throttle fit: M_thr g(phi) f(Pm/P0) against the steady air flow.
SlotDescriptor ThrottleSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.logs_of = d.parameters = "throttle";
  d.summary = "Fit M_thr * g(phi) * f(Pm/P0) to throttle-flow points of dyno logs";
  d.family = Slot::kThrottleAngle;
  d.fitter = SlotFitter::kThrottle;
  d.compared = d.manifest = true;
  d.reads = ThrottleReads();
  d.min_rows = 8;
  d.observed = "air_mass_flow";
  return d;
}

// f(Pm/P0) ranked with one g: its fit is the throttle's.
SlotDescriptor PressureSlot() {
  SlotDescriptor d = ThrottleSlot();
  d.name = "pressure";
  d.summary =
      "Fit a pressure-ratio function f(Pm/P0) (with M_thr and a throttle angle function --g) to "
      "throttle-flow points";
  d.family = Slot::kPressure;
  d.parameters = "";
  return d;
}

// eta_v = m_air 120 R Tm / (V_d n Pm).
SlotDescriptor VeSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.logs_of = d.parameters = "ve";
  d.summary = "Fit a volumetric-efficiency form to the air flow of steady points";
  d.family = Slot::kVolumetricEfficiency;
  d.compared = d.manifest = true;
  d.reads = {"engine_speed", "manifold_pressure", "air_mass_flow", "manifold_temperature"};
  d.min_rows = 5;
  d.response = "volumetric efficiency [-]";
  d.metric = "eta_v residual [-]";
  d.observed = "air_mass_flow";
  d.terms = {{Slot::kVolumetricEfficiency}};
  d.response_at = [](const OperatingPoint& p, const EngineSpec& engine) {
    const double n_rpm = NeedMean(p, "engine_speed", "ve") * 60.0 / (2.0 * 3.14159265358979323846);
    const double pm = NeedMean(p, "manifold_pressure", "ve");
    const double tm = NeedMean(p, "manifold_temperature", "ve");
    return NeedMean(p, "air_mass_flow", "ve") * 120.0 * engine.gas_constant * tm /
           (engine.DisplacedVolume() * n_rpm * pm);
  };
  return d;
}

// A friction form, fitted with a pumping form to motoring torque (the losses' problem).
SlotDescriptor FrictionSlot() {
  SlotDescriptor d;
  d.name = d.logs_of = "friction";
  d.summary = "Fit a friction form (with pumping) to motoring (fuel cut) brake torque";
  d.fitted_as = d.parameters = "losses";
  d.family = Slot::kFriction;
  d.compared = d.manifest = true;
  d.reads = LossReads();
  d.feed = SlotFeed::kMotoring;
  d.min_rows = 3;
  d.response = "loss power, motoring [W]";
  d.metric = "loss power residual [W]";
  d.observed = "brake_torque";
  return d;
}

SlotDescriptor PumpingSlot() {
  SlotDescriptor d = FrictionSlot();
  d.name = d.logs_of = "pumping";
  d.summary = "Fit a pumping form (with friction) to motoring (fuel cut) brake torque";
  d.parameters = "";
  d.family = Slot::kPumping;
  return d;
}

// Fired: T_b w = eta_i H_f m_f - P_friction - P_pumping (the Willans structure), with the
// motoring points in the same problem.
SlotDescriptor ThermalSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.logs_of = d.parameters = "thermal";
  d.summary = "Fit eta_i with friction and pumping to fired brake torque (Willans structure)";
  d.family = Slot::kThermalEfficiency;
  d.compared = d.manifest = true;
  d.reads = {"engine_speed", "manifold_pressure", "air_mass_flow", "brake_torque"};
  d.feed = SlotFeed::kFiredAndMotoring;
  d.min_rows = 10;
  d.response = "brake power [W]";
  d.metric = "brake power residual [W]";
  d.observed = "brake_torque";
  d.terms = {
      {Slot::kThermalEfficiency, 1.0, true}, {Slot::kFriction, -1.0}, {Slot::kPumping, -1.0}};
  d.response_at = [](const OperatingPoint& p, const EngineSpec&) {
    return NeedMean(p, "brake_torque", "thermal") * NeedMean(p, "engine_speed", "thermal");
  };
  return d;
}

// The dyno's absorbed power, measured with a relative error.
SlotDescriptor LoadSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.logs_of = d.parameters = "load";
  d.summary = "Fit a load form to the dyno's absorbed power";
  d.family = Slot::kLoad;
  d.compared = d.manifest = true;
  d.reads = {"engine_speed", "load_power"};
  d.min_rows = 3;
  d.response = "load power [W]";
  d.metric = "relative load power residual [-]";
  d.observed = "load_power";
  d.terms = {{Slot::kLoad}};
  d.response_at = [](const OperatingPoint& p, const EngineSpec&) {
    return NeedMean(p, "load_power", "load");
  };
  d.relative = true;
  return d;
}

SlotDescriptor ManifoldSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.logs_of = d.parameters = "manifold";
  d.summary =
      "Fit the manifold volume to a throttle-step log with the parameter set's throttle and ve";
  d.family = Slot::kManifold;
  d.fitter = SlotFitter::kManifold;
  d.manifest = true;
  d.reads = {"time", "throttle_angle", "manifold_pressure", "engine_speed"};
  d.feed = SlotFeed::kTimeSeries;
  d.min_rows = 20;
  return d;
}

SlotDescriptor RotationalSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.logs_of = d.parameters = "rotational";
  d.summary = "Fit the crankshaft inertia to a load-step log (speed, torque, load power)";
  d.family = Slot::kRotational;
  d.fitter = SlotFitter::kRotational;
  d.manifest = true;
  d.reads = {"time", "engine_speed", "brake_torque"};
  d.feed = SlotFeed::kTimeSeries;
  d.min_rows = 20;
  return d;
}

SlotDescriptor FuelFilmSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.logs_of = d.parameters = "fuel_film";
  d.summary =
      "Fit a wall-wetting form to tip-in transients (time, air flow, injected fuel, lambda)";
  d.family = Slot::kFuelFilm;
  d.fitter = SlotFitter::kFuelFilm;
  d.manifest = true;
  d.reads = {"time", "air_mass_flow", "fuel_mass_flow", "lambda"};
  d.feed = SlotFeed::kTimeSeries;
  d.min_rows = 20;
  return d;
}

// Motoring (fuel cut): -T_b w = P_friction + P_pumping, both forms free.
SlotDescriptor LossesSlot() {
  SlotDescriptor d = FrictionSlot();
  d.name = "losses";
  d.summary = "Fit friction and pumping jointly to motoring (fuel cut) brake torque";
  d.compared = d.manifest = false;
  d.terms = {{Slot::kFriction}, {Slot::kPumping}};
  d.response_at = [](const OperatingPoint& p, const EngineSpec&) {
    return -NeedMean(p, "brake_torque", "losses") * NeedMean(p, "engine_speed", "losses");
  };
  return d;
}

// The engine's spark schedule as logged on the fired points (the simulator's default spark).
SlotDescriptor SparkSlot() {
  SlotDescriptor d;
  d.name = d.fitted_as = d.parameters = "spark";
  d.logs_of = "thermal";
  d.family = Slot::kSpark;
  d.reads = {"engine_speed", "manifold_pressure", "spark_advance"};
  d.min_rows = 3;
  d.observed = "spark_advance";
  d.terms = {{Slot::kSpark}};
  d.response_at = [](const OperatingPoint& p, const EngineSpec&) {
    return NeedMean(p, "spark_advance", "spark");
  };
  d.when_absent = "the model's MBT is run instead";
  return d;
}

bool IsLossFamily(Slot family) { return family == Slot::kFriction || family == Slot::kPumping; }

}  // namespace

const std::vector<SlotDescriptor>& SlotTable() {
  static const std::vector<SlotDescriptor> table = {
      ThrottleSlot(),   PressureSlot(), VeSlot(),     FrictionSlot(),
      PumpingSlot(),    ThermalSlot(),  LoadSlot(),   ManifoldSlot(),
      RotationalSlot(), FuelFilmSlot(), LossesSlot(), SparkSlot()};
  return table;
}

bool SlotDescriptor::NamesOneForm() const {
  return std::string(fitted_as) != name || terms.empty() ||
         !std::all_of(terms.begin(), terms.end(),
                      [](const SlotTerm& t) { return IsLossFamily(t.family); });
}

bool SlotDescriptor::TakesCompanion(Slot companion) const {
  const std::vector<SlotTerm>& t = FittedAs(*this).terms;
  const bool has = std::any_of(t.begin(), t.end(),
                               [&](const SlotTerm& term) { return term.family == companion; });
  return has && (!NamesOneForm() || family != companion);
}

const SlotDescriptor* FindSlotDescriptor(const std::string& name) {
  for (const SlotDescriptor& d : SlotTable()) {
    if (name == d.name) return &d;
  }
  return nullptr;
}

const SlotDescriptor& FittedAs(const SlotDescriptor& slot) {
  const SlotDescriptor* d = FindSlotDescriptor(slot.fitted_as);
  MVEMCAL_DEMAND(d != nullptr);
  return *d;
}

std::string SlotNamesList() {
  std::string list;
  for (const SlotDescriptor& d : SlotTable()) {
    if (d.manifest) list += (list.empty() ? "" : ", ") + std::string(d.name);
  }
  return list;
}

std::string ComparedSlotNames() {
  std::vector<std::string> names;
  for (const SlotDescriptor& d : SlotTable()) {
    if (d.compared) names.push_back(d.name);
  }
  std::string list;
  for (size_t i = 0; i < names.size(); ++i) {
    list += (i == 0 ? "" : (i + 1 == names.size() ? " or " : ", ")) + names[i];
  }
  return list;
}

const SlotDescriptor& SlotDescriptorOf(const std::string& name, const std::string& what) {
  if (const SlotDescriptor* d = FindSlotDescriptor(name)) return *d;
  throw InputError(
      fmt::format("{}: unknown slot '{}': expected one of {}", what, name, SlotNamesList()));
}

}  // namespace mvemcal
