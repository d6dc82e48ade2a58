// `mvemcal fit custom --data CSV --expr "y = ..." --start b1=..,b2=.. --out FIT.json`.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "app/cli/commands.h"
#include "app/cli/exclusions.h"
#include "app/cli/progress.h"
#include "app/cli/input_options.h"
#include "app/cli/option_checks.h"
#include "app/cli/relax_options.h"
#include "app/cli/steady_options.h"
#include "app/pipeline/pipeline.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "data/dynolog/steady_state.h"
#include "fitters/custom/custom_fit.h"
#include "fitters/dynamic/fuel_film_fit.h"
#include "fitters/dynamic/manifold_fit.h"
#include "fitters/select/candidates.h"
#include "fitters/select/fit_service.h"
#include "fitters/slots/fit_all.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/common/output_path.h"
#include "model/engine/engine_spec.h"
#include "model/expression/expression.h"
#include "model/expression/expression_form.h"
#include "model/forms/form_parts.h"
#include "model/params/parameter_set.h"
#include "mvemcal/version.h"

namespace mvemcal {
namespace {

// A dynamic fit as its report shows it: the logged `quantity` (times `scale`, the response's
// unit) at every sample of every log, against `model` of the log, over time.
DiagnosedFit TraceDiagnosis(const FitResult& fit, const std::string& response,
                            const std::vector<DynoLog>& logs, const std::string& quantity,
                            double scale,
                            const std::function<std::vector<double>(const DynoLog&)>& model) {
  DiagnosedFit d{fit.slot, fit.form_id, response, {}, {}, {{"time [s]", {}}}, {}};
  for (const DynoLog& log : logs) {
    const std::vector<double> predicted = model(log);
    for (size_t i = 0; i < predicted.size() && i < log.rows(); ++i) {
      d.observed.push_back(log.at(quantity)[i] * scale);
      d.predicted.push_back(predicted[i] * scale);
      d.inputs[0].second.push_back(log.at("time")[i]);
    }
  }
  return d;
}

// The fit's report directory (WriteFitReport), with the version and command line --out gets.
void Report(FitResult result, const DiagnosedFit& diagnosed, const EngineSpec& engine,
            const std::string& dir, const std::string& command_line) {
  result.version = kVersion;
  result.command_line = command_line;
  const std::vector<std::string> written = WriteFitReport(result, diagnosed, engine, dir);
  std::cerr << fmt::format("wrote {} files; open {}/index.html\n", written.size(), Printable(dir));
}

// A fit's result stamped with the version and command line, written to `out` and shown; one
// that stopped before converging then exits 3 (error.h).
void WriteFit(FitResult result, const std::string& out, const std::string& command_line) {
  result.version = kVersion;
  result.command_line = command_line;
  WriteFileAtomically(out, ToJson(result).dump(2) + "\n");
  std::cout << Printable(Report(result));
  if (!result.converged()) {
    throw UntrustedResult(
        fmt::format("the {} fit did not converge: {}", result.slot, result.solver_summary));
  }
  if (result.rank_deficient) {
    throw UntrustedResult(fmt::format(
        "the {} fit is not identified: the data do not determine every free parameter (rank "
        "{}; see the warnings)",
        result.slot, result.rank));
  }
}

// How a fit command reads its logs: the engine's column map overridden by --columns, the
// checks --relax relaxes, and what the fit needs (named in messages as `use`).
ReadOptions FitReadOptions(const EngineSpec& engine, const std::string& columns,
                           const RelaxOptions& relax, std::vector<std::string> required,
                           std::string use) {
  ReadOptions read;
  read.engine = &engine;
  read.relax = relax.Get();
  if (!columns.empty()) read.column_map = LoadColumnMap(columns);
  read.required = std::move(required);
  read.use = std::move(use);
  return read;
}

std::vector<DynoLog> ReadLogs(const std::vector<std::string>& paths, const ReadOptions& read) {
  std::vector<DynoLog> logs;
  for (const std::string& path : paths) logs.push_back(ReadDynoLog(path, read));
  return logs;
}

// The fit service's request of a fit command: its logs read as the slot's fit reads them,
// with --columns and --relax; the points --exclude and --exclude-flagged leave.
FitRequest CommandFitRequest(const SlotDescriptor& slot, const LogInputFlags& input,
                             const RelaxOptions& relax, const SteadyFlags& steady,
                             const ExcludeOptions& exclude) {
  FitRequest request;
  request.slot = &slot;
  request.engine = LoadEngineSpec(input.engine);
  const ReadOptions standard = mvemcal::FitReadOptions(slot, request.engine);
  const ReadOptions read =
      FitReadOptions(request.engine, input.columns, relax, standard.required, standard.use);
  request.logs = ReadLogs(input.data, read);
  request.steady = steady.Get();
  request.select = [exclude, data = input.data](const std::vector<std::string>& where,
                                                const FitOfRows& fit) {
    return FitWithExclusions(where, exclude, data, fit);
  };
  return request;
}

// The fit, its report (--report) and FIT.json; exit 2 where the data cannot carry it.
void WriteOutcome(FitOutcome outcome, const EngineSpec& engine, const std::string& report,
                  const std::string& out, const std::string& command_line) {
  FitResult& result = outcome.result;
  result.ThrowIfNotFitted();
  if (!report.empty()) {
    const DiagnosedFit diagnosed{result.slot,        result.form_id,       outcome.response,
                                 outcome.observed,   outcome.predicted,    outcome.inputs,
                                 result.points};
    Report(result, diagnosed, engine, report, command_line);
  }
  WriteFit(std::move(result), out, command_line);
}

struct FitCustomOptions : FitOutputFlags {
  std::string data;
  std::string expr;
  std::string start;
  std::string fix;
  std::string bounds;
  std::string weights;
  std::string loss = "none";
  double loss_scale = 1.0;
  std::string method = "lm";
  int max_iterations = 1000;
  bool nonmonotonic = false;
  double initial_radius = 1e4;
  double tolerance = 1e-15;
  int multistart = 0;
  unsigned long seed = 1;
  bool profile = false;
};

// --max-pressure-ratio of fit throttle and fit pressure: auto, or a number in (0, 1].
CLI::Validator PressureRatioCutCheck() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text == "auto") return "";
        const std::string why = FiniteIn(0, 1, OpenEnds::kLow)(text);
        return why.empty() ? "" : why + ", or auto";
      },
      "auto or in (0, 1]", "PressureRatioCut");
}

struct FitThrottleOptions : LogInputFlags, FitOutputFlags {
  std::vector<std::string> expr;
  std::string start;
  std::string form =
      FormParts::Throttle(DefaultFormId(Slot::kThrottleAngle), DefaultFormId(Slot::kPressure)).id();
  bool no_normalise = false;
  RelaxOptions relax;
  SteadyFlags steady;
  std::string max_pressure_ratio = "auto";
  std::string loss = "none";
  double loss_scale = 0.02;
  ExcludeOptions exclude;
};

// `fit throttle`, and `fit pressure` (the same fit, named by its f: --form F with --g G,
// reported as the pressure slot).
void RegisterFitThrottle(CLI::App* fit, const SlotDescriptor& slot,
                         const std::string& command_line) {
  const bool pressure = slot.family == Slot::kPressure;
  auto o = std::make_shared<FitThrottleOptions>();
  auto g_form = std::make_shared<std::string>(kPressureFitG);
  if (pressure) o->form = DefaultFormId(Slot::kPressure);
  CLI::App* cmd = fit->add_subcommand(slot.name, slot.summary);
  if (pressure) {
    cmd->add_option("--g", *g_form, "The throttle angle form fitted with it")
        ->capture_default_str();
  }
  AddLogInputOptions(cmd, o.get());
  cmd->add_option("--form", o->form,
                  pressure ? "The pressure form F, as `mvemcal forms` prints it"
                           : "G*F (M_thr g f) or CD*AREA (the physical C_d A_thr isentropic "
                             "flow), ids as `mvemcal forms` prints them")
      ->capture_default_str();
  cmd->add_option("--expr", o->expr,
                  "User-defined g or f replacing that part of --form, e.g. \"g = a0 + "
                  "a1*cos(phi) + a2*cos(phi)^2\" (phi rad, phi_deg deg, pr = Pm/P0)");
  cmd->add_option("--start", o->start, "Start values of the --expr parameters, e.g. a0=1,a1=-1");
  cmd->add_flag("--no-normalise", o->no_normalise,
                "Fit M_thr and a polynomial g's scale separately (reports the rank deficiency)");
  AddRelaxOptions(cmd, &o->relax);
  AddSteadyOptions(cmd, &o->steady);
  cmd->add_option("--max-pressure-ratio", o->max_pressure_ratio,
                  "Leave out points with Pm/P0 above this; auto: the cut chosen by "
                  "cross-validation")
      ->check(PressureRatioCutCheck())
      ->capture_default_str();
  cmd->add_option("--loss", o->loss, "Robust loss: none, huber, soft_l1, cauchy")
      ->capture_default_str();
  cmd->add_option("--loss-scale", o->loss_scale, "Loss scale (relative flow residual)")
      ->check(FiniteIn(0, kNoUpperLimit, OpenEnds::kLow))
      ->capture_default_str();
  AddExcludeOptions(cmd, &o->exclude);
  AddFitOutputOptions(cmd, o.get());
  cmd->callback([o, g_form, pressure, &slot, command_line]() {
    if (pressure) {
      if (FormParts::Parse(o->form).kind != FormParts::Kind::kSingle) {
        throw InputError(
            fmt::format("--form: '{}': give the pressure form alone (and --g)", o->form));
      }
      RequireForm(o->form, Slot::kPressure);
      o->form = FormParts::Throttle(*g_form, o->form).id();
    }
    FitRequest request = CommandFitRequest(slot, *o, o->relax, o->steady, o->exclude);
    ThrottleFitOptions& options = request.throttle;
    options = ThrottleFitOptionsOf(o->form, "--form");
    options.normalise = !o->no_normalise;
    std::map<std::string, double> start;
    for (const auto& [name, value] : ParseAssignments(o->start, "--start")) start[name] = value;
    for (const std::string& e : o->expr) {
      const Expression parsed = Expression::Parse(e, "--expr");
      if (parsed.target() == "g") {
        options.g_custom = MakeExpressionForm(e, Slot::kThrottleAngle, start);
      } else if (parsed.target() == "f") {
        options.f_custom = MakeExpressionForm(e, Slot::kPressure, start);
      } else {
        throw InputError(
            fmt::format("--expr: write \"g = ...\" or \"f = ...\", got '{}'", parsed.target()));
      }
    }
    options.max_pressure_ratio = PressureRatioCutOption(o->max_pressure_ratio);
    options.least_squares.loss = o->loss;
    options.least_squares.loss_scale = o->loss_scale;
    WriteOutcome(FitFromLogs(request), request.engine, o->report, o->out, command_line);
  });
}

struct FitSlotOptions : LogInputFlags, FitOutputFlags {
  std::string form;
  std::string friction_form = DefaultFormId(Slot::kFriction);
  std::string pumping_form = DefaultFormId(Slot::kPumping);
  std::string fix;
  std::vector<std::string> expr;
  std::string start;
  RelaxOptions relax;
  SteadyFlags steady;
  std::string loss = "none";
  double loss_scale = 1.0;
  ExcludeOptions exclude;
};

// The slot a user expression's target names: eta_v -> ve, friction_power -> friction ...
Slot ExpressionSlot(const std::string& text) {
  const std::string target = Expression::Parse(text, "--expr").target();
  if (target == "eta_v") return Slot::kVolumetricEfficiency;
  if (target == "eta_i") return Slot::kThermalEfficiency;
  if (target == "friction_power") return Slot::kFriction;
  if (target == "pumping_power") return Slot::kPumping;
  if (target == "load_power") return Slot::kLoad;
  throw InputError(fmt::format(
      "--expr: '{}' must assign eta_v, eta_i, friction_power, pumping_power or load_power", text));
}

void RegisterFitSlot(CLI::App* fit, const SlotDescriptor& d, const std::string& command_line) {
  const std::string slot = d.name;
  auto o = std::make_shared<FitSlotOptions>();
  CLI::App* cmd = fit->add_subcommand(slot, d.summary);
  AddLogInputOptions(cmd, o.get());
  if (d.NamesOneForm()) cmd->add_option("--form", o->form, "Form id as `mvemcal forms` prints it");
  if (d.TakesCompanion(Slot::kFriction)) {
    cmd->add_option("--friction-form", o->friction_form, "Friction form")->capture_default_str();
  }
  if (d.TakesCompanion(Slot::kPumping)) {
    cmd->add_option("--pumping-form", o->pumping_form, "Pumping form")->capture_default_str();
  }
  cmd->add_option("--fix", o->fix, "Hold parameters at a value, e.g. p1=1.673,p2=0.272");
  cmd->add_option("--expr", o->expr,
                  "A user-defined form instead of --form (exact derivatives): " +
                      ExpressionVariablesHelp() + "; e.g. \"eta_v = e0 + e1*n + e2*pm\"");
  cmd->add_option("--start", o->start, "Start values of the --expr parameters, e.g. e0=0.8");
  AddRelaxOptions(cmd, &o->relax);
  AddSteadyOptions(cmd, &o->steady);
  cmd->add_option("--loss", o->loss, "Robust loss: none, huber, soft_l1, cauchy")
      ->capture_default_str();
  cmd->add_option("--loss-scale", o->loss_scale, "Loss scale (residual units)")
      ->check(FiniteIn(0, kNoUpperLimit, OpenEnds::kLow))
      ->capture_default_str();
  AddExcludeOptions(cmd, &o->exclude);
  AddFitOutputOptions(cmd, o.get());
  cmd->callback([o, slot, &d, command_line]() {
    FitRequest service = CommandFitRequest(d, *o, o->relax, o->steady, o->exclude);
    SlotFitRequest& request = service.forms;
    // friction and pumping are fitted together from motoring torque (the losses fit), the
    // named one with --form, the other with its default or --friction-form / --pumping-form.
    request.friction_form = o->friction_form;
    request.pumping_form = o->pumping_form;
    if (!o->form.empty()) request.FormOf(d.family) = o->form;
    for (const auto& [name, value] : ParseAssignments(o->fix, "--fix")) request.fixed[name] = value;
    std::map<std::string, double> start;
    for (const auto& [name, value] : ParseAssignments(o->start, "--start")) start[name] = value;
    const Slot main_slot = d.family;
    for (const std::string& e : o->expr) {
      const Slot target = ExpressionSlot(e);
      if (target == main_slot && !o->form.empty()) {
        throw InputError(fmt::format("--expr and --form both name the {} form: give one", slot));
      }
      const std::vector<SlotTerm>& terms = FittedAs(d).terms;
      if (std::none_of(terms.begin(), terms.end(),
                       [&](const SlotTerm& t) { return t.family == target; })) {
        throw InputError(
            fmt::format("--expr: the {} fit takes no {} form: '{}'", slot, SlotName(target), e));
      }
      request.CustomOf(target) = MakeExpressionForm(e, target, StartValuesFor(e, start));
    }
    CheckStartValues(o->expr, start);
    request.least_squares.loss = o->loss;
    request.least_squares.loss_scale = o->loss_scale;
    WriteOutcome(FitFromLogs(service), service.engine, o->report, o->out, command_line);
  });
}

void RegisterFitAll(CLI::App* fit, const std::string& command_line) {
  auto dataset = std::make_shared<std::string>();
  auto root = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto relax = std::make_shared<RelaxOptions>();
  auto steady = std::make_shared<SteadyFlags>();
  CLI::App* all =
      fit->add_subcommand("all", "Fit every slot the dataset can feed and write the parameter set");
  all->add_option("--dataset", *dataset, "Dataset directory (engine.json, logs, manifest.json)")
      ->required();
  all->add_option("--out", *out, "Parameter set JSON")->required()->check(OutputFile());
  AddDataRootOption(all, root.get());
  AddRelaxOptions(all, relax.get());
  AddSteadyOptions(all, steady.get());
  all->callback([dataset, root, out, relax, steady, command_line]() {
    Dataset d = LoadDataset(*dataset, relax->Get(), *root);
    CheckOutputFile("--out", *out, d.files);  // the files the manifest names, too
    FitAllReport report = FitAll(BuildCampaign(std::move(d), steady->Get()));
    report.parameter_set.provenance["mvemcal_version"] = kVersion;
    report.parameter_set.provenance["command_line"] = command_line;
    WriteFileAtomically(*out, ParameterSetToJson(report.parameter_set).dump(2) + "\n");
    std::cout << Printable(report.text);
    if (!report.not_validated.empty()) {
      throw UntrustedResult(
          fmt::format("not validated: {}", fmt::join(report.not_validated, ", ")));
    }
  });
}

void RegisterFitManifold(CLI::App* fit, const SlotDescriptor& slot,
                         const std::string& command_line) {
  struct ManifoldOptions : FitOutputFlags {
    std::string params, columns;
    std::vector<std::string> data;
    RelaxOptions relax;
  };
  auto mo = std::make_shared<ManifoldOptions>();
  CLI::App* m = fit->add_subcommand(slot.name, slot.summary);
  m->add_option("--params", mo->params, "Parameter set JSON with throttle and ve (fit all)")
      ->required();
  m->add_option("--data", mo->data,
                "Throttle-step time series (time, angle, speed, Pm); several: one volume over all")
      ->required();
  m->add_option("--columns", mo->columns, "Column map JSON for foreign column names");
  AddRelaxOptions(m, &mo->relax);
  AddFitOutputOptions(m, mo.get());
  m->callback([mo, &slot, command_line]() {
    const ParameterSet set = LoadParameterSet(mo->params);
    const ReadOptions read = FitReadOptions(
        set.engine, mo->columns, mo->relax,
        slot.reads, "the manifold fit");
    const std::vector<DynoLog> logs = ReadLogs(mo->data, read);
    const Mvem model = Mvem::FromPartialParameterSet(set);
    FitResult result = FitManifoldVolume(logs, model);
    result.ThrowIfNotFitted();
    AddRelaxedWarnings(logs, &result.warnings);
    if (!mo->report.empty() && !result.params.empty()) {
      // Pm measured against integrated with the fitted volume.
      const double volume = result.params.front().value;
      Report(result,
             TraceDiagnosis(result, "manifold pressure [kPa]", logs, "manifold_pressure", 1e-3,
                            [&](const DynoLog& log) {
                              return SimulateManifoldPressure(log, model, volume);
                            }),
             set.engine, mo->report, command_line);
    }
    WriteFit(std::move(result), mo->out, command_line);
  });
}

void RegisterFitRotational(CLI::App* fit, const SlotDescriptor& slot,
                           const std::string& command_line) {
  struct RotationalOptions : LogInputFlags, FitOutputFlags {
    RelaxOptions relax;
  };
  auto ro = std::make_shared<RotationalOptions>();
  CLI::App* m = fit->add_subcommand(slot.name, slot.summary);
  AddLogInputOptions(m, ro.get(), "Load-step time series; several: their windows pooled");
  AddRelaxOptions(m, &ro->relax);
  AddFitOutputOptions(m, ro.get());
  m->callback([ro, command_line]() {
    const EngineSpec engine = LoadEngineSpec(ro->engine);
    const ReadOptions read = FitReadOptions(engine, ro->columns, ro->relax,
                                            {"time", "engine_speed", "brake_torque", "load_power"},
                                            "the crankshaft fit");
    const std::vector<DynoLog> logs = ReadLogs(ro->data, read);
    FitResult result = FitCrankshaftInertia(logs);
    result.ThrowIfNotFitted();
    AddRelaxedWarnings(logs, &result.warnings);
    if (!ro->report.empty()) {
      // The speed measured against integrated with the fitted inertia and bias.
      const double inertia = result.param("inertia").value;
      const double bias = result.param("torque_bias").value;
      Report(result,
             TraceDiagnosis(result, "engine speed [rpm]", logs, "engine_speed", kRadPerSecToRpm,
                            [&](const DynoLog& log) {
                              return IntegrateCrankshaftSpeed(log, inertia, bias);
                            }),
             engine, ro->report, command_line);
    }
    WriteFit(std::move(result), ro->out, command_line);
  });
}

void RegisterFitFuelFilm(CLI::App* fit, const SlotDescriptor& slot,
                         const std::string& command_line) {
  struct FilmOptions : FitOutputFlags {
    std::string engine, data, columns, form = DefaultFormId(Slot::kFuelFilm), fix;
    RelaxOptions relax;
  };
  auto fo = std::make_shared<FilmOptions>();
  CLI::App* m = fit->add_subcommand(slot.name, slot.summary);
  m->add_option("--engine", fo->engine, "engine.json")->required();
  m->add_option("--data", fo->data,
                "Time series with time, air_mass_flow, fuel_mass_flow (injected), lambda and "
                "what the form reads (throttle_angle, manifold_temperature; or engine_speed, "
                "manifold_pressure)")
      ->required();
  m->add_option("--columns", fo->columns, "Column map JSON for foreign column names");
  AddRelaxOptions(m, &fo->relax);
  m->add_option("--form", fo->form, "fuel_film.aquino or fuel_film.hendricks_sorenson")
      ->capture_default_str();
  m->add_option("--fix", fo->fix, "Hold parameters at a value, e.g. f2=0.0473");
  AddFitOutputOptions(m, fo.get());
  m->callback([fo, &slot, command_line]() {
    const EngineSpec engine = LoadEngineSpec(fo->engine);
    const ReadOptions read =
        FitReadOptions(engine, fo->columns, fo->relax, slot.reads,
                       "the fuel-film fit");
    FuelFilmFitRequest request;
    request.form = fo->form;
    for (const auto& [name, value] : ParseAssignments(fo->fix, "--fix")) {
      request.fixed[name] = value;
    }
    const DynoLog log = ReadDynoLog(fo->data, read);
    FitResult result = FitFuelFilm(log, engine, request);
    result.ThrowIfNotFitted();
    for (std::string& w : RelaxedWarnings(log)) result.warnings.push_back(std::move(w));
    if (!fo->report.empty()) {
      // Lambda measured against the film model's with the fitted parameters.
      std::vector<double> p;
      for (const ParameterEstimate& e : result.params) p.push_back(e.value);
      Report(result,
             TraceDiagnosis(result, "lambda [-]", {log}, "lambda", 1.0,
                            [&](const DynoLog& l) {
                              return PredictFuelFilmLambda(l, engine, result.form_id, p);
                            }),
             engine, fo->report, command_line);
    }
    WriteFit(std::move(result), fo->out, command_line);
  });
}

void RegisterFitCustom(CLI::App* fit, const std::string& command_line) {
  auto o = std::make_shared<FitCustomOptions>();
  CLI::App* custom = fit->add_subcommand(
      "custom", "Fit any expression over named CSV columns, with exact derivatives");
  custom->add_option("--data", o->data, "CSV with a header of column names")->required();
  custom->add_option("--expr", o->expr, "Model, e.g. \"y = b1*(1-exp(-b2*x))\"")->required();
  custom->add_option("--start", o->start, "Starting values, e.g. b1=500,b2=1e-4")->required();
  custom->add_option("--fix", o->fix, "Hold parameters at a value, e.g. b2=1e-4");
  custom->add_option("--bound", o->bounds, "Bounds, e.g. b1=0:1000,b2=:1 (empty side: none)");
  custom->add_option("--weights", o->weights, "Column of observation weights");
  custom->add_option("--loss", o->loss, "Robust loss: none, huber, soft_l1, cauchy")
      ->capture_default_str();
  custom->add_option("--loss-scale", o->loss_scale, "Scale of the robust loss (residual units)")
      ->check(FiniteIn(0, kNoUpperLimit, OpenEnds::kLow))
      ->capture_default_str();
  custom->add_option("--method", o->method, "Trust region: lm (Levenberg-Marquardt) or dogleg")
      ->capture_default_str();
  custom->add_option("--max-iterations", o->max_iterations, "Solver iteration limit")
      ->check(FiniteIn(1, kMaxSolverIterations))
      ->capture_default_str();
  custom->add_flag("--nonmonotonic", o->nonmonotonic,
                   "Allow non-monotonic trust-region steps (can escape shallow valleys)");
  custom->add_option("--initial-radius", o->initial_radius, "Initial trust-region radius")
      ->check(FiniteIn(0, kNoUpperLimit, OpenEnds::kLow))
      ->capture_default_str();
  custom
      ->add_option("--tolerance", o->tolerance,
                   "Relative function, gradient and parameter tolerance of the solver")
      ->check(FiniteIn(0, 0.1, OpenEnds::kLow))
      ->capture_default_str();
  custom
      ->add_option("--multistart", o->multistart,
                   fmt::format("Global search over the bounds: N local searches (BOBYQA, up to "
                               "{} evaluations each) from quasi-random starts, then a Ceres "
                               "polish; needs --bound for every free parameter; 0: none",
                               LeastSquaresOptions::kEvaluationsPerStart))
      ->check(FiniteIn(0, LeastSquaresOptions::kMaxMultistart));
  custom->add_option("--seed", o->seed, "Seed of the global search")->capture_default_str();
  custom->add_flag("--profile", o->profile, "Profile-likelihood 95 % intervals of every parameter");
  AddFitOutputOptions(custom, o.get());
  custom->callback([o, command_line]() {
    CustomFitRequest request;
    request.data = o->data;
    request.expression = o->expr;
    request.start = ParseAssignments(o->start, "--start");
    for (const auto& [name, value] : ParseAssignments(o->fix, "--fix")) request.fixed[name] = value;
    request.bounds = ParseBounds(o->bounds);
    request.weights = o->weights;
    request.options.loss = o->loss;
    request.options.loss_scale = o->loss_scale;
    request.options.max_iterations = o->max_iterations;
    Progress bar("fit custom");
    request.options.progress = [&bar](double f, const std::string& what) { bar.Update(f, what); };
    request.options.nonmonotonic_steps = o->nonmonotonic;
    request.options.initial_trust_region_radius = o->initial_radius;
    request.options.function_tolerance = o->tolerance;
    request.options.gradient_tolerance = o->tolerance;
    request.options.parameter_tolerance = o->tolerance;
    request.options.multistart = o->multistart;
    request.options.profile = o->profile;
    request.options.seed = o->seed;
    if (o->method == "lm") {
      request.options.method = LeastSquaresOptions::Method::kLevenbergMarquardt;
    } else if (o->method == "dogleg") {
      request.options.method = LeastSquaresOptions::Method::kDogleg;
    } else {
      throw InputError(fmt::format("--method: unknown '{}': expected lm or dogleg", o->method));
    }
    CustomFitRows rows;
    FitResult result = FitCustom(request, &rows);
    result.ThrowIfNotFitted();
    if (!o->report.empty()) {
      DiagnosedFit d{"custom", result.expression, Expression::Parse(o->expr, "--expr").target(),
                     rows.observed, {}, rows.variables, result.points};
      if (result.residuals.size() == rows.observed.size()) {
        for (size_t i = 0; i < rows.observed.size(); ++i) {
          d.predicted.push_back(rows.observed[i] - result.residuals[i]);
        }
      }
      Report(result, d, EngineSpec{}, o->report, command_line);
    }
    WriteFit(std::move(result), o->out, command_line);
  });
}

}  // namespace

std::optional<double> PressureRatioCutOption(const std::string& text) {
  if (text == "auto") return std::nullopt;
  char* end = nullptr;
  const double cut = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(cut > 0.0 && cut <= 1.0)) {
    throw InputError(fmt::format(
        "--max-pressure-ratio: expected auto or a number in (0, 1], got '{}'", text));
  }
  return cut;
}

void RegisterFitCommand(CLI::App& app, const std::string& command_line) {
  CLI::App* fit = app.add_subcommand("fit", "Fit a slot's form (or any expression) to data");
  fit->require_subcommand(1);
  // `fit <slot>` for every slot of the table that has a command, by its fitter.
  for (const SlotDescriptor& d : SlotTable()) {
    if (*d.summary == '\0') continue;
    switch (d.fitter) {
      case SlotFitter::kThrottle:
        RegisterFitThrottle(fit, d, command_line);
        break;
      case SlotFitter::kForms:
        RegisterFitSlot(fit, d, command_line);
        break;
      case SlotFitter::kManifold:
        RegisterFitManifold(fit, d, command_line);
        break;
      case SlotFitter::kRotational:
        RegisterFitRotational(fit, d, command_line);
        break;
      case SlotFitter::kFuelFilm:
        RegisterFitFuelFilm(fit, d, command_line);
        break;
    }
  }
  RegisterFitAll(fit, command_line);
  RegisterFitCustom(fit, command_line);
}

}  // namespace mvemcal
