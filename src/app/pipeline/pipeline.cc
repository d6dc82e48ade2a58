#include "app/pipeline/pipeline.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <set>
#include <thread>

#include "data/dynolog/dataset.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/steady_state.h"
#include "fitters/dynamic/manifold_fit.h"
#include "fitters/select/candidates.h"
#include "fitters/slots/fit_all.h"
#include "fitters/tables/lookup_model.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/common/progress.h"
#include "model/forms/maps.h"
#include "mvemcal/version.h"
#include "report/compare_report.h"
#include "report/gnuplot.h"
#include "report/html.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

std::string Num(double v, int digits = 4) {
  return std::isfinite(v) ? fmt::format("{:.{}g}", v, digits) : std::string();
}

struct SlotRun {
  std::string slot;
  ComparisonResult result;
  const CandidateScore* pick = nullptr;
  std::string why;  // how the pick was made
};

std::string FitCsv(const FitResult& f) {
  std::string out = "parameter,value,std_error,ci95_low,ci95_high,unit,fixed,at_bound\n";
  for (const ParameterEstimate& p : f.params) {
    out += fmt::format("{},{:.9g},{},{},{},{},{},{}\n", p.name, p.value, Num(p.std_error, 6),
                       Num(p.ci_low, 9), Num(p.ci_high, 9), p.unit, p.fixed ? "yes" : "no",
                       p.at_bound ? "yes" : "no");
  }
  return out;
}

// The time-series figures of the seed's 6.1-6.6: fitted model (solid) against the
// lookup-table model (dashed), one colour per scenario case.
void AddTimeSeries(const ValidationResult& v, const fs::path& dir, GnuplotBatch* batch) {
  struct Q {
    const char* name;
    const char* label;
    double (*get)(const TraceSample&);
  };
  const Q qs[] = {
      {"fig_6_1_throttle_angle", "throttle angle [deg]",
       [](const TraceSample& s) { return s.signals.throttle_angle * kRadToDeg; }},
      {"fig_6_2_throttle_flow", "throttle air mass flow [kg/s]",
       [](const TraceSample& s) { return s.signals.throttle_flow; }},
      {"fig_6_3_manifold_pressure", "manifold pressure [kPa]",
       [](const TraceSample& s) { return s.state[kPm] * 1e-3; }},
      {"fig_6_4_eta_v", "volumetric efficiency [-]",
       [](const TraceSample& s) { return s.signals.eta_v; }},
      {"fig_6_5_eta_i", "thermal efficiency [-]",
       [](const TraceSample& s) { return s.signals.eta_i; }},
      {"fig_6_6_brake_power", "brake (net) power [kW]",
       [](const TraceSample& s) { return s.signals.brake_power * 1e-3; }},
      {"speed", "engine speed [rpm]",
       [](const TraceSample& s) { return s.state[kSpeed] * kRadPerSecToRpm; }},
  };
  for (const Q& q : qs) {
    Plot p{std::string(q.label) + ": fitted model (solid) vs lookup-table model (dashed)",
           "time [s]",
           q.label,
           {},
           false};
    for (size_t k = 0; k < v.simulation.size(); ++k) {
      for (int which = 0; which < 2; ++which) {
        const Trace& t = which == 0 ? v.simulation[k] : v.experimental[k];
        PlotSeries s{fmt::format("{} {}", t.name, which == 0 ? "fitted" : "tables"),
                     {},
                     {},
                     false,
                     which == 1,
                     static_cast<int>(k) + 1};
        for (const TraceSample& x : t.samples) {
          s.x.push_back(x.time);
          s.y.push_back(q.get(x));
        }
        p.series.push_back(std::move(s));
      }
    }
    batch->Add(p, (dir / q.name).string());
  }
}

// eta_v and eta_i of the fitted model over speed at a few manifold pressures.
void AddMaps(const Mvem& m, const fs::path& dir, GnuplotBatch* batch) {
  const Constants& c = m.constants();
  Plot ve{"volumetric efficiency of the fitted model over speed",
          "engine speed [rpm]",
          "eta_v [-]",
          {},
          false};
  Plot eta{"indicated efficiency of the fitted model over speed (lambda 1, MBT spark)",
           "engine speed [rpm]",
           "eta_i [-]",
           {},
           false};
  for (double kpa : {30.0, 50.0, 70.0, 90.0}) {
    PlotSeries a{fmt::format("Pm {:g} kPa", kpa), {}, {}, false}, b = a;
    for (double rpm = 1000; rpm <= 6000; rpm += 50) {
      MvemInputs u;
      u.ambient_pressure = m.engine().ambient_pressure;
      u.ambient_temperature = m.engine().ambient_temperature;
      u.throttle_override = c.open_angle;
      u.spark_mbt = true;
      SimState x = m.InitialState(rpm / kRadPerSecToRpm, u);
      x[kPm] = kpa * 1e3;
      SimState dx;
      MvemSignals<double> s;
      m.CalcTimeDerivatives(x.data(), u, dx.data(), &s);
      a.x.push_back(rpm);
      a.y.push_back(s.eta_v);
      b.x.push_back(rpm);
      b.y.push_back(s.eta_i);
    }
    ve.series.push_back(a);
    eta.series.push_back(b);
  }
  batch->Add(ve, (dir / "ve_map").string());
  batch->Add(eta, (dir / "eta_i_map").string());
}

}  // namespace

RunSummary RunPipeline(const RunOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  RunSummary summary;
  auto last = start;
  auto stage = [&](const std::string& name) {
    const auto now = std::chrono::steady_clock::now();
    summary.stages.push_back({name, std::chrono::duration<double>(now - last).count()});
    last = now;
  };
  Progress progress("run");
  progress.Update(0.0, "reading the logs");
  const Dataset d = LoadDataset(o.dataset);
  summary.dataset = d.name;
  const fs::path out(o.out);
  fs::create_directories(out / "compare");
  fs::create_directories(out / "figures");
  auto write = [&](const fs::path& path, const std::string& text) {
    WriteFileAtomically(path.string(), text);
    summary.written.push_back(path.string());
  };

  // The logs and what they feed.
  std::string logs_csv = "file,rows,steady_points,feeds\n";
  std::vector<std::vector<std::string>> logs_rows;
  for (size_t i = 0; i < d.logs.size(); ++i) {
    std::string feeds;
    for (const auto& [slot, idx] : d.by_slot) {
      if (std::find(idx.begin(), idx.end(), i) != idx.end())
        feeds += (feeds.empty() ? "" : " ") + slot;
    }
    const size_t points = OperatingPoints(d.logs[i], {}).size();
    const std::string file = fs::path(d.logs[i].path).filename().string();
    logs_csv += fmt::format("{},{},{},{}\n", file, d.logs[i].rows(), points, feeds);
    logs_rows.push_back({file, std::to_string(d.logs[i].rows()), std::to_string(points), feeds});
  }
  write(out / "logs.csv", logs_csv);
  stage("read and check the logs");

  // Compare every slot the logs feed.
  CompareOptions copts;
  copts.folds = o.folds;
  copts.seed = o.seed;
  std::vector<SlotRun> runs;
  // Every figure of the run, rendered by one gnuplot process next to the validation.
  GnuplotBatch figures;
  figures.set_png(false);
  const char* kSlots[] = {"throttle", "pressure", "ve", "thermal", "friction", "pumping", "load"};
  double step = 0.0;
  for (const char* slot : kSlots) {
    step += 1.0;
    std::vector<DynoLog> logs;
    const std::string feed = std::string(slot) == "pressure" ? "throttle" : slot;
    if (d.by_slot.count(feed) == 0) continue;
    logs = d.LogsFor(feed);
    // Throttle and pressure: the first throttle log (a twin in other names holds the same
    // points). Thermal: the fired logs with the motoring ones for the losses.
    if (feed == "throttle") logs.resize(1);
    if (feed == "thermal") {
      for (const DynoLog& m : d.LogsFor("friction")) {
        if (IsMotoring(m)) logs.push_back(m);
      }
    }
    progress.Update(0.05 + 0.6 * (step - 1.0) / 7.0, std::string("compare ") + slot);
    SlotRun run;
    run.slot = slot;
    try {
      const ComparisonProblem problem =
          ProblemFromLogs(slot, logs, d.engine, CandidateSelection{}, ThrottleFitOptions{});
      run.result = Compare(problem, copts);
    } catch (const InputError& e) {
      summary.warnings.push_back(fmt::format("{}: not compared: {}", slot, e.what()));
      continue;
    }
    const ComparisonFiles files = WriteComparison(run.result, (out / "compare" / slot).string(), 6,
                                                  o.figures ? &figures : nullptr,
                                                  /*every_candidate_panel=*/false);
    summary.written.insert(summary.written.end(), files.written.begin(), files.written.end());
    for (const std::string& w : files.warnings) summary.warnings.push_back(w);
    runs.push_back(std::move(run));
    stage(std::string("compare ") + slot);
  }
  // Choose.
  for (SlotRun& r : runs) {
    const auto chosen = o.chosen.find(r.slot);
    if (chosen != o.chosen.end()) {
      for (const CandidateScore& s : r.result.ranked) {
        if (s.id == chosen->second) r.pick = &s;
      }
      if (r.pick == nullptr) {
        throw InputError(fmt::format("--form {}={}: not among the converged candidates of {}",
                                     r.slot, chosen->second, r.slot));
      }
      r.why = "chosen by the user";
      continue;
    }
    for (const CandidateScore& s : r.result.ranked) {
      if (s.findings.empty() && s.id.find("expr{") == std::string::npos) {
        r.pick = &s;
        break;
      }
    }
    if (r.pick != nullptr) {
      r.why = r.pick == &r.result.ranked.front()
                  ? "best by " + r.result.rank_by
                  : fmt::format(
                        "best by {} among the physically plausible (the best, {}, fails "
                        "a physics check)",
                        r.result.rank_by, r.result.ranked.front().id);
    } else if (!r.result.ranked.empty()) {
      r.pick = &r.result.ranked.front();
      r.why = "best by " + r.result.rank_by + "; no candidate passes every physics check";
      summary.warnings.push_back(
          fmt::format("{}: every candidate fails a physics check; using {}", r.slot, r.pick->id));
    }
  }
  auto run_of = [&](const std::string& slot) -> const SlotRun* {
    for (const SlotRun& r : runs) {
      if (r.slot == slot && r.pick != nullptr) return &r;
    }
    return nullptr;
  };

  // The parameter set.
  nlohmann::json slots = nlohmann::json::object();
  const std::pair<const char*, const char*> kSet[] = {{"throttle", "throttle"},
                                                      {"ve", "ve"},
                                                      {"thermal", "thermal"},
                                                      {"friction", "losses"},
                                                      {"load", "load"}};
  for (const auto& [from, to] : kSet) {
    const SlotRun* r = run_of(from);
    if (r == nullptr) continue;
    FitResult f = r->pick->fit;
    f.slot = to;
    f.version = kVersion;
    f.command_line = "mvemcal run " + o.dataset;
    slots[to] = ToJson(f);
    summary.forms[to] = r->pick->id;
    write(out / fmt::format("fit_{}.csv", to), FitCsv(f));
  }
  // The dynamics: the manifold volume from the throttle steps (with the throttle and ve just
  // chosen) and the crankshaft inertia from the load steps; engine.json's values otherwise.
  std::vector<FitResult> dynamics;
  auto dynamic = [&](const std::string& slot, const std::function<FitResult()>& fit) {
    try {
      FitResult f = fit();
      if (slot != "spark") dynamics.push_back(f);
      f.version = kVersion;
      f.command_line = "mvemcal run " + o.dataset;
      slots[slot] = ToJson(f);
      summary.forms[slot] = f.form_id;
      write(out / fmt::format("fit_{}.csv", slot), FitCsv(f));
    } catch (const InputError& e) {
      summary.warnings.push_back(
          fmt::format("{}: not fitted ({}); engine.json's value is used", slot, e.what()));
    }
  };
  const std::vector<DynoLog> manifold_logs = d.LogsFor("manifold");
  if (!manifold_logs.empty() && slots.contains("throttle") && slots.contains("ve")) {
    dynamic("manifold", [&] {
      const ParameterSet partial = ParseParameterSet(
          {{"engine", EngineSpecToJson(d.engine)}, {"slots", slots}}, d.directory);
      return FitManifoldVolume(manifold_logs.front(), Mvem::FromPartialParameterSet(partial));
    });
  }
  // The spark map from the fired logs: the simulator's default spark (the model's MBT only
  // where a scenario asks for it).
  if (d.by_slot.count("thermal") != 0) {
    dynamic("spark", [&] { return FitSparkMap(d); });
    if (!slots.contains("spark")) summary.warnings.back() += " (the model's MBT is run instead)";
  }
  const std::vector<DynoLog> rotational_logs = d.LogsFor("rotational");
  if (!rotational_logs.empty()) {
    dynamic("rotational", [&] { return FitCrankshaftInertia(rotational_logs.front()); });
  }
  stage("fit the dynamics");

  const nlohmann::json set_json = {
      {"engine", EngineSpecToJson(d.engine)},
      {"slots", slots},
      {"provenance",
       {{"mvemcal_version", kVersion}, {"command_line", "mvemcal run " + o.dataset}}}};
  write(out / "parameters.json", set_json.dump(2) + "\n");

  // Validation, with the comparisons' figures rendered meanwhile.
  progress.Update(0.7, "validate");
  std::vector<std::string> drawn;
  std::string figure_error;
  std::thread renderer([&] {
    if (!figures.Run(&figure_error, &drawn)) drawn.clear();
  });
  const ParameterSet params = ParseParameterSet(set_json, (out / "parameters.json").string());
  ValidationOptions vopts;
  vopts.simulation.record = true;
  ValidationResult v;
  try {
    v = Validate(params, LookupTableModel(d), d, vopts);
  } catch (...) {
    renderer.join();
    throw;
  }
  write(out / "table_6_1.csv", Table61Csv(v.table61));
  write(out / "closure.csv", ClosureCsv(v.closure));
  write(out / "closure_points.csv", ClosurePointsCsv(v.closure_points));
  for (const std::string& n : v.notes) summary.warnings.push_back(n);
  stage("validate");

  // Figures.
  progress.Update(0.85, "figures");
  if (o.figures) {
    GnuplotBatch batch;
    batch.set_png(false);
    AddTimeSeries(v, out / "figures", &batch);
    AddMaps(Mvem::FromParameterSet(params), out / "figures", &batch);
    std::string error;
    if (!batch.Run(&error, &summary.written)) summary.warnings.push_back("figures: " + error);
  }
  renderer.join();
  if (!figure_error.empty()) summary.warnings.push_back("figures: " + figure_error);
  summary.written.insert(summary.written.end(), drawn.begin(), drawn.end());
  stage("figures");

  // The pages.
  std::string md = fmt::format("# mvemcal report: {}\n\n", d.name);
  std::string html = fmt::format("<h1>mvemcal report: {}</h1>\n", HtmlEscape(d.name));
  html += fmt::format(
      "<p>Engine <b>{}</b> ({} cylinders, {:.3g} L). {} logs. mvemcal {}; {}-fold "
      "cross-validation, fold seed {}.</p>\n",
      HtmlEscape(d.engine.name), d.engine.cylinders, d.engine.DisplacedVolume() * 1e3,
      d.logs.size(), kVersion, o.folds, o.seed);
  md += fmt::format("Engine {} ({} cylinders, {:.3g} L), {} logs, mvemcal {}.\n\n", d.engine.name,
                    d.engine.cylinders, d.engine.DisplacedVolume() * 1e3, d.logs.size(), kVersion);
  // Summary of the choices.
  std::vector<std::vector<std::string>> pick_rows;
  md +=
      "## Chosen forms\n\n| slot | form | CV RMSE | RMSE | metric | candidates | why |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const SlotRun& r : runs) {
    if (r.pick == nullptr) continue;
    const std::string n = std::to_string(r.result.ranked.size() + r.result.failed.size());
    pick_rows.push_back(
        {r.slot, r.pick->id, Num(r.pick->cv_rmse), Num(r.pick->rmse), r.result.metric, n, r.why});
    md += fmt::format("| {} | `{}` | {} | {} | {} | {} | {} |\n", r.slot, r.pick->id,
                      Num(r.pick->cv_rmse), Num(r.pick->rmse), r.result.metric, n, r.why);
  }
  html += "<h2>Summary</h2>\n" +
          HtmlTable({"slot", "chosen form", "CV RMSE", "RMSE", "metric", "candidates", "why"},
                    pick_rows, false);
  // The dynamics, fitted by simulation (manifold) and torque balance (crankshaft).
  if (!dynamics.empty()) {
    std::vector<std::vector<std::string>> rows;
    md +=
        "\n## Dynamics\n\n| slot | parameter | value | std error | 95 % interval | unit | how |\n"
        "|---|---|---|---|---|---|---|\n";
    for (const FitResult& f : dynamics) {
      const ParameterEstimate& p = f.params.front();
      const std::string ci = fmt::format("[{}, {}]", Num(p.ci_low), Num(p.ci_high));
      rows.push_back(
          {f.slot, p.name, Num(p.value), Num(p.std_error), ci, p.unit, f.solver_summary});
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", f.slot, p.name, Num(p.value),
                        Num(p.std_error), ci, p.unit, f.solver_summary);
    }
    html += "<h3>Dynamics</h3>\n" +
            HtmlTable({"slot", "parameter", "value", "std error", "95 % interval", "unit", "how"},
                      rows, false);
  }
  html +=
      "<h3>Logs</h3>\n" + HtmlTable({"file", "rows", "steady points", "feeds"}, logs_rows, false);
  if (!summary.warnings.empty()) {
    html += "<h3>Warnings</h3><ul>\n";
    md += "\n## Warnings\n\n";
    for (const std::string& w : summary.warnings) {
      html += "<li class=\"warn\">" + HtmlEscape(w) + "</li>\n";
      md += "- " + w + "\n";
    }
    html += "</ul>\n";
  }
  // Validation tables.
  html +=
      "<h2>Validation: table 6.1</h2>\n<p>The fitted model (simulation) against the same "
      "model with every slot a lookup table built from the measured data (experimental), "
      "at the steady end of each phase of the chapter-6 scenarios. Error % = (simulation - "
      "experimental) / simulation * 100 (eq 6.5); +/- is the 95 % interval from the "
      "parameter covariance.</p>\n" +
      CsvToHtmlTable(Table61Csv(v.table61));
  html +=
      "<h2>Closure against the measurements</h2>\n<p>The fitted model's steady state at "
      "each measured throttle angle and speed.</p>\n" +
      CsvToHtmlTable(ClosureCsv(v.closure));
  md += "\n## Table 6.1\n\n" + Table61Markdown(v.table61) + "\n## Closure\n\n" +
        ClosureMarkdown(v.closure);
  // Figures.
  html += "<h2>Simulation against experiment (figures 6.1-6.6)</h2>\n";
  for (const char* f :
       {"speed", "fig_6_1_throttle_angle", "fig_6_2_throttle_flow", "fig_6_3_manifold_pressure",
        "fig_6_4_eta_v", "fig_6_5_eta_i", "fig_6_6_brake_power"}) {
    html += InlineSvg((out / "figures" / (std::string(f) + ".svg")).string(), f);
  }
  html += "<h2>Fitted maps</h2>\n" +
          InlineSvg((out / "figures" / "ve_map.svg").string(), "eta_v over speed and Pm") +
          InlineSvg((out / "figures" / "eta_i_map.svg").string(), "eta_i over speed and Pm");
  // Per slot: fit tables, ranking, figures.
  html += "<h2>Slots</h2>\n";
  for (const SlotRun& r : runs) {
    html +=
        fmt::format("<h3>{}</h3>\n<p>{}</p>\n", HtmlEscape(r.slot), HtmlEscape(Verdict(r.result)));
    md += fmt::format("\n## {}\n\n{}\n", r.slot, Verdict(r.result));
    if (r.pick != nullptr) {
      html +=
          fmt::format("<p>Fitted parameters of <code>{}</code>:</p>\n", HtmlEscape(r.pick->id)) +
          CsvToHtmlTable(FitCsv(r.pick->fit));
    }
    html += "<p>Ranking:</p>\n" + CsvToHtmlTable(RankingCsv(r.result), 40);
    const fs::path cdir = out / "compare" / r.slot;
    for (const char* f : {"fit", "residuals", "g_forms", "f_forms"}) {
      if (fs::exists(cdir / (std::string(f) + ".svg"))) {
        html += InlineSvg((cdir / (std::string(f) + ".svg")).string(), r.slot + ": " + f);
      }
    }
  }
  html += fmt::format("<p class=\"note\">Generated by mvemcal {} from the dataset {}.</p>\n",
                      kVersion, HtmlEscape(d.name));
  write(out / "summary.md", md);
  write(out / "index.html", HtmlPage("mvemcal report: " + d.name, html));
  stage("pages");
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace mvemcal
