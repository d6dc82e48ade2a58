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

}  // namespace

FitResult FitCustom(const CustomFitRequest& request, CustomFitRows* rows) {
  Expression model = Expression::Parse(request.expression, "--expr");
  if (model.target().empty()) {
    throw InputError("--expr: expected 'response = model', e.g. \"y = b1*(1-exp(-b2*x))\"");
  }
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
  // The target side is an expression of the data alone.
  Expression target = Expression::Parse(model.target(), "--expr (left side)");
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
  std::vector<std::string> columns = variables;
  if (!request.weights.empty()) columns.push_back(request.weights);
  for (const std::string& p : parameters) {
    if (std::find(model.names().begin(), model.names().end(), p) == model.names().end()) {
      throw InputError(fmt::format("--start: parameter {} does not appear in the expression", p));
    }
  }
  // Names that are neither parameters nor columns get one clear message.
  {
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
  const NumericTable table = ReadNumericTable(request.data, columns, /*extended=*/true);
  model.Bind(parameters, variables);
  target.Bind({}, variables);

  const size_t n = table.rows();
  const size_t width = std::max<size_t>(1, variables.size());
  std::vector<double> data(n * width, 0.0);
  std::vector<long double> data_extended(n * width, 0.0L);
  for (size_t v = 0; v < variables.size(); ++v) {
    const Column& c = table.columns.at(variables[v]);
    const std::vector<long double>& ce = table.extended.at(variables[v]);
    for (size_t i = 0; i < n; ++i) {
      data[i * width + v] = c[i];
      data_extended[i * width + v] = ce[i];
    }
  }
  std::vector<double> observed(n);
  std::vector<long double> observed_extended(n);
  for (size_t i = 0; i < n; ++i) {
    observed_extended[i] =
        target.Evaluate(static_cast<const long double*>(nullptr), &data_extended[i * width]);
    observed[i] = target.Evaluate(static_cast<const double*>(nullptr), &data[i * width]);
    if (!std::isfinite(observed[i])) {
      throw InputError(table.path, table.lines[i], 0,
                       fmt::format("the response {} is not finite on this row", model.target()));
    }
  }
  std::vector<double> weights;
  if (!request.weights.empty()) {
    const Column& w = table.columns.at(request.weights);
    weights.assign(w.begin(), w.end());
    for (size_t i = 0; i < n; ++i) {
      if (!(weights[i] >= 0.0)) {
        throw InputError(table.path, table.lines[i], 0,
                         fmt::format("weight {} must not be negative", weights[i]));
      }
    }
  }
  if (rows != nullptr) {
    rows->observed = observed;
    for (const std::string& v : variables) {
      const Column& c = table.columns.at(v);
      rows->variables.push_back({v, std::vector<double>(c.begin(), c.end())});
    }
  }
  const std::vector<ParameterSpec> specs = CustomSpecs(request);
  ExpressionModel row_model(std::move(model), parameters.size(), std::move(data),
                            std::move(data_extended), width, std::move(observed),
                            std::move(observed_extended), std::move(weights));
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
