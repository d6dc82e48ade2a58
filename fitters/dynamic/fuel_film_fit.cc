#include "fitters/dynamic/fuel_film_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

#include "model/common/error.h"
#include "model/common/expected.h"
#include "fitters/core/least_squares.h"
#include "model/forms/registry.h"

namespace mvemcal {
namespace {

constexpr int kState = -1, kInjected = -2;

// The log's columns as the film form reads them.
struct FilmData {
  std::vector<double> time, air, injected, lambda;
  std::vector<int> source;                  // per form input: kState, kInjected or a column
  std::vector<std::vector<double>> column;  // the other inputs' columns
};

// The log's samples for the form, or why the log cannot carry the fit.
Expected<FilmData> DataFor(const DynoLog& log, const EngineSpec& engine, const FormInfo& form) {
  for (const char* q : {"time", "air_mass_flow", "fuel_mass_flow", "lambda"}) {
    if (!log.has(q)) {
      return InputError(log.path, 0, 0, fmt::format("the fuel-film fit needs {} in the log", q));
    }
  }
  FilmData d;
  auto copy = [&](const char* q) {
    const Column& c = log.at(q);
    return std::vector<double>(c.begin(), c.end());
  };
  d.time = copy("time");
  d.air = copy("air_mass_flow");
  d.injected = copy("fuel_mass_flow");
  d.lambda = copy("lambda");
  for (const Signal& s : form.inputs) {
    if (s.name == "film_mass" || s.name == "film_flow") {
      d.source.push_back(kState);
    } else if (s.name == "injected_fuel_flow") {
      d.source.push_back(kInjected);
    } else if (log.has(s.name)) {
      d.source.push_back(static_cast<int>(d.column.size()));
      d.column.push_back(copy(s.name.c_str()));
    } else if (s.name == "manifold_temperature") {
      d.source.push_back(static_cast<int>(d.column.size()));
      d.column.emplace_back(d.time.size(), engine.manifold_temperature);
    } else {
      return InputError(log.path, 0, 0,
                        fmt::format("the fuel-film fit of {} needs {} in the log", form.id, s.name));
    }
  }
  for (size_t i = 1; i < d.time.size(); ++i) {
    if (!(d.time[i] > d.time[i - 1])) {
      return InputError(log.path, i < log.lines.size() ? log.lines[i] : 0, 0,
                        "time must increase from row to row");
    }
  }
  if (d.time.size() < 20) return InputError(log.path, 0, 0, "the fuel-film fit needs 20 samples");
  return d;
}

// Lambda at every sample from the film model driven by the measured injection.
class FuelFilmModel : public RowModel {
 public:
  FuelFilmModel(FilmData data, const FormInfo& form, const Constants& c, double afr)
      : d_(std::move(data)), form_(form), c_(c), afr_(afr) {}

  size_t rows() const override { return d_.time.size(); }
  size_t num_params() const override { return form_.params.size(); }
  double observed(size_t i) const override { return d_.lambda[i]; }
  void Predict(const double* p, size_t b, size_t e, double* out) const override {
    Run(p, b, e, out, form_.evaluate);
  }
  void Predict(const Jet8* p, size_t b, size_t e, Jet8* out) const override {
    Run(p, b, e, out, form_.evaluate_fit_jet);
  }

 private:
  // The form's outputs at state x and sample position i + s (s in [0, 1], inputs linear).
  template <typename T, typename Eval>
  void Outputs(const Eval& eval, const T* p, const T& x, size_t i, double s, T* y) const {
    const size_t j = std::min(i + 1, d_.time.size() - 1);
    T in[4];
    for (size_t k = 0; k < d_.source.size(); ++k) {
      const int src = d_.source[k];
      if (src == kState) {
        in[k] = x;
      } else {
        const std::vector<double>& col = src == kInjected ? d_.injected : d_.column[size_t(src)];
        in[k] = T((1.0 - s) * col[i] + s * col[j]);
      }
    }
    eval(c_, p, in, y);
  }

  template <typename T, typename Eval>
  void Run(const T* p, size_t b, size_t e, T* out, const Eval& eval) const {
    // Equilibrium with the first sample: the film equation is linear in its state.
    T y0[4], y1[4];
    const double probe = std::max(d_.injected[0], 1e-6);
    Outputs(eval, p, T(0.0), 0, 0.0, y0);
    Outputs(eval, p, T(probe), 0, 0.0, y1);
    T x = -y0[0] * probe / (y1[0] - y0[0]);
    for (size_t i = 0; i < e; ++i) {
      T y[4];
      Outputs(eval, p, x, i, 0.0, y);
      if (i >= b) out[i - b] = d_.air[i] / (y[1] * afr_);
      if (i + 1 == d_.time.size()) break;
      const double h = d_.time[i + 1] - d_.time[i];
      T k1 = y[0], k2, k3, k4;
      Outputs(eval, p, T(x + 0.5 * h * k1), i, 0.5, y);
      k2 = y[0];
      Outputs(eval, p, T(x + 0.5 * h * k2), i, 0.5, y);
      k3 = y[0];
      Outputs(eval, p, T(x + h * k3), i, 1.0, y);
      k4 = y[0];
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }

  FilmData d_;
  const FormInfo& form_;
  Constants c_;
  double afr_;
};

const FormInfo& FilmForm(const std::string& id) {
  const FormInfo& f = RequireForm(id, Slot::kFuelFilm);
  if (f.outputs.size() != 4) throw InputError(fmt::format("'{}' is not a fuel-film form", id));
  return f;
}

}  // namespace

std::vector<double> PredictFuelFilmLambda(const DynoLog& log, const EngineSpec& engine,
                                          const std::string& form, const std::vector<double>& p) {
  const FormInfo& f = FilmForm(form);
  const FuelFilmModel model(DataFor(log, engine, f).OrThrow(), f, engine.FormConstants(),
                            engine.fuel.stoichiometric_afr);
  std::vector<double> out(model.rows());
  model.Predict(p.data(), 0, out.size(), out.data());
  return out;
}

FitResult FitFuelFilm(const DynoLog& log, const EngineSpec& engine,
                      const FuelFilmFitRequest& request) {
  const FormInfo& form = FilmForm(request.form);
  Expected<FilmData> read = DataFor(log, engine, form);
  if (!read.ok()) return NotFitted(read.why());
  FilmData data = std::move(read).value();
  std::map<std::string, double> fixed = request.fixed;
  std::vector<std::string> warnings;
  if (form.id == "fuel_film.aquino" && fixed.count("f2") == 0 && fixed.count("f1") == 0) {
    double lo = INFINITY, hi = -INFINITY;
    for (size_t k = 0; k < form.inputs.size(); ++k) {
      if (form.inputs[k].name != "manifold_temperature") continue;
      for (double v : data.column[static_cast<size_t>(data.source[k])]) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    if (hi - lo < 5.0) {
      fixed["f2"] = form.params[1].value;
      warnings.push_back(fmt::format(
          "f2 held at {:g} 1/K: the log's manifold temperature spans {:.2g} K, so tau's "
          "temperature dependence (f1 against f2) is not identifiable",
          form.params[1].value, hi - lo));
    }
  }
  std::vector<ParameterSpec> specs;
  for (const Parameter& q : form.params) {
    ParameterSpec s{q.name, q.unit, q.value, q.lower, q.upper, false};
    if (auto it = fixed.find(q.name); it != fixed.end()) {
      s.fixed = true;
      s.start = it->second;
      fixed.erase(it);
    }
    specs.push_back(s);
  }
  if (!fixed.empty()) {
    throw InputError(
        fmt::format("--fix: {} is not a parameter of {}", fixed.begin()->first, form.id));
  }
  const size_t rows = data.time.size();
  const FuelFilmModel model(std::move(data), form, engine.FormConstants(),
                            engine.fuel.stoichiometric_afr);
  LeastSquaresOptions options;
  options.rows_per_block = rows;  // one simulation over the whole log per evaluation
  options.function_tolerance = options.gradient_tolerance = options.parameter_tolerance = 1e-12;
  FitResult result = FitLeastSquares(model, specs, options);
  result.slot = "fuel_film";
  result.form_id = form.id;
  for (std::string& w : warnings) result.warnings.push_back(std::move(w));
  result.warnings.push_back("residuals and RMSE in lambda");
  if (std::ifstream(log.path).good()) result.inputs.push_back({log.path, Sha256OfFile(log.path)});
  return result;
}

}  // namespace mvemcal
