#include "model/forms/registry.h"

#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>

#include "model/common/error.h"
#include "model/forms/all_forms.h"
#include "model/forms/maps.h"

namespace mvemcal {

const char* SlotName(Slot slot) {
  switch (slot) {
    case Slot::kThrottleArea:
      return "throttle_area";
    case Slot::kDischarge:
      return "discharge";
    case Slot::kThrottleAngle:
      return "throttle_angle";
    case Slot::kPressure:
      return "pressure";
    case Slot::kVolumetricEfficiency:
      return "ve";
    case Slot::kThermalEfficiency:
      return "thermal";
    case Slot::kFriction:
      return "friction";
    case Slot::kPumping:
      return "pumping";
    case Slot::kLoad:
      return "load";
    case Slot::kPower:
      return "power";
    case Slot::kFuelFilm:
      return "fuel_film";
    case Slot::kManifold:
      return "manifold";
    case Slot::kEngineFlow:
      return "engine_flow";
    case Slot::kRotational:
      return "rotational";
    case Slot::kSpark:
      return "spark";
  }
  return "?";
}

const char* SlotGroup(Slot slot) {
  switch (slot) {
    case Slot::kThrottleArea:
    case Slot::kDischarge:
    case Slot::kThrottleAngle:
    case Slot::kPressure:
      return "throttle";
    case Slot::kVolumetricEfficiency:
    case Slot::kManifold:
    case Slot::kEngineFlow:
    case Slot::kFuelFilm:
      return "manifold";
    case Slot::kThermalEfficiency:
    case Slot::kFriction:
    case Slot::kPumping:
    case Slot::kLoad:
    case Slot::kPower:
    case Slot::kRotational:
    case Slot::kSpark:
      return "engine";
  }
  return "?";
}

std::optional<Slot> SlotFromName(std::string_view name) {
  for (Slot slot : kAllSlots) {
    if (name == SlotName(slot)) return slot;
  }
  if (name == "fuel-film") return Slot::kFuelFilm;
  return std::nullopt;
}

std::string DefaultFormId(Slot family) {
  switch (family) {
    case Slot::kThrottleArea:
      return "area.moskwa";
    case Slot::kDischarge:
      return "cd.constant";
    case Slot::kThrottleAngle:
      return "g.cos3";
    case Slot::kPressure:
      return "f.crossley_cook";
    case Slot::kVolumetricEfficiency:
      return "ve.hendricks_linear";
    case Slot::kThermalEfficiency:
      return "eta_i.hendricks";
    case Slot::kFriction:
      return "friction.hendricks";
    // The physics' sign (4.82's regression goes negative below 4.7 krpm).
    case Slot::kPumping:
      return "pumping.gas_exchange";
    case Slot::kLoad:
      return "load.cubic";
    case Slot::kSpark:
      return "spark.map";
    case Slot::kFuelFilm:
      return "fuel_film.aquino";
    default:
      return FormsOf(family).front()->id;
  }
}

std::vector<Slot> SlotsOfGroup(std::string_view group) {
  std::vector<Slot> out;
  for (Slot slot : kAllSlots) {
    if (group == SlotGroup(slot)) out.push_back(slot);
  }
  return out;
}

std::vector<double> FormInfo::DefaultParams() const {
  std::vector<double> out;
  out.reserve(params.size());
  for (const Parameter& p : params) out.push_back(p.value);
  return out;
}

double FormInfo::Evaluate1(const Constants& c, const std::vector<double>& p,
                           const std::vector<double>& x) const {
  std::vector<double> y(outputs.size());
  evaluate(c, p.data(), x.data(), y.data());
  return y.at(0);
}

std::vector<double> DefaultMapSpeedNodes() {
  std::vector<double> out;
  for (int rpm = 1000; rpm <= 6000; rpm += 1000) out.push_back(rpm / kRadPerSecToRpm);
  return out;
}

std::vector<double> DefaultMapPressureNodes() {
  std::vector<double> out;
  for (int kpa = 20; kpa <= 100; kpa += 20) out.push_back(kpa * 1e3);
  return out;
}

std::string MapCellName(double speed, double pressure) {
  return fmt::format("cell_{:g}rpm_{:g}kPa", std::round(speed * kRadPerSecToRpm),
                     std::round(pressure * kPaToKpa * 10.0) / 10.0);
}

namespace {

template <size_t N>
std::vector<Parameter> ToParameters(const std::array<ParamSpec, N>& specs) {
  std::vector<Parameter> out;
  for (const ParamSpec& s : specs) out.push_back({s.name, s.unit, s.value, s.lower, s.upper});
  return out;
}

template <size_t N>
std::vector<Signal> ToSignals(const std::array<SignalSpec, N>& specs) {
  std::vector<Signal> out;
  for (const SignalSpec& s : specs) {
    out.push_back({s.name, s.si_unit, s.form_unit, s.lower, s.upper});
  }
  return out;
}

template <typename Form, typename = void>
struct NormalisedOf {
  static constexpr bool value = false;
};
template <typename Form>
struct NormalisedOf<Form, std::void_t<decltype(Form::kNormalised)>> {
  static constexpr bool value = Form::kNormalised;
};

template <typename Form, typename = void>
struct LinearOf {
  static constexpr bool value = false;
};
template <typename Form>
struct LinearOf<Form, std::void_t<decltype(Form::kLinearInParams)>> {
  static constexpr bool value = Form::kLinearInParams;
};

// The scalar a linear form's basis is evaluated in: a value and its gradient in the
// parameters, like a ceres::Jet, but a function of it (cos, sin) acts on the value alone. That
// is exact for a form linear in its parameters, whose nonlinear functions can only see the
// inputs and constants (gradient zero), and it spares the sincos a Jet's cos computes for the
// derivative that is zero anyway: a third of the throttle fast path's time.
template <int K>
struct BasisScalar {
  double a = 0.0;
  Eigen::Matrix<double, K, 1> v = Eigen::Matrix<double, K, 1>::Zero();
  BasisScalar() = default;
  BasisScalar(double value) : a(value) {}  // NOLINT: implicit, as double -> Jet
  BasisScalar(double value, const Eigen::Matrix<double, K, 1>& g) : a(value), v(g) {}
};
template <int K>
inline BasisScalar<K> operator+(const BasisScalar<K>& x, const BasisScalar<K>& y) {
  return {x.a + y.a, x.v + y.v};
}
template <int K>
inline BasisScalar<K> operator-(const BasisScalar<K>& x, const BasisScalar<K>& y) {
  return {x.a - y.a, x.v - y.v};
}
template <int K>
inline BasisScalar<K> operator-(const BasisScalar<K>& x) {
  return {-x.a, -x.v};
}
template <int K>
inline BasisScalar<K> operator*(const BasisScalar<K>& x, const BasisScalar<K>& y) {
  return {x.a * y.a, x.a * y.v + y.a * x.v};
}
template <int K>
inline BasisScalar<K> operator/(const BasisScalar<K>& x, const BasisScalar<K>& y) {
  const double inv = 1.0 / y.a;
  return {x.a * inv, (x.v - x.a * inv * y.v) * inv};
}
#define MVEMCAL_BASIS_MIXED(op)                                   \
  template <int K>                                                \
  BasisScalar<K> operator op(const BasisScalar<K>& x, double y) { \
    return x op BasisScalar<K>(y);                                \
  }                                                               \
  template <int K>                                                \
  BasisScalar<K> operator op(double x, const BasisScalar<K>& y) { \
    return BasisScalar<K>(x) op y;                                \
  }
MVEMCAL_BASIS_MIXED(+)
MVEMCAL_BASIS_MIXED(-)
MVEMCAL_BASIS_MIXED(*)
MVEMCAL_BASIS_MIXED(/)
#undef MVEMCAL_BASIS_MIXED
template <int K>
BasisScalar<K> cos(const BasisScalar<K>& x) {
  return BasisScalar<K>(std::cos(x.a));
}
template <int K>
BasisScalar<K> sin(const BasisScalar<K>& x) {
  return BasisScalar<K>(std::sin(x.a));
}
template <int K>
double ScalarPart(const BasisScalar<K>& x) {
  return x.a;
}

// Value and Jacobian of a static form with one ceres::Jet sized at compile time to hold
// every parameter and input (as a fitter's AutoDiffCostFunction would size it).
template <typename Form>
void EvaluateWithJet(const Constants& c, const double* p, const double* x, double* y, double* dy_dp,
                     double* dy_dx) {
  constexpr int kP = static_cast<int>(Form::kParams.size());
  constexpr int kI = static_cast<int>(Form::kInputs.size());
  constexpr int kO = static_cast<int>(Form::kOutputs.size());
  constexpr int kN = std::max(1, kP + kI);
  using J = ceres::Jet<double, kN>;
  std::array<J, std::max(1, kP)> pj;
  std::array<J, std::max(1, kI)> xj;
  std::array<J, kO> yj;
  for (int i = 0; i < kP; ++i) pj[i] = J(p[i], i);
  for (int i = 0; i < kI; ++i) xj[i] = J(x[i], kP + i);
  Form::Evaluate(c, pj.data(), xj.data(), yj.data());
  for (int o = 0; o < kO; ++o) {
    y[o] = yj[o].a;
    for (int i = 0; i < kP; ++i) {
      if (dy_dp != nullptr) dy_dp[o * kP + i] = yj[o].v[i];
    }
    for (int i = 0; i < kI; ++i) {
      if (dy_dx != nullptr) dy_dx[o * kI + i] = yj[o].v[kP + i];
    }
  }
}

template <typename Form>
FormInfo MakeInfo() {
  FormInfo info;
  info.id = Form::kId;
  info.slot = Form::kSlot;
  info.equation = Form::kEquation;
  info.title = Form::kTitle;
  info.note = Form::kNote;
  info.normalised = NormalisedOf<Form>::value;
  info.params = ToParameters(Form::kParams);
  info.inputs = ToSignals(Form::kInputs);
  info.outputs = ToSignals(Form::kOutputs);
  info.evaluate = [](const Constants& c, const double* p, const double* x, double* y) {
    Form::Evaluate(c, p, x, y);
  };
  info.evaluate_with_jacobian = &EvaluateWithJet<Form>;
  info.evaluate_fit_jet = [](const Constants& c, const FitJet* p, const FitJet* x, FitJet* y) {
    Form::Evaluate(c, p, x, y);
  };
  info.linear_in_params = LinearOf<Form>::value;
  info.evaluate_many = [](const Constants& c, const double* p, const double* x, size_t n,
                          size_t stride, double* y) {
    std::array<double, Form::kOutputs.size()> out{};
    for (size_t i = 0; i < n; ++i) {
      Form::Evaluate(c, p, x + i * stride, out.data());
      y[i] = out[0];
    }
  };
  if constexpr (LinearOf<Form>::value) {
    info.linear_basis = [](const Constants& c, const double* x, size_t n, size_t stride,
                           double* offset, double* basis) {
      constexpr int kP = static_cast<int>(Form::kParams.size());
      constexpr int kI = static_cast<int>(Form::kInputs.size());
      using J = BasisScalar<std::max(1, kP)>;
      std::array<J, std::max(1, kP)> p;
      for (int j = 0; j < kP; ++j) p[j].v[j] = 1.0;
      std::array<J, std::max(1, kI)> xj;
      std::array<J, Form::kOutputs.size()> y;
      for (size_t i = 0; i < n; ++i) {
        for (int k = 0; k < kI; ++k) xj[k] = J(x[i * stride + k]);
        Form::Evaluate(c, p.data(), xj.data(), y.data());
        offset[i] = y[0].a;
        for (int j = 0; j < kP; ++j) basis[i * kP + j] = y[0].v[j];
      }
    };
  }
  return info;
}

template <typename Tuple, size_t... I>
void AppendAll(std::vector<FormInfo>* out, std::index_sequence<I...>) {
  (out->push_back(MakeInfo<std::tuple_element_t<I, Tuple>>()), ...);
}

// A speed x pressure map form. Its derivatives come from ceres::Jet in chunks of 8
// variables (its size is data), the way DynamicAutoDiffCostFunction strides.
FormInfo MakeSpeedPressureMap(std::string id, Slot slot, std::string title, Signal output,
                              double lower, double upper,
                              const std::function<double(double, double)>& default_cell,
                              const MapGrid& grid) {
  FormInfo info;
  info.id = std::move(id);
  info.slot = slot;
  info.equation = "map";
  info.title = std::move(title);
  info.note = "bilinear in (speed, Pm), clamped at the edges; cells are the parameters";
  info.axis_x = grid.speed;
  info.axis_y = grid.pressure;
  for (double n : info.axis_x) {
    for (double pm : info.axis_y) {
      info.params.push_back({MapCellName(n, pm), output.si_unit, default_cell(n, pm), lower, upper});
    }
  }
  info.inputs = {{"engine_speed", "rad/s", "rad/s", 83.77580409572782, 680.678408277788},
                 {"manifold_pressure", "Pa", "Pa", 20e3, 105e3}};
  info.outputs = {std::move(output)};
  const std::vector<double> xs = info.axis_x;
  const std::vector<double> ys = info.axis_y;
  info.evaluate = [xs, ys](const Constants&, const double* p, const double* x, double* y) {
    EvaluateSpeedPressureMap(xs, ys, p, x, y);
  };
  info.evaluate_fit_jet = [xs, ys](const Constants&, const FitJet* p, const FitJet* x, FitJet* y) {
    EvaluateSpeedPressureMap(xs, ys, p, x, y);
  };
  info.linear_in_params = true;  // bilinear weights times cells
  const int np = static_cast<int>(info.params.size());
  info.evaluate_with_jacobian = [xs, ys, np](const Constants&, const double* p, const double* x,
                                             double* y, double* dy_dp, double* dy_dx) {
    constexpr int kStride = 8;
    using J = ceres::Jet<double, kStride>;
    const int total = np + 2;
    std::vector<J> pj(np);
    std::array<J, 2> xj;
    for (int start = 0; start < total; start += kStride) {
      for (int i = 0; i < np; ++i) {
        pj[i] = (i >= start && i < start + kStride) ? J(p[i], i - start) : J(p[i]);
      }
      for (int i = 0; i < 2; ++i) {
        const int k = np + i;
        xj[i] = (k >= start && k < start + kStride) ? J(x[i], k - start) : J(x[i]);
      }
      J yj;
      EvaluateSpeedPressureMap(xs, ys, pj.data(), xj.data(), &yj);
      y[0] = yj.a;
      for (int k = start; k < std::min(total, start + kStride); ++k) {
        if (k < np && dy_dp != nullptr) dy_dp[k] = yj.v[k - start];
        if (k >= np && dy_dx != nullptr) dy_dx[k - np] = yj.v[k - start];
      }
    }
  };
  return info;
}

std::vector<FormInfo> BuildRegistry() {
  std::vector<FormInfo> forms;
  AppendAll<BuiltinForms>(&forms, std::make_index_sequence<std::tuple_size_v<BuiltinForms>>());

  // Maps, with the literature regressions sampled at the nodes as their default cells.
  const Constants seed;
  const MapGrid default_grid{DefaultMapSpeedNodes(), DefaultMapPressureNodes()};
  const FormInfo* hendricks_ve = nullptr;
  const FormInfo* hendricks_eta = nullptr;
  for (const FormInfo& f : forms) {
    if (f.id == HendricksLinearVolumetricEfficiency::kId) hendricks_ve = &f;
    if (f.id == HendricksThermalEfficiency::kId) hendricks_eta = &f;
  }
  const std::vector<double> ve_p = hendricks_ve->DefaultParams();
  const std::vector<double> eta_p = hendricks_eta->DefaultParams();
  FormInfo ve_map = MakeSpeedPressureMap(
      "ve.map", Slot::kVolumetricEfficiency, "volumetric-efficiency map over (n, Pm)",
      {"eta_v", "-", "-", 0.2, 1.3}, 0.0, 1.5, [&](double n, double pm) {
        double y = 0.0;
        const double x[2] = {n, pm};
        HendricksLinearVolumetricEfficiency::Evaluate(seed, ve_p.data(), x, &y);
        return y;
      }, default_grid);
  FormInfo eta_map = MakeSpeedPressureMap(
      "eta_i.map", Slot::kThermalEfficiency, "indicated-efficiency map over (n, Pm)",
      {"eta_i", "-", "-", 0.0, 0.5}, 0.0, 0.7, [&](double n, double pm) {
        // Hendricks at lambda = 1 and MBT spark.
        const double mbt_deg = HendricksThermalEfficiency::MbtAdvanceDeg(
            eta_p.data(), n * kRadPerSecToKrpm, pm * kPaToBar);
        const double x[4] = {n, pm, 1.0, mbt_deg * kDegToRad};
        double y = 0.0;
        HendricksThermalEfficiency::Evaluate(seed, eta_p.data(), x, &y);
        return y;
      }, default_grid);

  // The engine's spark schedule as the logs hold it (the simulator's default spark), with
  // Hendricks' 4.74 schedule at the nodes as its default cells.
  FormInfo spark_map = MakeSpeedPressureMap(
      "spark.map", Slot::kSpark, "spark-advance map over (n, Pm)",
      {"spark_advance", "rad", "deg", -0.2, 1.0}, -0.35, 1.2, [&](double n, double pm) {
        return HendricksThermalEfficiency::MbtAdvanceDeg(eta_p.data(), n * kRadPerSecToKrpm,
                                                         pm * kPaToBar) *
               kDegToRad;
      }, default_grid);

  // Registry order: slot by slot, built-in order within a slot.
  forms.push_back(std::move(ve_map));
  forms.push_back(std::move(eta_map));
  forms.push_back(std::move(spark_map));
  std::stable_sort(forms.begin(), forms.end(), [](const FormInfo& a, const FormInfo& b) {
    return static_cast<int>(a.slot) < static_cast<int>(b.slot);
  });
  return forms;
}

}  // namespace

const std::vector<FormInfo>& FormRegistry() {
  static const std::vector<FormInfo> registry = BuildRegistry();
  return registry;
}

std::shared_ptr<const FormInfo> MapFormOnGrid(const FormInfo& map, const MapGrid& grid) {
  if (!map.is_map()) throw std::logic_error("MapFormOnGrid: " + map.id + " is not a map");
  if (grid.speed.size() < 2 || grid.pressure.size() < 2 ||
      !std::is_sorted(grid.speed.begin(), grid.speed.end()) ||
      !std::is_sorted(grid.pressure.begin(), grid.pressure.end()) ||
      std::adjacent_find(grid.speed.begin(), grid.speed.end()) != grid.speed.end() ||
      std::adjacent_find(grid.pressure.begin(), grid.pressure.end()) != grid.pressure.end()) {
    throw InputError(fmt::format("{}: a map grid needs at least 2 ascending distinct nodes per axis",
                                 map.id));
  }
  const std::vector<double> defaults = map.DefaultParams();
  const Constants c;
  auto default_cell = [&](double n, double pm) {
    const double x[2] = {n, pm};
    double y = 0.0;
    map.evaluate(c, defaults.data(), x, &y);
    return y;
  };
  auto out = std::make_shared<FormInfo>(
      MakeSpeedPressureMap(map.id, map.slot, map.title, map.outputs.at(0), map.params.at(0).lower,
                           map.params.at(0).upper, default_cell, grid));
  out->equation = map.equation;
  out->note = map.note;
  return out;
}

const FormInfo* FindForm(std::string_view id) {
  for (const FormInfo& f : FormRegistry()) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

const FormInfo& RequireForm(std::string_view id, Slot slot) {
  const FormInfo* f = FindForm(id);
  if (f == nullptr || f->slot != slot) {
    std::string list;
    for (const FormInfo* g : FormsOf(slot)) list += (list.empty() ? "" : ", ") + g->id;
    throw InputError(
        fmt::format("unknown {} form '{}': expected one of {}", SlotName(slot), id, list));
  }
  return *f;
}

std::vector<const FormInfo*> FormsOf(Slot slot) {
  std::vector<const FormInfo*> out;
  for (const FormInfo& f : FormRegistry()) {
    if (f.slot == slot) out.push_back(&f);
  }
  return out;
}

}  // namespace mvemcal
