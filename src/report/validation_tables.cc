#include "report/validation_tables.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "model/common/atomic_file.h"
#include "model/common/csv_field.h"
#include "model/common/text_escape.h"
#include "model/units/units.h"
#include "sim/simulator.h"

namespace mvemcal {
namespace {

// A +/- cell: empty when not determined (NaN).
std::string U95(double v, const char* format) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string();
}

}  // namespace

std::string ReplayCsv(const ReplayResult& r) {
  struct Q {
    const char* column;  // the log's, and the trace's (TraceValueOf)
    const char* header;  // unit in brackets
    double scale;
  };
  static const Q qs[] = {{"engine_speed", "engine_speed[rpm]", kRadPerSecToRpm},
                         {"throttle_angle", "throttle_angle[deg]", kRadToDeg},
                         {"manifold_pressure", "manifold_pressure[kPa]", 1e-3},
                         {"air_mass_flow", "air_mass_flow[g/s]", 1e3},
                         {"brake_torque", "brake_torque[N*m]", 1.0},
                         {"load_power", "load_power[kW]", 1e-3}};
  const DynoLog& run = *r.run;
  std::string out = "time[s]";
  for (const Q& q : qs) {
    if (run.has(q.column)) out += fmt::format(",measured_{}", q.header);
    out += fmt::format(",simulated_{}", q.header);
  }
  out += "\n";
  const Column& t = run.at("time");
  for (size_t i = 0; i < t.size(); ++i) {
    const double ts = t[i] - t.front();
    if (ts > r.simulation.samples.back().time + 1e-9) break;
    const TraceSample& x = r.simulation.At(ts);
    out += fmt::format("{:.6g}", ts);
    for (const Q& q : qs) {
      if (run.has(q.column)) out += fmt::format(",{:.6g}", run.at(q.column)[i] * q.scale);
      out += fmt::format(",{:.6g}", TraceValueOf(q.column)(x) * q.scale);
    }
    out += "\n";
  }
  return out;
}

std::string Table61Csv(const std::vector<Table61Row>& rows) {
  std::string out =
      "quantity,unit,scenario,phase,time[s],simulation,simulation_u95,experimental,error_pct,"
      "error_pct_u95,u95_note,experimental_source,lookup_model,lookup_error_pct,u95_caveat\n";
  for (const Table61Row& r : rows) {
    // Not determined: empty +/- cells and the reason, never a number. Not measured (eta_i on a
    // dyno): empty experimental and error cells.
    out += fmt::format("{},{},{},{},{:g},{:.6g},{},{},{},{},{},{},{},{},{}\n",
                       CsvField(r.quantity), CsvField(r.unit), CsvField(r.scenario),
                       CsvField(r.phase), r.time, r.simulation,
                       U95(r.simulation_u95, "{:.3g}"), U95(r.experimental, "{:.6g}"),
                       U95(r.error_pct, "{:.4g}"), U95(r.error_u95, "{:.3g}"),
                       r.u95_note.empty() ? "" : CsvField("not determined (" + r.u95_note + ")"),
                       CsvField(r.experimental_source), U95(r.lookup_model, "{:.6g}"),
                       U95(r.lookup_error_pct, "{:.4g}"),
                       r.u95_caveat.empty() ? "" : CsvField("at a bound (" + r.u95_caveat + ")"));
  }
  return out;
}

std::string TransientCsv(const std::vector<TransientError>& rows) {
  std::string out = "scenario,quantity,unit,samples,rms,max_abs,rms_pct\n";
  for (const TransientError& r : rows) {
    out += fmt::format("{},{},{},{},{:.4g},{:.4g},{:.3g}\n", CsvField(r.scenario),
                       CsvField(r.quantity), CsvField(r.unit), r.samples, r.rms, r.max_abs, r.rms_pct);
  }
  return out;
}

std::string TransientMarkdown(const std::vector<TransientError>& rows) {
  std::string out =
      "| run | quantity | RMS error | max error | RMS % of mean |\n|---|---|---|---|---|\n";
  for (const TransientError& r : rows) {
    out += fmt::format("| {} | {} [{}] | {:.3g} | {:.3g} | {:.2f} |\n",
                       MarkdownEscape(r.scenario), MarkdownEscape(r.quantity),
                       MarkdownEscape(r.unit), r.rms, r.max_abs, r.rms_pct);
  }
  return out;
}

std::string Table61Markdown(const std::vector<Table61Row>& rows) {
  std::string out =
      "| quantity | phase | simulation | +/- (95 %) | experimental | error % | +/- | "
      "lookup-table model | its error % |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const Table61Row& r : rows) {
    const std::string nd = "not determined";
    const std::string nm = "not measured";
    out += fmt::format("| {} [{}] | {} | {:.4g} | {} | {} | {} | {} | {} | {} |\n",
                       MarkdownEscape(r.quantity), MarkdownEscape(r.unit), MarkdownEscape(r.phase),
                       r.simulation,
                       r.u95_note.empty() ? U95(r.simulation_u95, "{:.2g}") : nd,
                       std::isnan(r.experimental) ? nm : fmt::format("{:.4g}", r.experimental),
                       std::isnan(r.error_pct) ? "" : fmt::format("{:.2f}", r.error_pct),
                       r.u95_note.empty() ? U95(r.error_u95, "{:.2f}") : nd,
                       U95(r.lookup_model, "{:.4g}"), U95(r.lookup_error_pct, "{:.2f}"));
  }
  return out;
}

std::string ClosureCsv(const std::vector<ClosureSummary>& rows) {
  std::string out =
      "quantity,region,points,median_abs_error_pct,p95_abs_error_pct,worst_error_pct,"
      "median_u95_pct,u95_note\n";
  for (const ClosureSummary& r : rows) {
    const char* note = !r.u95_computed                   ? "not computed"
                       : std::isfinite(r.median_u95_pct) ? ""
                                                         : "not determined (rank deficient)";
    out += fmt::format("{},{},{},{:.4g},{:.4g},{:.4g},{},{}\n", CsvField(r.quantity),
                       CsvField(r.region), r.points, r.median_abs_pct, r.p95_abs_pct, r.worst_pct,
                       U95(r.median_u95_pct, "{:.3g}"), CsvField(note));
  }
  return out;
}

std::string ClosurePointsCsv(const std::vector<ClosurePoint>& points) {
  std::string out =
      "line,region,engine_speed[rpm],throttle_angle[deg],measured_pm[kPa],model_pm[kPa],"
      "model_pm_u95[kPa],measured_air_flow[kg/s],model_air_flow[kg/s],model_air_flow_u95[kg/s],"
      "measured_torque[N*m],model_torque[N*m],model_torque_u95[N*m],status,"
      "load_driven_angle[deg],load_driven_pm[kPa],load_driven_air_flow[kg/s]\n";
  for (const ClosurePoint& c : points) {
    out += fmt::format(
        "{},{},{:.5g},{:.4g},{:.5g},{:.5g},{},{:.5g},{:.5g},{},{:.5g},"
        "{:.5g},{},{},{},{},{}\n",
        c.line, CsvField(c.region), c.speed_rpm, c.angle_deg, c.measured_pm, c.model_pm,
        U95(c.pm_u95, "{:.3g}"), c.measured_flow, c.model_flow, U95(c.flow_u95, "{:.3g}"),
        c.measured_torque, c.model_torque, U95(c.torque_u95, "{:.3g}"), CsvField(c.ok ? "ok" : c.why),
        U95(c.load_angle_deg, "{:.4g}"), U95(c.load_pm, "{:.5g}"), U95(c.load_flow, "{:.5g}"));
  }
  return out;
}

std::string ClosureMarkdown(const std::vector<ClosureSummary>& rows) {
  std::string out =
      "| quantity | region | points | median abs error % | p95 abs error % | worst error % | "
      "median +/- % |\n|---|---|---|---|---|---|---|\n";
  for (const ClosureSummary& r : rows) {
    out += fmt::format("| {} | {} | {} | {:.2f} | {:.2f} | {:.2f} | {} |\n",
                       MarkdownEscape(r.quantity), MarkdownEscape(r.region),
                       r.points, r.median_abs_pct, r.p95_abs_pct, r.worst_pct,
                       !r.u95_computed                   ? std::string("not computed")
                       : std::isfinite(r.median_u95_pct) ? fmt::format("{:.2f}", r.median_u95_pct)
                                                         : std::string("not determined"));
  }
  return out;
}

std::string ValidationMarkdown(const ValidationResult& v) {
  std::string out = "# Validation\n\n";
  if (!v.table61.empty()) {
    out +=
        "## Table 6.1: fitted model (simulation) against the measured runs (experimental)\n\n"
        "Error % = (simulation - experimental) / simulation * 100 (eq 6.5); +/- is the 95 % "
        "interval of the simulation value from the parameter covariance (delta method); where "
        "the dataset has no measured run of a case, the lookup-table model is the "
        "experimental.\n\n";
    out += Table61Markdown(v.table61);
  }
  if (!v.transient.empty()) {
    out +=
        "\n## Measured runs, whole\n\nThe fitted model's simulation against every sample "
        "of each measured run (the first second left out).\n\n";
    for (const ReplayResult& r : v.replays) {
      out += fmt::format(
          "- {}: replayed from its measured {}\n", MarkdownEscape(r.name),
          r.mode == ReplayMode::kSpeed
              ? "speed (the model's controller on the throttle) and dyno load"
          : r.mode == ReplayMode::kThrottle
              ? "throttle angle (open loop) and dyno load"
              : "speed, held by the dyno, and throttle angle (Pm, air flow and torque come out)");
    }
    if (!v.replays.empty()) out += "\n";
    out += TransientMarkdown(v.transient);
  }
  if (!v.closure.empty()) {
    out +=
        "\n## Closure against the measured operating points\n\nThe fitted model's steady "
        "state at each measured throttle angle and speed, against what was measured.\n\n";
    out += ClosureMarkdown(v.closure);
  }
  if (!v.notes.empty()) {
    out += "\n## Notes\n\n";
    for (const std::string& n : v.notes) out += "- " + MarkdownEscape(n) + "\n";
  }
  return out;
}

void WriteValidation(const ValidationResult& v, const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const fs::path d(dir);
  if (!v.table61.empty())
    WriteFileAtomically((d / "table_6_1.csv").string(), Table61Csv(v.table61));
  if (!v.closure.empty()) {
    WriteFileAtomically((d / "closure.csv").string(), ClosureCsv(v.closure));
    WriteFileAtomically((d / "closure_points.csv").string(), ClosurePointsCsv(v.closure_points));
  }
  if (!v.transient.empty()) {
    WriteFileAtomically((d / "transient.csv").string(), TransientCsv(v.transient));
  }
  for (const ReplayResult& r : v.replays) {
    WriteFileAtomically((d / ("replay_" + r.name + ".csv")).string(), ReplayCsv(r));
  }
  WriteFileAtomically((d / "validation.md").string(), ValidationMarkdown(v));
}

}  // namespace mvemcal
