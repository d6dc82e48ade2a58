#include "fitters/custom/custom_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "data/dynolog/dyno_log.h"
#include "model/common/error.h"
#include "model/expression/expression.h"

namespace mvemcal {
namespace {

class ExpressionModel : public RowModel {
 public:
  ExpressionModel(Expression model, size_t num_params, std::vector<double> data,
                  std::vector<long double> data_extended, size_t width,
                  std::vector<double> observed, std::vector<long double> observed_extended,
                  std::vector<double> weights)
      : model_(std::move(model)),
        num_params_(num_params),
        data_(std::move(data)),
        data_extended_(std::move(data_extended)),
        width_(width),
        observed_(std::move(observed)),
        observed_extended_(std::move(observed_extended)),
        weights_(std::move(weights)) {}

  size_t rows() const override { return observed_.size(); }
  size_t num_params() const override { return num_params_; }
  double observed(size_t row) const override { return observed_[row]; }
  long double observed_extended(size_t row) const override { return observed_extended_[row]; }
  double weight(size_t row) const override { return weights_.empty() ? 1.0 : weights_[row]; }
  void Predict(const double* p, size_t begin, size_t end, double* out) const override {
    Run(p, begin, end, out);
  }
  void Predict(const Jet8* p, size_t begin, size_t end, Jet8* out) const override {
    Run(p, begin, end, out);
  }
  bool PredictExtended(const double* p, size_t begin, size_t end, long double* out) const override {
    std::vector<long double> q(p, p + num_params_);
    for (size_t i = begin; i < end; ++i) {
      out[i - begin] = model_.Evaluate(q.data(), &data_extended_[i * width_]);
    }
    return true;
  }
  bool PredictExtended(const LongJet8* p, size_t begin, size_t end, LongJet8* out) const override {
    for (size_t i = begin; i < end; ++i) {
      out[i - begin] = model_.Evaluate(p, &data_extended_[i * width_]);
    }
    return true;
  }

 private:
  template <typename T>
  void Run(const T* p, size_t begin, size_t end, T* out) const {
    for (size_t i = begin; i < end; ++i) out[i - begin] = model_.Evaluate(p, &data_[i * width_]);
  }

  Expression model_;
  size_t num_params_;
  std::vector<double> data_;  // row-major, the bound variables of each row
  std::vector<long double> data_extended_;
  size_t width_;
  std::vector<double> observed_;
  std::vector<long double> observed_extended_;
  std::vector<double> weights_;
};

std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(s.begin());
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

double ParseDouble(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
    throw InputError(fmt::format("{}: '{}' is not a finite number", what, text));
  }
  return v;
}

}  // namespace

namespace {

// "a, b ,c" -> {"a", "b", "c"}: comma-separated items, trimmed, empty ones dropped.
std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    std::string item =
        Trim(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (!item.empty()) items.push_back(std::move(item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return items;
}

}  // namespace

std::vector<std::pair<std::string, double>> ParseAssignments(const std::string& text,
                                                             const std::string& what) {
  std::vector<std::pair<std::string, double>> out;
  for (const std::string& item : SplitList(text)) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw InputError(fmt::format("{}: '{}' must be name=value", what, item));
    }
    const std::string name = Trim(item.substr(0, eq));
    if (name.empty()) throw InputError(fmt::format("{}: '{}' has no name", what, item));
    for (const auto& [n, v] : out) {
      if (n == name) throw InputError(fmt::format("{}: {} given twice", what, name));
    }
    out.push_back({name, ParseDouble(Trim(item.substr(eq + 1)), what + " " + name)});
  }
  return out;
}

std::map<std::string, std::pair<double, double>> ParseBounds(const std::string& text) {
  std::map<std::string, std::pair<double, double>> out;
  for (const std::string& item : SplitList(text)) {
    const size_t eq = item.find('=');
    const size_t colon = item.find(':', eq == std::string::npos ? 0 : eq);
    if (eq == std::string::npos || colon == std::string::npos) {
      throw InputError(fmt::format("--bound: '{}' must be name=lower:upper", item));
    }
    const std::string name = Trim(item.substr(0, eq));
    const std::string lo = Trim(item.substr(eq + 1, colon - eq - 1));
    const std::string hi = Trim(item.substr(colon + 1));
    const double inf = std::numeric_limits<double>::infinity();
    out[name] = {lo.empty() ? -inf : ParseDouble(lo, "--bound " + name),
                 hi.empty() ? inf : ParseDouble(hi, "--bound " + name)};
    if (!(out[name].first < out[name].second)) {
      throw InputError(fmt::format("--bound {}: lower {} is not below upper {}", name, lo, hi));
    }
  }
  return out;
}

namespace {

// The parameters of a custom fit in --start's order, with --fix and --bound applied.
std::vector<ParameterSpec> CustomSpecs(const CustomFitRequest& request) {
  std::vector<ParameterSpec> specs;
  for (const auto& [name, value] : request.start) {
    ParameterSpec s;
    s.name = name;
    s.unit = "-";
    s.start = value;
    if (auto it = request.fixed.find(name); it != request.fixed.end()) {
      s.fixed = true;
      s.start = it->second;
    }
    if (auto it = request.bounds.find(name); it != request.bounds.end()) {
      s.lower = it->second.first;
      s.upper = it->second.second;
      if (s.start < s.lower || s.start > s.upper) {
        throw InputError(fmt::format("--start {} = {:g} is outside its bounds [{:g}, {:g}]", name,
                                     s.start, s.lower, s.upper));
      }
    }
    specs.push_back(s);
  }
  return specs;
}

// The parameters, from --start; every --fix and --bound names one of them.
std::vector<std::string> CustomParameters(const CustomFitRequest& request) {
  std::vector<std::string> parameters;
  for (const auto& [name, value] : request.start) parameters.push_back(name);
  if (parameters.empty()) throw InputError("--start: give a starting value for every parameter");
  for (const auto& [name, value] : request.fixed) {
    if (std::find(parameters.begin(), parameters.end(), name) == parameters.end()) {
      throw InputError(
          fmt::format("--fix: {} is not a parameter (parameters come from --start)", name));
    }
  }
  for (const auto& [name, b] : request.bounds) {
    if (std::find(parameters.begin(), parameters.end(), name) == parameters.end()) {
      throw InputError(fmt::format("--bound: {} is not a parameter", name));
    }
  }
  return parameters;
}

// The data's variables: the model's names that are no parameter, then the target's (which
// must use none).
std::vector<std::string> CustomVariables(const Expression& model, const Expression& target,
                                         const std::vector<std::string>& parameters) {
  std::vector<std::string> variables;
  for (const std::string& name : model.names()) {
    if (std::find(parameters.begin(), parameters.end(), name) == parameters.end())
      variables.push_back(name);
  }
  for (const std::string& name : target.names()) {
    if (std::find(parameters.begin(), parameters.end(), name) != parameters.end()) {
      throw InputError(fmt::format("--expr: the left side uses the parameter {}", name));
    }
    if (std::find(variables.begin(), variables.end(), name) == variables.end())
      variables.push_back(name);
  }
  return variables;
}

// Names that are neither parameters nor columns get one clear message.
void CheckVariablesAreColumns(const CustomFitRequest& request,
                              const std::vector<std::string>& variables) {
  const NumericTable header = ReadNumericTable(request.data, {});
  for (const std::string& name : variables) {
    const bool is_column = std::any_of(
        header.headers.begin(), header.headers.end(),
        [&](const std::string& h) { return h == name || h.substr(0, h.find('[')) == name; });
    if (!is_column) {
      std::string have;
      for (const std::string& h : header.headers) have += (have.empty() ? "" : ", ") + h;
      throw InputError(
          fmt::format("--expr: '{}' is neither a parameter (give it in --start) "
                      "nor a column of {} (columns: {})",
                      name, request.data, have));
    }
  }
}

// The rows as the fit reads them: the variables row by row (`width` a row), the response the
// target gives, each in double and in long double, and the weights.
struct CustomData {
  size_t width = 1;
  std::vector<double> data;
  std::vector<long double> data_extended;
  std::vector<double> observed;
  std::vector<long double> observed_extended;
  std::vector<double> weights;
};

CustomData CustomDataOf(const NumericTable& table, const std::vector<std::string>& variables,
                        const Expression& target, const std::string& response,
                        const std::string& weights_column) {
  CustomData d;
  const size_t n = table.rows();
  const size_t width = std::max<size_t>(1, variables.size());
  d.width = width;
  d.data.assign(n * width, 0.0);
  d.data_extended.assign(n * width, 0.0L);
  for (size_t v = 0; v < variables.size(); ++v) {
    const Column& c = table.columns.at(variables[v]);
    const std::vector<long double>& ce = table.extended.at(variables[v]);
    for (size_t i = 0; i < n; ++i) {
      d.data[i * width + v] = c[i];
      d.data_extended[i * width + v] = ce[i];
    }
  }
  d.observed.resize(n);
  d.observed_extended.resize(n);
  for (size_t i = 0; i < n; ++i) {
    d.observed_extended[i] =
        target.Evaluate(static_cast<const long double*>(nullptr), &d.data_extended[i * width]);
    d.observed[i] = target.Evaluate(static_cast<const double*>(nullptr), &d.data[i * width]);
    if (!std::isfinite(d.observed[i])) {
      throw InputError(table.path, table.lines[i], 0,
                       fmt::format("the response {} is not finite on this row", response));
    }
  }
  if (!weights_column.empty()) {
    const Column& w = table.columns.at(weights_column);
    d.weights.assign(w.begin(), w.end());
    for (size_t i = 0; i < n; ++i) {
      if (!(d.weights[i] >= 0.0)) {
        throw InputError(table.path, table.lines[i], 0,
                         fmt::format("weight {} must not be negative", d.weights[i]));
      }
    }
  }
  return d;
}

}  // namespace

FitResult FitCustom(const CustomFitRequest& request, CustomFitRows* rows) {
  Expression model = Expression::Parse(request.expression, "--expr");
  if (model.target().empty()) {
    throw InputError("--expr: expected 'response = model', e.g. \"y = b1*(1-exp(-b2*x))\"");
  }
  const std::vector<std::string> parameters = CustomParameters(request);
  // The target side is an expression of the data alone.
  Expression target = Expression::Parse(model.target(), "--expr (left side)");
  const std::vector<std::string> variables = CustomVariables(model, target, parameters);
  std::vector<std::string> columns = variables;
  if (!request.weights.empty()) columns.push_back(request.weights);
  for (const std::string& p : parameters) {
    if (std::find(model.names().begin(), model.names().end(), p) == model.names().end()) {
      throw InputError(fmt::format("--start: parameter {} does not appear in the expression", p));
    }
  }
  CheckVariablesAreColumns(request, variables);
  const NumericTable table = ReadNumericTable(request.data, columns, /*extended=*/true);
  model.Bind(parameters, variables);
  target.Bind({}, variables);

  const size_t n = table.rows();
  CustomData d = CustomDataOf(table, variables, target, model.target(), request.weights);
  if (rows != nullptr) {
    rows->observed = d.observed;
    for (const std::string& v : variables) {
      const Column& c = table.columns.at(v);
      rows->variables.push_back({v, std::vector<double>(c.begin(), c.end())});
    }
  }
  const std::vector<ParameterSpec> specs = CustomSpecs(request);
  ExpressionModel row_model(std::move(model), parameters.size(), std::move(d.data),
                            std::move(d.data_extended), d.width, std::move(d.observed),
                            std::move(d.observed_extended), std::move(d.weights));
  std::vector<double> start;
  for (const ParameterSpec& p : specs) start.push_back(p.start);
  if (const size_t bad = FirstNonFiniteRow(row_model, start); bad < n) {
    throw InputError(table.path, table.lines[bad], 0,
                     fmt::format("'{}' is not finite on this row at the start values: check "
                                 "the expression and --start",
                                 request.expression));
  }
  FitResult result = FitLeastSquares(row_model, specs, request.options);
  result.slot = "custom";
  result.form_id = "custom";
  result.expression = request.expression;
  result.inputs.push_back({request.data, Sha256OfFile(request.data)});
  return result;
}

}  // namespace mvemcal
