#include "sim/mvem.h"

#include <fmt/format.h>

#include "model/common/error.h"
#include "model/expression/expression_form.h"
#include "model/forms/form_parts.h"

namespace mvemcal {
namespace {

// A form of a slot entry: registered, or a user expression rebuilt from its id (its
// parameters in order of first appearance, as when it was fitted), owned by `owner`.
struct FormRef {
  const FormInfo* form = nullptr;
  std::shared_ptr<const FormInfo> owner;
  const FormInfo& operator*() const { return *form; }
  const FormInfo* operator->() const { return form; }
};

FormRef Form(const std::string& id, Slot slot, const ParameterSet& set, const std::string& entry,
             const MapGrid& grid = {}) {
  const std::string text = ExpressionOfFormId(id);
  if (!text.empty()) {
    try {
      FormRef r;
      r.owner = MakeExpressionForm(text, slot, {});
      r.form = r.owner.get();
      return r;
    } catch (const InputError& e) {
      throw InputError(set.source, 0, 0, fmt::format("slots.{}: {}", entry, e.what()));
    }
  }
  const FormInfo* f = FindForm(id);
  if (f == nullptr || f->slot != slot) {
    throw InputError(
        set.source, 0, 0,
        fmt::format("slots.{}: '{}' is not a {} form (see `mvemcal forms`)", entry, id, entry));
  }
  if (!f->is_map() || grid.empty()) return {f, nullptr};
  try {
    FormRef r;
    r.owner = MapFormOnGrid(*f, grid);
    r.form = r.owner.get();
    return r;
  } catch (const InputError& e) {
    throw InputError(set.source, 0, 0, fmt::format("slots.{}.grid: {}", entry, e.what()));
  }
}

SlotFunction FromRef(const FormRef& r, std::vector<double> params) {
  return SlotFunction::FromForm(*r.form, std::move(params), r.owner);
}

// The next `count` values of a slot entry, from `*offset` on.
std::vector<double> Take(const SlotParameters& s, size_t count, size_t* offset,
                         const ParameterSet& set) {
  if (*offset + count > s.values.size()) {
    throw InputError(set.source, 0, 0,
                     fmt::format("slots.{}: {} has {} parameters, its forms need more", s.slot,
                                 s.form_id, s.values.size()));
  }
  std::vector<double> v(s.values.begin() + static_cast<std::ptrdiff_t>(*offset),
                        s.values.begin() + static_cast<std::ptrdiff_t>(*offset + count));
  *offset += count;
  return v;
}

// The form's parameters from a slot entry, from `*offset` on (the whole entry without an
// offset), remembering where they came from (Mvem::SeedParameters).
SlotFunction FromSlot(const FormRef& r, const SlotParameters& s, const ParameterSet& set,
                      size_t* offset = nullptr) {
  const size_t first = offset != nullptr ? *offset : 0;
  SlotFunction f =
      FromRef(r, offset != nullptr ? Take(s, r->params.size(), offset, set) : s.values);
  f.set_source(s.slot, first);
  return f;
}

}  // namespace

void Mvem::SeedParameters(const std::function<int(const std::string&, size_t)>& direction) {
  for (SlotFunction* f : {&throttle_.g, &throttle_.f, &throttle_.cd, &throttle_.area, &ve_, &eta_i_,
                          &friction_, &pumping_, &load_, &spark_}) {
    f->SeedJet(direction);
  }
  const int k = throttle_.max_flow_from_set ? direction("throttle", 0) : -1;
  throttle_.max_flow_jet = k >= 0 ? FitJet(throttle_.max_flow, k) : FitJet(throttle_.max_flow);
}

Mvem Mvem::FromEngine(const EngineSpec& engine) {
  Mvem m;
  m.engine_ = engine;
  m.c_ = engine.FormConstants();
  m.manifold_volume_ = engine.manifold_volume;
  m.inertia_ = engine.inertia;
  PidGains gains;
  gains.closed_angle_deg = m.c_.closed_angle * kRadToDeg;
  gains.open_angle_deg = m.c_.open_angle * kRadToDeg;
  m.pid_ = PidController(gains);
  m.throttle_.reference_pressure = engine.ambient_pressure;
  m.throttle_.reference_temperature = engine.ambient_temperature;
  return m;
}

namespace {

// A "table" slot entry as the simulator's lookup table over its named signals.
SlotFunction FromTable(const SlotParameters& s, const ParameterSet& set) {
  const TableAxes& t = s.table;
  if (t.empty() || t.cells() != s.values.size()) {
    throw InputError(
        set.source, 0, 0,
        fmt::format("slots.{}: a table needs its axes and one value per cell", s.slot));
  }
  const std::string id =
      t.y.empty() ? fmt::format("table({})", t.x) : fmt::format("table({}, {})", t.x, t.y);
  const SimSignal x = SimSignalFromName(t.x, id);
  SlotFunction f = t.y.empty() ? SlotFunction::Table1D(id, x, t.x_nodes, s.values)
                               : SlotFunction::Table2D(id, x, SimSignalFromName(t.y, id), t.x_nodes,
                                                       t.y_nodes, s.values);
  f.set_source(s.slot, 0);
  return f;
}

// A slot entry holding one form (or a table) of `slot`'s family.
SlotFunction SingleFromSlot(const SlotParameters& s, Slot slot, const ParameterSet& set) {
  if (s.form_id == kTableFormId) return FromTable(s, set);
  return FromSlot(Form(s.form_id, slot, set, s.slot, s.grid), s, set);
}

}  // namespace

void Mvem::ThrottleFromSet(const ParameterSet& set) {
  const SlotParameters& thr = set.at("throttle");
  throttle_.id = thr.form_id;
  throttle_.reference_pressure = set.engine.ambient_pressure;
  throttle_.reference_temperature = set.engine.ambient_temperature;
  if (thr.form_id == kTableFormId) {
    throttle_.kind = ThrottleSubmodel::Kind::kTable;
    throttle_.table = FromTable(thr, set);
    throttle_.id = throttle_.table.id();
    return;
  }
  const FormParts tp = FormParts::Parse(thr.form_id);
  if (tp.ids.size() != 2 || (tp.kind != FormParts::Kind::kThrottleProduct &&
                             tp.kind != FormParts::Kind::kThrottlePhysical)) {
    throw InputError(
        set.source, 0, 0,
        fmt::format("slots.throttle: form '{}' is not G*F, CD*AREA or table", thr.form_id));
  }
  size_t offset = 0;
  if (tp.kind == FormParts::Kind::kThrottlePhysical) {
    throttle_.kind = ThrottleSubmodel::Kind::kPhysical;
    const FormRef cd = Form(tp.ids[0], Slot::kDischarge, set, "throttle");
    const FormRef area = Form(tp.ids[1], Slot::kThrottleArea, set, "throttle");
    throttle_.cd = FromSlot(cd, thr, set, &offset);
    throttle_.area = FromRef(area, {});
    return;
  }
  throttle_.kind = ThrottleSubmodel::Kind::kProduct;
  const FormRef g = Form(tp.ids[0], Slot::kThrottleAngle, set, "throttle");
  const FormRef f = Form(tp.ids[1], Slot::kPressure, set, "throttle");
  throttle_.max_flow = Take(thr, 1, &offset, set)[0];
  throttle_.max_flow_jet = FitJet(throttle_.max_flow);
  throttle_.max_flow_from_set = true;
  throttle_.g = FromSlot(g, thr, set, &offset);
  throttle_.f = FromSlot(f, thr, set, &offset);
}

void Mvem::ThermalFromSet(const ParameterSet& set) {
  const SlotParameters& th = set.at("thermal");
  spark_vertex_ = SparkVertex::kNone;
  if (th.form_id == kTableFormId) {
    eta_i_ = FromTable(th, set);
  } else {
    const FormParts parts = FormParts::Parse(th.form_id);
    size_t offset = 0;
    const FormRef eta = Form(parts.first(), Slot::kThermalEfficiency, set, "thermal", th.grid);
    eta_i_ = FromSlot(eta, th, set, &offset);
    spark_vertex_ = eta->id == HendricksThermalEfficiency::kId ? SparkVertex::kHendricks
                    : eta->id == NormalisedHendricksThermalEfficiency::kId
                        ? SparkVertex::kNormalisedHendricks
                    : eta->id == WillansThermalEfficiency::kId ? SparkVertex::kWillans
                                                               : SparkVertex::kNone;
    // The thermal fit's own losses when it has them (fitted with eta_i in one problem, from
    // the fired and the motoring points), else the "losses" slot (a motoring fit).
    if (parts.kind == FormParts::Kind::kThermalWithLosses && parts.ids.size() == 3) {
      friction_ = FromSlot(Form(parts.ids[1], Slot::kFriction, set, "thermal"), th, set, &offset);
      pumping_ = FromSlot(Form(parts.ids[2], Slot::kPumping, set, "thermal"), th, set, &offset);
      return;
    }
  }
  if (set.has("losses")) LossesFromSet(set);
}

void Mvem::LossesFromSet(const ParameterSet& set) {
  const SlotParameters& lo = set.at("losses");
  if (lo.form_id == kTableFormId) {
    // One table of the whole loss power.
    friction_ = FromTable(lo, set);
    pumping_ = SlotFunction();
    return;
  }
  const FormParts lp = FormParts::Parse(lo.form_id);
  if (lp.kind != FormParts::Kind::kLosses || lp.ids.size() != 2) {
    throw InputError(
        set.source, 0, 0,
        fmt::format("slots.losses: form '{}' is not FRICTION+PUMPING or table", lo.form_id));
  }
  size_t o = 0;
  friction_ = FromSlot(Form(lp.ids[0], Slot::kFriction, set, "losses"), lo, set, &o);
  pumping_ = FromSlot(Form(lp.ids[1], Slot::kPumping, set, "losses"), lo, set, &o);
}

Mvem Mvem::FromParameterSet(const ParameterSet& set) {
  for (const char* slot : {"throttle", "ve", "thermal"}) set.at(slot);  // the set's error
  Mvem m = FromPartialParameterSet(set);
  if (m.friction_.empty()) {
    throw InputError(set.source, 0, 0,
                     "the parameter set has no losses: neither a \"losses\" slot nor a thermal "
                     "fit with its friction and pumping forms");
  }
  return m;
}

Mvem Mvem::FromPartialParameterSet(const ParameterSet& set) {
  Mvem m = FromEngine(set.engine);
  // A sub-model the set lacks stays absent: evaluating it is a broken invariant
  // (SlotFunction's MVEMCAL_DEMAND), never a placeholder's made-up value.
  if (set.has("throttle")) m.ThrottleFromSet(set);
  if (set.has("ve")) m.ve_ = SingleFromSlot(set.at("ve"), Slot::kVolumetricEfficiency, set);
  if (set.has("thermal")) {
    m.ThermalFromSet(set);
  } else if (set.has("losses")) {
    m.LossesFromSet(set);
  }
  // Without a load slot (a campaign without a load log) the model gives steady states and
  // replays against a measured load; its dyno load power is NaN, so no scenario runs on it.
  if (set.has("load")) m.load_ = SingleFromSlot(set.at("load"), Slot::kLoad, set);
  if (set.has("spark")) m.spark_ = SingleFromSlot(set.at("spark"), Slot::kSpark, set);
  if (set.has("manifold")) m.manifold_volume_ = set.at("manifold").value("manifold_volume");
  if (set.has("rotational")) m.inertia_ = set.at("rotational").value("inertia");
  if (set.has("fuel_film")) {
    const SlotParameters& ff = set.at("fuel_film");
    const FormRef film = Form(ff.form_id, Slot::kFuelFilm, set, "fuel_film");
    if (film.owner) {
      throw InputError(set.source, 0, 0, "slots.fuel_film: user forms are not taken there");
    }
    m.set_fuel_film(*film, ff.values);
  }
  return m;
}

void Mvem::set_fuel_film(const FormInfo& form, std::vector<double> params) {
  if (form.slot != Slot::kFuelFilm || form.outputs.size() != 4 || form.inputs.size() != 4) {
    throw InputError(fmt::format("'{}' is not a fuel-film form", form.id));
  }
  if (params.size() != form.params.size()) {
    throw InputError(
        fmt::format("{} takes {} parameters, got {}", form.id, form.params.size(), params.size()));
  }
  film_inputs_.clear();
  for (const Signal& s : form.inputs) {
    if (s.name == "film_mass" || s.name == "film_flow") {
      film_inputs_.push_back(kFilmStateInput);
    } else if (s.name == "injected_fuel_flow") {
      film_inputs_.push_back(kInjectedFuelInput);
    } else {
      film_inputs_.push_back(static_cast<int>(SimSignalFromName(s.name, form.id)));
    }
  }
  film_ = &form;
  film_params_ = std::move(params);
  film_params_jet_.clear();
  for (double v : film_params_) film_params_jet_.push_back(FitJet(v));
}

SimState Mvem::InitialState(double speed, const MvemInputs& u, double manifold_pressure,
                            double throttle_angle) const {
  SimState x{};
  x[kPm] = std::isnan(manifold_pressure) ? u.inlet_pressure() : manifold_pressure;
  x[kSpeed] = speed;
  x[kIntegral] =
      std::isnan(throttle_angle) ? pid_.gains().closed_angle_deg : throttle_angle * kRadToDeg;
  x[kFilter] = speed * kRadPerSecToRpm;
  x[kTm] = engine_.manifold_temperature;
  if (film_ != nullptr && !eta_i_.empty() && !ve_.empty() && !friction_.empty() && !load_.empty()) {
    // The film in equilibrium with the initial injection: mass X tau m_fi (Aquino), flow
    // X m_fi (Hendricks-Sorenson), from the wall fraction and time constant there.
    SimState dx;
    MvemSignals<double> s;
    CalcTimeDerivatives(x.data(), u, dx.data(), &s);
    const bool mass_state = film_->inputs.front().name == "film_mass";
    x[kFilm] = s.wall_fraction * s.injected_fuel_flow * (mass_state ? s.film_time_constant : 1.0);
  }
  return x;
}

}  // namespace mvemcal
