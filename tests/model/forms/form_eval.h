#pragma once
// Evaluating a static form in double with its literature defaults, for the tests.

#include <array>
#include <vector>

#include "model/forms/constants.h"

namespace mvemcal::testing {

template <typename Form>
std::vector<double> Defaults() {
  std::vector<double> p;
  for (const auto& spec : Form::kParams) p.push_back(spec.value);
  return p;
}

// Output `o` of Form at inputs x (SI), with parameters p (defaults when empty).
template <typename Form>
double Eval(const std::vector<double>& x, std::vector<double> p = {}, const Constants& c = {},
            int o = 0) {
  if (p.empty()) p = Defaults<Form>();
  std::array<double, Form::kOutputs.size()> y{};
  Form::Evaluate(c, p.data(), x.data(), y.data());
  return y[static_cast<size_t>(o)];
}

}  // namespace mvemcal::testing
