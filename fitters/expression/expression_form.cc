#include "fitters/expression/expression_form.h"

#include <fmt/format.h>

#include <algorithm>

#include "common/error.h"
#include "fitters/expression/expression.h"

namespace mvemcal {

std::shared_ptr<FormInfo> MakeExpressionForm(const std::string& text, Slot slot,
                                             const std::map<std::string, double>& start) {
  std::string output;
  std::vector<std::string> variables;  // bound in this order to the form's input vector
  std::vector<Signal> inputs;
  if (slot == Slot::kThrottleAngle) {
    output = "g";
    variables = {"phi", "phi_deg"};
    inputs = {{"throttle_angle", "rad", "rad", 0.12217304763960307, 1.5707963267948966}};
  } else if (slot == Slot::kPressure) {
    output = "f";
    variables = {"pr"};
    inputs = {{"pressure_ratio", "-", "-", 0.05, 1.0}};
  } else {
    throw InputError(
        fmt::format("--expr: user-defined forms are for the throttle_angle (g = ...) "
                    "and pressure (f = ...) slots so far, not {}",
                    SlotName(slot)));
  }
  auto expression = std::make_shared<Expression>(Expression::Parse(text, "--expr"));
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
  info->id = "expr:" + text;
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
  info->outputs = {{output, "-", "-", 0.0, slot == Slot::kPressure ? 1.0 : kInf}};
  const bool angle = slot == Slot::kThrottleAngle;
  info->evaluate = [expression, angle](const Constants&, const double* p, const double* x,
                                       double* y) {
    const double vars[2] = {x[0], angle ? x[0] * kRadToDeg : 0.0};
    y[0] = expression->Evaluate(p, vars);
  };
  info->evaluate_fit_jet = [expression, angle](const Constants&, const FitJet* p, const FitJet* x,
                                               FitJet* y) {
    const double vars[2] = {x[0].a, angle ? x[0].a * kRadToDeg : 0.0};
    y[0] = expression->Evaluate(p, vars);
  };
  info->evaluate_many = [expression, angle](const Constants&, const double* p, const double* x,
                                            size_t n, size_t stride, double* y) {
    for (size_t i = 0; i < n; ++i) {
      const double vars[2] = {x[i * stride], angle ? x[i * stride] * kRadToDeg : 0.0};
      y[i] = expression->Evaluate(p, vars);
    }
  };
  return info;
}

}  // namespace mvemcal
