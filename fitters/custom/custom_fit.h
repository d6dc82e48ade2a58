#pragma once
// `mvemcal fit custom`: any expression over named CSV columns, fitted by least squares with
// exact derivatives (the expression program evaluated under ceres::Jet).
//   y = b1*(1-exp(-b2*x))        --start b1=500,b2=1e-4
// The left side may itself be an expression of the data (NIST Nelson: log[y] = ...).

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "fitters/core/fit_result.h"
#include "fitters/core/least_squares.h"

namespace mvemcal {

struct CustomFitRequest {
  std::string data;                                   // CSV path
  std::string expression;                             // "target = model"
  std::vector<std::pair<std::string, double>> start;  // every parameter, in order
  std::map<std::string, double> fixed;                // parameters held at a value
  std::map<std::string, std::pair<double, double>> bounds;
  std::string weights;  // optional column of weights
  LeastSquaresOptions options;
};

// The rows a custom fit took, for its diagnostics: the response and each variable.
struct CustomFitRows {
  std::vector<double> observed;
  std::vector<std::pair<std::string, std::vector<double>>> variables;
};

FitResult FitCustom(const CustomFitRequest& request, CustomFitRows* rows = nullptr);

// "b1=500,b2=1e-4" -> {{"b1", 500}, {"b2", 1e-4}}; `what` names the option in errors.
std::vector<std::pair<std::string, double>> ParseAssignments(const std::string& text,
                                                             const std::string& what);
// "b1=0:1000,b2=:5" -> bounds (an empty side is unbounded).
std::map<std::string, std::pair<double, double>> ParseBounds(const std::string& text);

}  // namespace mvemcal
