#include "sim/slot_function.h"

#include <fmt/format.h>

#include <array>
#include <type_traits>

#include "model/common/demand.h"
#include "model/common/error.h"
#include "model/tables/lookup_table.h"

namespace mvemcal {

SimSignal SimSignalFromName(const std::string& name, const std::string& form_id) {
  static const std::pair<const char*, SimSignal> kNames[] = {
      {"engine_speed", SimSignal::kEngineSpeed},
      {"manifold_pressure", SimSignal::kManifoldPressure},
      {"manifold_temperature", SimSignal::kManifoldTemperature},
      {"lambda", SimSignal::kLambda},
      {"spark_advance", SimSignal::kSparkAdvance},
      {"ambient_pressure", SimSignal::kAmbientPressure},
      {"ambient_temperature", SimSignal::kAmbientTemperature},
      {"throttle_angle", SimSignal::kThrottleAngle},
      {"pressure_ratio", SimSignal::kPressureRatio},
      {"air_mass_flow", SimSignal::kEngineFlow},
      {"throttle_inlet_pressure", SimSignal::kThrottleInletPressure},
      {"throttle_inlet_temperature", SimSignal::kThrottleInletTemperature},
      {"exhaust_pressure", SimSignal::kExhaustPressure},
  };
  for (const auto& [n, s] : kNames) {
    if (name == n) return s;
  }
  throw InputError(fmt::format("the simulator cannot feed input '{}' of {}", name, form_id));
}

SlotFunction SlotFunction::FromForm(const FormInfo& form, std::vector<double> params,
                                    std::shared_ptr<const FormInfo> owner) {
  if (params.size() != form.params.size()) {
    throw InputError(fmt::format("{} takes {} parameters, the parameter set gives {}", form.id,
                                 form.params.size(), params.size()));
  }
  SlotFunction f;
  f.kind_ = Kind::kForm;
  f.id_ = form.id;
  f.form_ = &form;
  f.owner_ = std::move(owner);
  f.outputs_ = std::max<size_t>(1, form.outputs.size());
  for (const Signal& s : form.inputs) {
    f.inputs_.push_back(static_cast<int>(SimSignalFromName(s.name, form.id)));
  }
  f.set_params(std::move(params));
  return f;
}

void SlotFunction::set_params(std::vector<double> params) {
  params_ = std::move(params);
  params_jet_.clear();
  for (double v : params_) params_jet_.push_back(FitJet(v));
  if (kind_ == Kind::kTable1D || kind_ == Kind::kTable2D) cells_ = params_;
}

void SlotFunction::SeedJet(const std::function<int(const std::string&, size_t)>& direction) {
  for (size_t i = 0; i < params_.size(); ++i) {
    const int k = source_slot_.empty() ? -1 : direction(source_slot_, source_offset_ + i);
    params_jet_[i] = k >= 0 ? FitJet(params_[i], k) : FitJet(params_[i]);
  }
}

SlotFunction SlotFunction::Table2D(std::string id, SimSignal x, SimSignal y, std::vector<double> xs,
                                   std::vector<double> ys, std::vector<double> cells) {
  table_internal::CheckNodes(xs, "x");
  table_internal::CheckNodes(ys, "y");
  if (cells.size() != xs.size() * ys.size()) {
    throw std::invalid_argument("Table2D: cells do not match the axes of " + id);
  }
  SlotFunction f;
  f.kind_ = Kind::kTable2D;
  f.id_ = std::move(id);
  f.inputs_ = {static_cast<int>(x), static_cast<int>(y)};
  f.xs_ = std::move(xs);
  f.ys_ = std::move(ys);
  f.set_params(std::move(cells));
  return f;
}

SlotFunction SlotFunction::Table1D(std::string id, SimSignal x, std::vector<double> xs,
                                   std::vector<double> values) {
  table_internal::CheckNodes(xs, "x");
  if (values.size() != xs.size()) {
    throw std::invalid_argument("Table1D: values do not match the axis of " + id);
  }
  SlotFunction f;
  f.kind_ = Kind::kTable1D;
  f.id_ = std::move(id);
  f.inputs_ = {static_cast<int>(x)};
  f.xs_ = std::move(xs);
  f.set_params(std::move(values));
  return f;
}

template <typename T>
T SlotFunction::Eval(const Constants& c, const T* signals) const {
  MVEMCAL_DEMAND(kind_ != Kind::kNone && "SlotFunction: evaluated before it was set");
  MVEMCAL_DEMAND(inputs_.size() <= 8 && (kind_ != Kind::kForm || outputs_ <= 8));
  switch (kind_) {
    case Kind::kForm: {
      T x[8], y[8];
      for (size_t k = 0; k < inputs_.size(); ++k) x[k] = signals[inputs_[k]];
      if constexpr (std::is_same_v<T, double>) {
        form_->evaluate(c, params_.data(), x, y);
      } else {
        form_->evaluate_fit_jet(c, params_jet_.data(), x, y);
      }
      return y[0];
    }
    case Kind::kTable1D:
      return Interpolate1D(xs_.data(), static_cast<int>(xs_.size()), cells_.data(),
                           signals[inputs_[0]]);
    case Kind::kTable2D:
      return Interpolate2D(xs_.data(), static_cast<int>(xs_.size()), ys_.data(),
                           static_cast<int>(ys_.size()), cells_.data(), signals[inputs_[0]],
                           signals[inputs_[1]]);
    case Kind::kNone:
      break;
  }
  throw std::logic_error("an empty slot function was evaluated");
}

double SlotFunction::operator()(const Constants& c, const double* signals) const {
  return Eval(c, signals);
}

FitJet SlotFunction::operator()(const Constants& c, const FitJet* signals) const {
  return Eval(c, signals);
}

}  // namespace mvemcal
