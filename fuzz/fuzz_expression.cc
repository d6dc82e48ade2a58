// User expressions (`fit custom --expr`, expr{...} forms): parsed, then evaluated with every
// parameter and variable at 1.5, in double and under a Jet.
#include <ceres/jet.h>

#include <string>
#include <vector>

#include "fuzz/fuzz_input.h"
#include "model/common/error.h"
#include "model/expression/expression.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    mvemcal::Expression e = mvemcal::Expression::Parse(mvemcal::fuzz::Text(data, size), "fuzz");
    // Names starting with a letter up to 'm' are parameters, the others data variables.
    std::vector<std::string> params, variables;
    for (const std::string& name : e.names()) {
      (name.empty() || name[0] <= 'm' ? params : variables).push_back(name);
    }
    e.Bind(params, variables);
    const std::vector<double> p(params.size() + 1, 1.5);
    const std::vector<double> v(variables.size() + 1, 1.5);
    e.Evaluate(p.data(), v.data());
    std::vector<ceres::Jet<double, 4>> pj(p.size(), ceres::Jet<double, 4>(1.5, 0));
    e.Evaluate(pj.data(), v.data());
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
