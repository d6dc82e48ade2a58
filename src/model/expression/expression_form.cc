#include "model/expression/expression_form.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <type_traits>

#include "model/common/error.h"
#include "model/expression/expression.h"

namespace mvemcal {

namespace {

// A name the user writes for a signal, in the unit the name says.
struct Variable {
  const char* name;
  const char* signal;
  double scale;  // user unit per SI unit
};
constexpr Variable kEngineVariables[] = {{"n", "engine_speed", kRadPerSecToRpm},
                                         {"n_krpm", "engine_speed", kRadPerSecToKrpm},
                                         {"w", "engine_speed", 1.0},
                                         {"pm", "manifold_pressure", kPaToKpa},
                                         {"pm_bar", "manifold_pressure", kPaToBar},
                                         {"tm", "manifold_temperature", 1.0},
                                         {"lambda", "lambda", 1.0},
                                         {"spark", "spark_advance", kRadToDeg},
                                         {"p_amb", "ambient_pressure", kPaToKpa},
                                         {"p_in", "throttle_inlet_pressure", kPaToKpa},
                                         {"t_in", "throttle_inlet_temperature", 1.0},
                                         {"p_exh", "exhaust_pressure", kPaToKpa}};

Signal SignalNamed(const std::string& name) {
  if (name == "engine_speed") return {name, "rad/s", "rpm", 83.77580409572782, 680.678408277788};
  if (name == "manifold_pressure") return {name, "Pa", "kPa", 20e3, 105e3};
  if (name == "manifold_temperature") return {name, "K", "K", 280.0, 340.0};
  if (name == "lambda") return {name, "-", "-", 0.8, 1.2};
  if (name == "ambient_pressure" || name == "exhaust_pressure") {
    return {name, "Pa", "kPa", 95e3, 105e3};
  }
  if (name == "throttle_inlet_pressure") return {name, "Pa", "kPa", 95e3, 250e3};
  if (name == "throttle_inlet_temperature") return {name, "K", "K", 280.0, 340.0};
  return {name, "rad", "deg", 0.0, 0.87};  // spark_advance
}

// The output of each engine slot's expressions ("eta_v = ...") and its scale to SI.
struct Output {
  Slot slot;
  const char* name;
  const char* unit;
  double to_si;
  double lower, upper;
};
constexpr Output kEngineOutputs[] = {{Slot::kVolumetricEfficiency, "eta_v", "-", 1.0, 0.2, 1.3},
                                     {Slot::kThermalEfficiency, "eta_i", "-", 1.0, 0.0, 0.5},
                                     {Slot::kFriction, "friction_power", "kW", 1e3, 0.0, kInf},
                                     {Slot::kPumping, "pumping_power", "kW", 1e3, 0.0, kInf},
                                     {Slot::kLoad, "load_power", "kW", 1e3, 0.0, kInf}};

}  // namespace

std::string ExpressionFormId(const std::string& text) { return "expr{" + text + "}"; }

std::string ExpressionOfFormId(const std::string& id) {
  if (id.size() < 6 || id.rfind("expr{", 0) != 0 || id.back() != '}') return "";
  return id.substr(5, id.size() - 6);
}

std::vector<std::string> SplitFormId(const std::string& id, char sep) {
  std::vector<std::string> parts(1);
  int depth = 0;
  for (char ch : id) {
    depth += ch == '{' ? 1 : ch == '}' ? -1 : 0;
    if (ch == sep && depth == 0) {
      parts.emplace_back();
    } else {
      parts.back() += ch;
    }
  }
  return parts;
}

std::map<std::string, double> StartValuesFor(const std::string& text,
                                             const std::map<std::string, double>& start) {
  const std::vector<std::string> names = Expression::Parse(text, "--expr").names();
  std::map<std::string, double> own;
  for (const auto& [name, value] : start) {
    if (std::find(names.begin(), names.end(), name) != names.end()) own[name] = value;
  }
  return own;
}

void CheckStartValues(const std::vector<std::string>& texts,
                      const std::map<std::string, double>& start) {
  for (const auto& [name, value] : start) {
    bool found = false;
    for (const std::string& t : texts) found = found || !StartValuesFor(t, {{name, value}}).empty();
    if (!found) throw InputError(fmt::format("--start: {} is not a parameter of any --expr", name));
  }
}

std::string ExpressionVariablesHelp() {
  return "g = ... over phi [rad] or phi_deg; f = ... over pr (Pm/P0); eta_v, eta_i, "
         "friction_power [kW], pumping_power [kW] or load_power [kW] = ... over n [rpm], n_krpm, "
         "w [rad/s], pm [kPa], pm_bar, tm [K], lambda, spark [deg], p_amb [kPa], p_in [kPa] "
         "and t_in [K] (throttle inlet; the ambient where not logged), p_exh [kPa] (exhaust; "
         "the ambient where not logged); every other name is a parameter";
}

std::shared_ptr<FormInfo> MakeExpressionForm(const std::string& text, Slot slot,
                                             const std::map<std::string, double>& start) {
  auto expression = std::make_shared<Expression>(Expression::Parse(text, "--expr"));
  std::string output, output_unit = "-";
  double to_si = 1.0, lower = 0.0, upper = kInf;
  // The variables by name, each reading input `input[k]` times `scale[k]`.
  std::vector<std::string> variables;
  std::vector<int> input_of;
  std::vector<double> scale_of;
  std::vector<Signal> inputs;
  if (slot == Slot::kThrottleAngle) {
    output = "g";
    variables = {"phi", "phi_deg"};
    input_of = {0, 0};
    scale_of = {1.0, kRadToDeg};
    inputs = {{"throttle_angle", "rad", "rad", 0.12217304763960307, 1.5707963267948966}};
  } else if (slot == Slot::kPressure) {
    output = "f";
    upper = 1.0;
    variables = {"pr"};
    input_of = {0};
    scale_of = {1.0};
    inputs = {{"pressure_ratio", "-", "-", 0.05, 1.0}};
  } else {
    const Output* out = nullptr;
    for (const Output& o : kEngineOutputs) out = o.slot == slot ? &o : out;
    if (out == nullptr) {
      throw InputError(
          fmt::format("--expr: user-defined forms are not taken by the {} slot", SlotName(slot)));
    }
    output = out->name;
    output_unit = out->unit;
    to_si = out->to_si;
    lower = out->lower;
    upper = out->upper;
    // Inputs only for the signals the expression reads, in the table's order.
    const std::vector<std::string> names = expression->names();
    for (const Variable& v : kEngineVariables) {
      if (std::find(names.begin(), names.end(), v.name) == names.end()) continue;
      int k = -1;
      for (size_t i = 0; i < inputs.size(); ++i) k = inputs[i].name == v.signal ? int(i) : k;
      if (k < 0) {
        k = static_cast<int>(inputs.size());
        inputs.push_back(SignalNamed(v.signal));
      }
      variables.push_back(v.name);
      input_of.push_back(k);
      scale_of.push_back(v.scale);
    }
  }
  if (expression->target() != output) {
    throw InputError(fmt::format("--expr: a {} form is written \"{} = ...\", got '{}'",
                                 SlotName(slot), output, expression->target()));
  }
  std::vector<std::string> params;
  for (const std::string& name : expression->names()) {
    if (std::find(variables.begin(), variables.end(), name) == variables.end())
      params.push_back(name);
  }
  for (const auto& [name, value] : start) {
    if (std::find(params.begin(), params.end(), name) == params.end()) {
      throw InputError(fmt::format("--start: {} is not a parameter of {}", name, text));
    }
  }
  expression->Bind(params, variables);
  auto info = std::make_shared<FormInfo>();
  info->id = ExpressionFormId(text);
  info->slot = slot;
  info->equation = "user";
  info->title = "user-defined: " + text;
  info->normalised = slot == Slot::kThrottleAngle;
  for (const std::string& p : params) {
    const auto it = start.find(p);
    info->params.push_back({p, "-", it != start.end() ? it->second : 1.0,
                            -std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::infinity()});
  }
  info->inputs = inputs;
  const std::string si_unit = to_si == 1.0 ? output_unit : "W";
  info->outputs = {{output, si_unit, output_unit, lower, upper}};
  // The variables from the inputs, as double or Jet (so a simulator's Jacobian sees dy/dx).
  auto eval = [expression, input_of, scale_of, to_si](const auto* p, const auto* x) {
    using T = std::decay_t<decltype(x[0])>;
    T vars[8];
    for (size_t k = 0; k < input_of.size(); ++k) vars[k] = x[input_of[k]] * scale_of[k];
    return T(expression->Evaluate(p, vars) * to_si);
  };
  info->evaluate = [eval](const Constants&, const double* p, const double* x, double* y) {
    y[0] = eval(p, x);
  };
  info->evaluate_fit_jet = [eval](const Constants&, const FitJet* p, const FitJet* x, FitJet* y) {
    y[0] = eval(p, x);
  };
  info->evaluate_many = [eval](const Constants&, const double* p, const double* x, size_t n,
                               size_t stride, double* y) {
    for (size_t i = 0; i < n; ++i) y[i] = eval(p, x + i * stride);
  };
  return info;
}

}  // namespace mvemcal
