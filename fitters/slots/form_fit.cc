#include "fitters/slots/form_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "forms/registry.h"

namespace mvemcal {
namespace {

struct Term {
  const FormInfo* form;
  size_t offset;                            // first parameter in the joint vector
  double sign;                              // +1 or -1
  bool times_fuel_power = false;            // multiply by H_f m_f (thermal)
  std::vector<std::vector<double>> inputs;  // per point
};

class SumOfForms : public RowModel {
 public:
  SumOfForms(Constants c, std::vector<Term> terms, std::vector<double> response,
             std::vector<double> fuel_power, size_t num_params)
      : c_(c),
        terms_(std::move(terms)),
        response_(std::move(response)),
        fuel_power_(std::move(fuel_power)),
        num_params_(num_params) {}
  size_t rows() const override { return response_.size(); }
  size_t num_params() const override { return num_params_; }
  double observed(size_t i) const override { return response_[i]; }
  double weight(size_t i) const override { return weights_.empty() ? 1.0 : weights_[i]; }
  void SetWeights(std::vector<double> w) { weights_ = std::move(w); }
  void Predict(const double* p, size_t b, size_t e, double* out) const override {
    for (size_t i = b; i < e; ++i) {
      double sum = 0.0;
      for (const Term& t : terms_) {
        std::vector<double> y(t.form->outputs.size());
        t.form->evaluate(c_, p + t.offset, t.inputs[i].data(), y.data());
        sum += t.sign * y[0] * (t.times_fuel_power ? fuel_power_[i] : 1.0);
      }
      out[i - b] = sum;
    }
  }
  void Predict(const Jet8* p, size_t b, size_t e, Jet8* out) const override {
    std::vector<Jet8> x, y;
    for (size_t i = b; i < e; ++i) {
      Jet8 sum(0.0);
      for (const Term& t : terms_) {
        x.clear();
        for (double v : t.inputs[i]) x.push_back(Jet8(v));
        y.assign(t.form->outputs.size(), Jet8(0.0));
        t.form->evaluate_fit_jet(c_, p + t.offset, x.data(), y.data());
        sum += t.sign * y[0] * (t.times_fuel_power ? fuel_power_[i] : 1.0);
      }
      out[i - b] = sum;
    }
  }

 private:
  Constants c_;
  std::vector<Term> terms_;
  std::vector<double> response_;
  std::vector<double> fuel_power_;
  size_t num_params_;
  std::vector<double> weights_;
};

double Need(const OperatingPoint& p, const std::string& q, const std::string& slot) {
  const auto it = p.mean.find(q);
  if (it == p.mean.end()) {
    throw InputError(
        fmt::format("the {} fit needs {} in the logs (line {})", slot, q, p.first_line));
  }
  return it->second;
}

std::vector<double> InputsOf(const FormInfo& f, const OperatingPoint& p, const std::string& slot) {
  std::vector<double> x;
  for (const Signal& s : f.inputs) {
    if (s.name == "lambda" && p.mean.count("lambda") == 0) {
      x.push_back(1.0);
    } else {
      x.push_back(Need(p, s.name, slot));
    }
  }
  return x;
}

}  // namespace

FitResult FitSlot(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                  const SlotFitRequest& request) {
  const Constants c = engine.FormConstants();
  std::vector<Term> terms;
  std::vector<ParameterSpec> specs;
  std::vector<double> response, fuel_power;
  auto add_term = [&](const FormInfo& f, double sign, bool fuel) {
    Term t{&f, specs.size(), sign, fuel, {}};
    for (const OperatingPoint& p : points) t.inputs.push_back(InputsOf(f, p, request.slot));
    for (const Parameter& q : f.params) {
      ParameterSpec s{q.name, q.unit, q.value, q.lower, q.upper, false};
      if (auto it = request.fixed.find(q.name); it != request.fixed.end()) {
        s.fixed = true;
        s.start = it->second;
      }
      specs.push_back(s);
    }
    terms.push_back(std::move(t));
  };
  std::string form_id;
  if (request.slot == "ve") {
    const FormInfo& f = RequireForm(request.form.empty() ? "ve.hendricks_linear" : request.form,
                                    Slot::kVolumetricEfficiency);
    add_term(f, 1.0, false);
    for (const OperatingPoint& p : points) {
      const double n_rpm = Need(p, "engine_speed", "ve") * 60.0 / (2.0 * 3.14159265358979323846);
      const double pm = Need(p, "manifold_pressure", "ve");
      const double tm = Need(p, "manifold_temperature", "ve");
      response.push_back(Need(p, "air_mass_flow", "ve") * 120.0 * engine.gas_constant * tm /
                         (engine.DisplacedVolume() * n_rpm * pm));
    }
    form_id = f.id;
  } else if (request.slot == "load") {
    const FormInfo& f =
        RequireForm(request.form.empty() ? "load.cubic" : request.form, Slot::kLoad);
    add_term(f, 1.0, false);
    for (const OperatingPoint& p : points) response.push_back(Need(p, "load_power", "load"));
    form_id = f.id;
  } else if (request.slot == "losses") {
    const FormInfo& fr = RequireForm(request.friction_form, Slot::kFriction);
    const FormInfo& pu = RequireForm(request.pumping_form, Slot::kPumping);
    add_term(fr, 1.0, false);
    add_term(pu, 1.0, false);
    for (const OperatingPoint& p : points) {
      response.push_back(-Need(p, "brake_torque", "losses") * Need(p, "engine_speed", "losses"));
    }
    form_id = fr.id + "+" + pu.id;
  } else if (request.slot == "thermal") {
    const FormInfo& th = RequireForm(request.form.empty() ? "eta_i.hendricks" : request.form,
                                     Slot::kThermalEfficiency);
    const FormInfo& fr = RequireForm(request.friction_form, Slot::kFriction);
    const FormInfo& pu = RequireForm(request.pumping_form, Slot::kPumping);
    add_term(th, 1.0, true);
    add_term(fr, -1.0, false);
    add_term(pu, -1.0, false);
    for (const OperatingPoint& p : points) {
      response.push_back(Need(p, "brake_torque", "thermal") * Need(p, "engine_speed", "thermal"));
      double fuel = 0.0;
      if (p.mean.count("fuel_mass_flow") != 0) {
        fuel = p.mean.at("fuel_mass_flow");
      } else {
        const double lambda = p.mean.count("lambda") != 0 ? p.mean.at("lambda") : 1.0;
        fuel = Need(p, "air_mass_flow", "thermal") / (lambda * engine.fuel.stoichiometric_afr);
      }
      fuel_power.push_back(fuel * engine.fuel.lower_heating_value);
    }
    form_id = th.id + "-" + fr.id + "-" + pu.id;
  } else {
    throw InputError(
        fmt::format("unknown slot '{}' for a form fit: expected ve, load, losses or "
                    "thermal",
                    request.slot));
  }
  for (const auto& [name, value] : request.fixed) {
    if (std::none_of(specs.begin(), specs.end(),
                     [&](const ParameterSpec& s) { return s.name == name; })) {
      throw InputError(fmt::format("--fix: {} is not a parameter of {}", name, form_id));
    }
  }
  size_t free = 0;
  for (const ParameterSpec& s : specs) free += s.fixed ? 0 : 1;
  if (points.size() <= free) {
    throw InputError(fmt::format("the {} fit of {} needs more than {} operating points, got {}",
                                 request.slot, form_id, free, points.size()));
  }
  fuel_power.resize(response.size(), 0.0);
  // The dyno's absorbed power is measured with a relative error: weight by 1 / P^2.
  std::vector<double> weights;
  if (request.slot == "load") {
    for (double p : response) weights.push_back(1.0 / std::max(p * p, 1e-12));
  }
  SumOfForms model(c, std::move(terms), std::move(response), std::move(fuel_power), specs.size());
  model.SetWeights(std::move(weights));
  FitResult result = FitLeastSquares(model, specs, request.least_squares);
  result.slot = request.slot;
  result.form_id = form_id;
  return result;
}

}  // namespace mvemcal
