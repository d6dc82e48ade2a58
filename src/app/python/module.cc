// The Python module `mvemcal` (pybind11): the library's own readers, fitters, comparison and
// simulator for notebooks, the same code the command line runs.
//
//   read_log(path, columns=None, engine=None, relax=None)   -> SI columns
//   fit(slot, data, engine, form=None, columns=None, relax=None, g="g.poly3") -> Fit
//       (FIT.json's fields, covariance, predict(x))
//   compare(slot, data, engine, forms=None, folds=5, seed=1, rank_by="cv_rmse", ...) -> dict
//   simulate(params, scenario=None)                          -> {case: trace columns}
//   forms(slot=None)                                         -> [form descriptions]
//
// Columns are numpy arrays by quantity name (SI: Pa, rad/s, rad, kg/s, W, K), in a pandas
// DataFrame when pandas is installed, else a dict. `data` is a log path, a list of them, or
// such columns (a dict or DataFrame of SI arrays by quantity name). Bad input raises
// mvemcal.InputError (a ValueError) carrying file, line and column.

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "data/dynolog/steady_state.h"
#include "data/scenario/scenario_file.h"
#include "fitters/core/fit_result.h"
#include "fitters/select/candidates.h"
#include "fitters/select/compare.h"
#include "fitters/select/fit_service.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"
#include "model/forms/form_parts.h"
#include "model/forms/registry.h"
#include "model/params/parameter_set.h"
#include "model/units/quantities.h"
#include "model/units/units.h"
#include "mvemcal/version.h"
#include "sim/mvem.h"
#include "sim/simulator.h"

namespace py = pybind11;

namespace mvemcal {
namespace {

py::object ToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const nlohmann::json& e : j) out.append(ToPython(e));
      return std::move(out);
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (const auto& [k, v] : j.items()) out[py::str(k)] = ToPython(v);
      return std::move(out);
    }
    default:
      return py::none();
  }
}

nlohmann::json FromPython(py::handle o, int depth = 0) {
  if (depth > 64) throw InputError("expected JSON-like values, nested at most 64 deep");
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) return o.cast<int64_t>();
  if (py::isinstance<py::float_>(o)) return o.cast<double>();
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    nlohmann::json out = nlohmann::json::object();
    for (auto [k, v] : o.cast<py::dict>()) {
      out[py::str(k).cast<std::string>()] = FromPython(v, depth + 1);
    }
    return out;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    nlohmann::json out = nlohmann::json::array();
    for (py::handle e : o) out.push_back(FromPython(e, depth + 1));
    return out;
  }
  if (py::hasattr(o, "item") && py::hasattr(o, "dtype")) {  // a numpy scalar
    return FromPython(o.attr("item")(), depth + 1);
  }
  throw InputError(
      fmt::format("expected JSON-like values, got {}", py::str(o.get_type()).cast<std::string>()));
}

py::array_t<double> Array(const double* data, size_t n) {
  return py::array_t<double>(static_cast<py::ssize_t>(n), data);
}

// A table of columns: a pandas DataFrame when pandas is installed, else a dict.
py::object Frame(const py::dict& columns) {
  try {
    return py::module_::import("pandas").attr("DataFrame")(columns);
  } catch (const py::error_already_set& e) {
    if (!e.matches(PyExc_ImportError)) throw;
    return columns;
  }
}

bool IsPath(py::handle o) { return py::isinstance<py::str>(o) || py::hasattr(o, "__fspath__"); }
std::string PathOf(py::handle o) { return py::str(py::module_::import("os").attr("fspath")(o)); }

Relaxations RelaxOf(py::handle relax) {
  Relaxations r;
  if (relax.is_none()) return r;
  std::string names;
  if (py::isinstance<py::str>(relax)) {
    names = relax.cast<std::string>();
  } else {
    for (py::handle e : relax) names += (names.empty() ? "" : ",") + py::str(e).cast<std::string>();
  }
  ParseRelaxations(names, &r);
  return r;
}

std::map<std::string, ColumnMapping> ColumnMapOf(py::handle columns) {
  if (columns.is_none()) return {};
  if (IsPath(columns)) return LoadColumnMap(PathOf(columns));
  return ParseColumnMap(FromPython(columns).dump(), "columns=");
}

// Logs from `data`: paths, or SI columns by quantity name (a dict or DataFrame).
std::vector<DynoLog> LogsOf(py::handle data, const ReadOptions& read) {
  std::vector<DynoLog> logs;
  if (IsPath(data)) {
    logs.push_back(ReadDynoLog(PathOf(data), read));
    return logs;
  }
  if (py::isinstance<py::dict>(data) || py::hasattr(data, "columns")) {
    std::vector<NamedColumn> columns;
    // read_log gives the derived columns beside their sources (throttle_angle beside a
    // logged throttle_position, fuel_mass_flow beside injection_time): the derived one is
    // taken, its source left out.
    auto has = [&](const char* name) { return py::bool_(data.attr("__contains__")(name)); };
    const bool angle = has("throttle_angle"), fuel = has("fuel_mass_flow");
    for (py::handle item : data.attr("items")()) {
      const py::tuple kv = item.cast<py::tuple>();
      std::string name = py::str(kv[0]);
      if ((angle && name == "throttle_position") || (fuel && name == "injection_time")) continue;
      // A bare quantity name is in SI (as read_log returns it).
      if (name.find('[') == std::string::npos) {
        if (const QuantityInfo* q = FindQuantity(name)) {
          name += fmt::format("[{}]", SiSymbol(q->dimension));
        }
      }
      const py::array_t<double, py::array::c_style | py::array::forcecast> a(kv[1]);
      columns.push_back({name, std::vector<double>(a.data(), a.data() + a.size())});
    }
    logs.push_back(LogFromColumns("<data>", columns, read));
    logs.back().in_memory = true;
    return logs;
  }
  for (py::handle e : data) {
    if (!IsPath(e)) throw InputError("data: expected a log path, a list of them, or columns");
    logs.push_back(ReadDynoLog(PathOf(e), read));
  }
  if (logs.empty()) throw InputError("data: no logs given");
  return logs;
}

py::dict ColumnsOf(const DynoLog& log) {
  py::dict out;
  for (const LogColumn& c : log.columns) {
    const Column& v = log.at(c.quantity);
    out[py::str(c.quantity)] = Array(v.data(), v.size());
  }
  return out;
}

py::object ReadLog(py::handle path, py::handle columns, py::handle engine, py::handle relax) {
  EngineSpec spec;
  ReadOptions read;
  if (!engine.is_none()) {
    spec = LoadEngineSpec(PathOf(engine));
    read.engine = &spec;
  }
  read.column_map = ColumnMapOf(columns);
  read.relax = RelaxOf(relax);
  read.use = "read_log";
  return Frame(ColumnsOf(ReadDynoLog(PathOf(path), read)));
}

// A fit and what predicts with it.
struct Fit {
  FitResult result;
  nlohmann::json json;
  EngineSpec engine;
  bool throttle = false;
  ThrottleFitOptions throttle_options;
  SlotFitRequest request;
  std::string slot;

  std::vector<double> values() const {
    std::vector<double> v;
    for (const ParameterEstimate& p : result.params) v.push_back(p.value);
    return v;
  }

  // The fitted form's response at every row of x (SI columns or a log path): the throttle's
  // air mass flow [kg/s], or the slot's response (ve: eta_v, load: power, ...).
  py::array_t<double> Predict(py::handle x) const {
    ReadOptions read;
    read.engine = &engine;
    read.use = "predict";
    std::vector<DynoLog> logs = LogsOf(x, read);
    // One value per row: a time series' rows are points of their own here, not averaged
    // into steady windows as a fit takes them.
    for (DynoLog& log : logs) {
      log.values.erase("time");
      log.columns.erase(std::remove_if(log.columns.begin(), log.columns.end(),
                                       [](const LogColumn& c) { return c.quantity == "time"; }),
                        log.columns.end());
    }
    // The response the fit observed is not used by the prediction: rows without it get a
    // placeholder, so the points are built the way the fit built its own.
    const SlotDescriptor& d = SlotDescriptorOf(slot, "predict");
    if (const std::string observed = d.observed; !observed.empty()) {
      for (DynoLog& log : logs) {
        if (!log.has(observed)) log.values[observed] = Column(log.rows(), 1.0);
      }
    }
    // A motoring slot's rows are all motoring points (the fit took only those).
    if (d.feed == SlotFeed::kMotoring) {
      for (DynoLog& log : logs) log.metadata.push_back("motoring");
    }
    std::vector<double> y;
    if (throttle) {
      ThrottleFitOptions options = throttle_options;
      const ThrottlePoints points =
          ThrottlePointsFromLogs(logs, engine.ambient_pressure, engine.ambient_temperature, {});
      y = PredictThrottle(points, engine.FormConstants(), options, values());
    } else {
      // The points as the fit took them (motoring rows: no fuel, neutral spark and lambda).
      y = PredictSlot(SlotPointsFromLogs(slot, logs), engine, request, values());
    }
    size_t rows = 0;
    for (const DynoLog& log : logs) rows += log.rows();
    if (y.size() != rows) {
      throw InputError(fmt::format("predict: {} of the {} rows are points the {} fit takes",
                                   y.size(), rows, slot));
    }
    return Array(y.data(), y.size());
  }

  py::array_t<double> Covariance() const {
    std::vector<double> se;
    for (const ParameterEstimate& p : result.params) {
      se.push_back(std::isfinite(p.std_error) ? p.std_error : 0.0);
    }
    const Eigen::MatrixXd c = CovarianceOf(se, result.correlation);
    py::array_t<double> out({c.rows(), c.cols()});
    auto m = out.mutable_unchecked<2>();
    for (Eigen::Index i = 0; i < c.rows(); ++i) {
      for (Eigen::Index j = 0; j < c.cols(); ++j) m(i, j) = c(i, j);
    }
    return out;
  }
};

Fit FitLogs(const std::string& slot, py::handle data, py::handle engine, py::handle form,
            py::handle columns, py::handle relax, const std::string& g) {
  Fit fit;
  fit.slot = slot;
  const SlotDescriptor& d = SlotDescriptorOf(slot, "fit");
  FitRequest request;  // the fit service's, as `mvemcal fit <slot>` makes it
  request.slot = &d;
  request.engine = LoadEngineSpec(PathOf(engine));
  const std::string form_id = form.is_none() ? "" : form.cast<std::string>();
  if (d.fitter == SlotFitter::kThrottle) {
    // As `fit throttle --form G*F` and `fit pressure --form F --g G` take them.
    const ThrottleFitOptions defaults;
    std::string id =
        form_id.empty() ? FormParts::Throttle(defaults.g_form, defaults.f_form).id() : form_id;
    if (d.family == Slot::kPressure) {
      const std::string f = form_id.empty() ? defaults.f_form : form_id;
      RequireForm(f, Slot::kPressure);
      id = FormParts::Throttle(RequireForm(g, Slot::kThrottleAngle).id, f).id();
    }
    fit.throttle = true;
    request.throttle = ThrottleFitOptionsOf(id, "form");
  } else if (d.fitter == SlotFitter::kForms) {
    if (!form_id.empty()) request.forms.FormOf(d.family) = form_id;
  } else {
    throw InputError(fmt::format(
        "fit: the {} slot is fitted from time series with a parameter set: use `mvemcal fit {}`",
        slot, slot));
  }
  ReadOptions read = FitReadOptions(d, request.engine);
  read.column_map = ColumnMapOf(columns);
  read.relax = RelaxOf(relax);
  request.logs = LogsOf(data, read);
  request.report_values = false;
  {
    py::gil_scoped_release release;
    fit.result = FitFromLogs(request).result;
    fit.result.ThrowIfNotFitted();
  }
  fit.engine = request.engine;
  fit.throttle_options = request.throttle;
  fit.request = request.forms;
  fit.request.slot = d.fitted_as;
  // A map's cells sit on the grid the fit chose: predict uses that one.
  fit.request.map_grid = fit.result.grid;
  fit.result.version = kVersion;
  fit.result.command_line = fmt::format("python: mvemcal.fit('{}', ...)", slot);
  fit.json = ToJson(fit.result);
  if (!fit.result.converged() || fit.result.rank_deficient) {
    py::module_::import("warnings")
        .attr("warn")(
            fmt::format("the {} fit {}", slot,
                        !fit.result.converged() ? "did not converge: " + fit.result.solver_summary
                                              : "is not identified (rank deficient)"),
            py::module_::import("builtins").attr("RuntimeWarning"));
  }
  return fit;
}

py::dict CompareLogs(const std::string& slot, py::handle data, py::handle engine, py::handle forms,
                     int folds, unsigned long seed, const std::string& rank_by, py::handle columns,
                     py::handle relax, const std::string& g, double max_pressure_ratio) {
  CompareOptions options;
  options.folds = folds;
  options.seed = seed;
  options.rank_by = rank_by;
  std::string error;
  if (!options.IsValid(&error)) throw InputError(error);
  const EngineSpec spec = LoadEngineSpec(PathOf(engine));
  ReadOptions read;
  read.engine = &spec;
  read.column_map = ColumnMapOf(columns);
  read.relax = RelaxOf(relax);
  read.use = fmt::format("the {} comparison", slot);
  const std::vector<DynoLog> logs = LogsOf(data, read);
  CandidateSelection selection;
  if (!forms.is_none()) {
    if (py::isinstance<py::str>(forms)) {
      selection.forms = {forms.cast<std::string>()};
    } else {
      selection.forms = forms.cast<std::vector<std::string>>();
    }
  }
  selection.pressure_g_form = g;
  ThrottleFitOptions throttle;
  throttle.max_pressure_ratio = max_pressure_ratio;
  const ComparisonProblem problem = ProblemFromLogs(slot, logs, spec, selection, throttle);
  ComparisonResult result;
  {
    py::gil_scoped_release release;
    result = Compare(problem, options);
  }
  AddRelaxedWarnings(logs, &result.notes);
  py::list ranked, failed;
  for (const CandidateScore& s : result.ranked) {
    py::dict row;
    row["id"] = s.id;
    for (const char* column : {"k", "rmse", "cv_rmse", "aicc", "bic", "delta_aicc", "akaike_weight",
                               "extrapolation_rmse", "max_abs_error", "rel_median", "rel_p95"}) {
      row[column] = ScoreColumn(s, column);
    }
    row["fit"] = ToPython(ToJson(s.fit));
    row["findings"] = s.findings;
    ranked.append(row);
  }
  for (const CandidateScore& s : result.failed) {
    py::dict row;
    row["id"] = s.id;
    row["failure"] = s.failure;
    failed.append(row);
  }
  py::dict out;
  out["slot"] = result.slot;
  out["response"] = result.response;
  out["rank_by"] = result.rank_by;
  out["folds"] = result.folds;
  out["seed"] = result.seed;
  out["n"] = result.n;
  out["ranked"] = ranked;
  out["failed"] = failed;
  out["notes"] = result.notes;
  return out;
}

py::dict SimulateSet(py::handle params, py::handle scenario) {
  const Mvem model = Mvem::FromParameterSet(LoadParameterSet(PathOf(params)));
  const std::vector<Scenario> scenarios =
      scenario.is_none() ? DefaultScenarios() : LoadScenarios(PathOf(scenario));
  py::dict out;
  for (const Scenario& s : scenarios) {
    Trace trace;
    {
      py::gil_scoped_release release;
      trace = Simulate(model, s);
    }
    ThrowIfStalled(trace);
    py::dict columns;
    std::vector<double> v(trace.samples.size());
    auto column = [&](const char* name, auto get) {
      for (size_t i = 0; i < v.size(); ++i) v[i] = get(trace.samples[i]);
      columns[name] = Array(v.data(), v.size());
    };
    column("time", [](const TraceSample& x) { return x.time; });
    column("speed_reference", [](const TraceSample& x) { return x.inputs.speed_reference; });
    for (const char* q : {"engine_speed", "manifold_pressure", "throttle_angle", "air_mass_flow",
                          "brake_torque", "brake_power", "load_power", "eta_v", "eta_i"}) {
      column(q, TraceValueOf(q));
    }
    out[py::str(trace.name)] = Frame(columns);
  }
  return out;
}

py::list Forms(py::handle slot) {
  std::optional<Slot> only;
  if (!slot.is_none()) {
    only = SlotFromName(slot.cast<std::string>());
    if (!only) throw InputError(fmt::format("forms: no slot '{}'", slot.cast<std::string>()));
  }
  py::list out;
  for (const FormInfo& f : FormRegistry()) {
    if (only && f.slot != *only) continue;
    py::dict d;
    d["id"] = f.id;
    d["slot"] = SlotName(f.slot);
    d["title"] = f.title;
    d["equation"] = f.equation;
    py::list parameters;
    for (const Parameter& p : f.params) {
      py::dict q;
      q["name"] = p.name;
      q["unit"] = p.unit;
      q["default"] = p.value;
      q["lower"] = p.lower;
      q["upper"] = p.upper;
      parameters.append(q);
    }
    d["parameters"] = parameters;
    py::list inputs;
    for (const Signal& s : f.inputs) inputs.append(s.name);
    d["inputs"] = inputs;
    out.append(d);
  }
  return out;
}

}  // namespace
}  // namespace mvemcal

PYBIND11_MODULE(mvemcal, m) {
  using namespace mvemcal;
  m.doc() = "Mean value engine model calibration: the mvemcal library for notebooks";
  m.attr("__version__") = kVersion;

  // InputError: a ValueError with the place (file, line, column; "" and 0 where unknown).
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object error = py::reinterpret_borrow<py::object>(input_error.ptr())(e.what());
      error.attr("file") = e.file();
      error.attr("line") = e.line();
      error.attr("column") = e.column();
      error.attr("message") = e.message();
      PyErr_SetObject(input_error.ptr(), error.ptr());
    }
  });

  py::class_<Fit>(m, "Fit",
                  "A fit result: FIT.json's fields as attributes, plus covariance "
                  "and predict(x)")
      .def("__getattr__",
           [](const Fit& f, const std::string& name) -> py::object {
             if (!f.json.contains(name)) throw py::attribute_error(name);
             return ToPython(f.json[name]);
           })
      .def("__dir__",
           [](const Fit& f) {
             std::vector<std::string> names = {"covariance", "predict", "to_json", "values"};
             for (const auto& [k, v] : f.json.items()) names.push_back(k);
             return names;
           })
      .def_property_readonly("covariance", &Fit::Covariance,
                             "Covariance of the parameters, in FIT.json's order (0 rows for "
                             "fixed or undetermined ones)")
      .def_property_readonly(
          "values",
          [](const Fit& f) {
            py::dict d;
            for (const ParameterEstimate& p : f.result.params) d[py::str(p.name)] = p.value;
            return d;
          },
          "Parameter values by name")
      .def("predict", &Fit::Predict, py::arg("x"),
           "The fitted response at the rows of x (SI columns by quantity name, or a log path)")
      .def(
          "to_json", [](const Fit& f) { return ToPython(f.json); }, "FIT.json as a dict")
      .def("__repr__",
           [](const Fit& f) { return fmt::format("<mvemcal.Fit {}>", f.result.BriefReport()); });

  m.def("read_log", &ReadLog, py::arg("path"), py::arg("columns") = py::none(),
        py::arg("engine") = py::none(), py::arg("relax") = py::none(),
        "A dyno log (CSV or .mat) as SI columns by quantity name");
  m.def("fit", &FitLogs, py::arg("slot"), py::arg("data"), py::arg("engine"),
        py::arg("form") = py::none(), py::arg("columns") = py::none(),
        py::arg("relax") = py::none(), py::arg("g") = kPressureFitG,
        "Fit a slot's form to dyno data (throttle: G*F, default g.cos3*f.crossley_cook; "
        "pressure: F, default f.crossley_cook, with the angle form g)");
  m.def("compare", &CompareLogs, py::arg("slot"), py::arg("data"), py::arg("engine"),
        py::arg("forms") = py::none(), py::arg("folds") = 5, py::arg("seed") = 1,
        py::arg("rank_by") = "cv_rmse", py::arg("columns") = py::none(),
        py::arg("relax") = py::none(), py::arg("g") = DefaultFormId(Slot::kThrottleAngle),
        py::arg("max_pressure_ratio") = 0.98,
        "Rank candidate forms of a slot on the same data (cross-validation, AICc, BIC)");
  m.def("simulate", &SimulateSet, py::arg("params"), py::arg("scenario") = py::none(),
        "Run the fitted MVEM over a scenario (default: chapter 6): {case: trace columns}");
  m.def("forms", &Forms, py::arg("slot") = py::none(), "The registry's forms");
}
