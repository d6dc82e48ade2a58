#include "report/run_report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cctype>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>

#include "data/dynolog/dataset.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "data/dynolog/steady_state.h"
#include "fitters/dynamic/manifold_fit.h"
#include "fitters/select/calibrate.h"
#include "fitters/select/candidates.h"
#include "model/common/atomic_file.h"
#include "model/common/csv_field.h"
#include "model/common/error.h"
#include "model/common/staged_directory.h"
#include "model/forms/maps.h"
#include "mvemcal/version.h"
#include "report/compare_report.h"
#include "report/gnuplot.h"
#include "report/html.h"
#include "report/validation_tables.h"
#include "report/report_text.h"
#include "validation/bands.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

std::string Num(double v, int digits = 4) {
  return std::isfinite(v) ? fmt::format("{:.{}g}", v, digits) : std::string();
}

// The fitted parameters as the page shows them: each value to its standard error's precision
// (two significant digits of the error), the interval at the same place; fit_<slot>.csv keeps
// every digit.
std::string FitHtmlTable(const FitResult& f) {
  std::vector<std::vector<std::string>> rows;
  for (const ParameterEstimate& p : f.params) {
    const Rounded r = RoundToError(p.value, p.std_error);
    const std::string ci = std::isfinite(p.ci_low) && std::isfinite(p.ci_high)
                               ? fmt::format("[{}, {}]", RoundLike(p.ci_low, p.std_error),
                                             RoundLike(p.ci_high, p.std_error))
                               : "";
    std::string note = p.fixed ? "fixed" : "";
    if (p.at_bound) note += note.empty() ? "at a bound" : ", at a bound";
    rows.push_back({p.name, r.value, r.error, ci, p.unit, note});
  }
  return HtmlTable({"parameter", "value", "std error", "95 % interval", "unit", ""}, rows);
}

// What each figure shows, for its caption.
std::string CaptionOf(const std::string& figure) {
  // Name, and whether the figure draws the measured runs (eta_v, eta_i and the brake power
  // are the models' alone: eta_i is not measured on a dyno).
  static const std::map<std::string, std::pair<std::string, bool>> kCaptions = {
      {"speed", {"Engine speed", true}},
      {"fig_6_1_throttle_angle", {"Figure 6.1: throttle angle", true}},
      {"fig_6_2_throttle_flow", {"Figure 6.2: throttle air mass flow", true}},
      {"fig_6_3_manifold_pressure", {"Figure 6.3: manifold pressure", true}},
      {"fig_6_4_eta_v", {"Figure 6.4: volumetric efficiency", false}},
      {"fig_6_5_eta_i", {"Figure 6.5: thermal efficiency", false}},
      {"fig_6_6_brake_power", {"Figure 6.6: brake (net) power", false}}};
  const auto it = kCaptions.find(figure);
  if (it == kCaptions.end()) return figure;
  return it->second.first +
         " over time in the chapter-6 scenarios: the fitted model (solid) against the "
         "lookup-table model (dashed, where the dataset supports one)" +
         (it->second.second ? " and the measured runs (points)" : "") + ", one colour per case.";
}

std::string CompareCaption(const std::string& slot, const std::string& figure) {
  if (figure == "fit") {
    return slot + ": the measured points and the best-ranked candidates' fits through them.";
  }
  if (figure == "residuals") {
    return slot + ": the best-ranked candidates' residuals at the measured points.";
  }
  if (figure == "g_forms") {
    return slot + ": the best-ranked candidates' throttle angle functions g(phi) as fitted.";
  }
  if (figure == "f_forms") {
    return slot +
           ": the best-ranked candidates' pressure-ratio functions f(Pm/P0) as fitted, "
           "against the isentropic standard (dashed).";
  }
  return slot + ": " + figure;
}

// Adds a fit's diagnostics, as MBC's model browser and lmfit show them, to `batch` (none
// without one, --no-figures): measured against predicted with the 1:1 line, residuals against
// predicted and against each input, and a normal QQ plot of the studentized residuals; and
// writes its per-point table (out/points_<slot>.csv, always). False when the fit has no
// observations to show.
bool AddFitDiagnostics(const DiagnosedFit& fit, const fs::path& out, GnuplotBatch* batch,
                       std::vector<std::string>* written) {
  const std::vector<double>& y = fit.observed;
  const std::vector<double>& f = fit.predicted;
  if (y.empty() || f.size() != y.size()) return false;
  const std::string& unit = fit.response;
  const fs::path figures = out / "figures";
  Plot measured{fmt::format("{}: measured against predicted ({})", fit.slot, fit.form_id),
                "predicted " + unit,
                "measured " + unit,
                {},
                false};
  measured.series.push_back({"points", f, y, true, false, 1});
  const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
  measured.series.push_back({"1:1", {*lo, *hi}, {*lo, *hi}, false, true, 8});
  Plot residuals{fmt::format("{}: residuals (measured - predicted) against predicted", fit.slot),
                 "predicted " + unit,
                 "residual " + unit,
                 {},
                 true};
  PlotSeries r{"points", f, {}, true, false, 1};
  for (size_t i = 0; i < y.size(); ++i) r.y.push_back(y[i] - f[i]);
  residuals.series.push_back(r);
  // Against each input: a trend is what the form misses along that input.
  std::vector<Plot> by_input;
  for (const auto& [name, x] : fit.inputs) {
    if (x.size() != y.size()) continue;
    Plot panel{"", name, "residual " + unit, {}, true};
    panel.series.push_back({"points", x, r.y, true, false, 1});
    by_input.push_back(std::move(panel));
  }
  if (batch != nullptr) {
    batch->Add(measured, (figures / ("diag_" + fit.slot + "_measured")).string());
    batch->Add(residuals, (figures / ("diag_" + fit.slot + "_residuals")).string());
    if (!by_input.empty()) {
      batch->AddPanels(
          fmt::format("{}: residuals (measured - predicted) against each input", fit.slot),
          by_input, static_cast<int>(by_input.size()),
          (figures / ("diag_" + fit.slot + "_inputs")).string());
    }
  }
  const PointDiagnostics& d = fit.points;
  if (d.studentized.size() < 3) return true;
  std::vector<double> t = d.studentized;
  std::sort(t.begin(), t.end());
  Plot qq{fmt::format("{}: normal QQ plot of the studentized residuals", fit.slot),
          "standard normal quantile [-]",
          "studentized residual [-]",
          {},
          false};
  PlotSeries q{"points", {}, t, true, false, 1};
  const boost::math::normal normal;
  for (size_t i = 0; i < t.size(); ++i) {
    q.x.push_back(boost::math::quantile(
        normal, (static_cast<double>(i) + 0.5) / static_cast<double>(t.size())));
  }
  qq.series.push_back(q);
  qq.series.push_back(
      {"1:1", {q.x.front(), q.x.back()}, {q.x.front(), q.x.back()}, false, true, 8});
  if (batch != nullptr) batch->Add(qq, (figures / ("diag_" + fit.slot + "_qq")).string());
  std::string csv = "row,where,studentized[-],leverage[-],cooks_distance[-],flagged\n";
  const std::set<size_t> flagged(d.flagged.begin(), d.flagged.end());
  // Where a point comes from, by the log's name (not the path it was run from) and its line.
  auto where = [&d](size_t i) -> std::string {
    if (i >= d.where.size()) return "";
    const size_t colon = d.where[i].rfind(':');
    if (colon == std::string::npos) return CsvField(d.where[i]);
    return CsvField(fs::path(d.where[i].substr(0, colon)).filename().string() +
                    d.where[i].substr(colon));
  };
  for (size_t i = 0; i < d.studentized.size(); ++i) {
    csv += fmt::format("{},{},{:.6g},{:.6g},{:.6g},{}\n", i + 1, where(i), d.studentized[i],
                       i < d.leverage.size() ? d.leverage[i] : NAN,
                       i < d.cooks_distance.size() ? d.cooks_distance[i] : NAN,
                       flagged.count(i) != 0 ? "yes" : "no");
  }
  const fs::path path = out / fmt::format("points_{}.csv", fit.slot);
  WriteFileAtomically(path.string(), csv);
  written->push_back(path.string());
  return true;
}

// The HTML of a fit's diagnostic figures (those AddFitDiagnostics drew) with their captions.
std::string DiagnosticsHtml(const std::string& slot, const fs::path& out) {
  const fs::path fig = out / "figures";
  struct D {
    const char* suffix;
    const char* caption;
  };
  static const D ds[] = {
      {"_measured", ": measured against predicted at the fitted points; on the dashed 1:1 line a "
                    "prediction is exact."},
      {"_residuals", ": residuals against predicted; a trend or a funnel is structure the form "
                     "misses."},
      {"_inputs", ": residuals against each input of the fit; a trend along one is what the "
                  "form misses in that direction."},
      {"_qq", ": the studentized residuals' quantiles against the normal's; off the line in the "
              "tails: heavier tails or outliers."}};
  std::string html;
  for (const D& d : ds) {
    const fs::path svg = fig / ("diag_" + slot + d.suffix + ".svg");
    if (fs::exists(svg)) html += InlineSvg(svg.string(), slot + d.caption);
  }
  return html;
}

}  // namespace

std::string FitCsv(const FitResult& f) {
  std::string out = "parameter,value,std_error,ci95_low,ci95_high,unit,fixed,at_bound\n";
  for (const ParameterEstimate& p : f.params) {
    out += fmt::format("{},{:.9g},{},{},{},{},{},{}\n", CsvField(p.name), p.value,
                       Num(p.std_error, 6), Num(p.ci_low, 9), Num(p.ci_high, 9), CsvField(p.unit),
                       p.fixed ? "yes" : "no",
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
    const char* quantity;  // the trace's (TraceValueOf), and the measured run's if `measured`
    bool measured;
    double scale;  // SI -> the label's unit
  };
  const Q qs[] = {
      {"fig_6_1_throttle_angle", "throttle angle [deg]", "throttle_angle", true, kRadToDeg},
      {"fig_6_2_throttle_flow", "throttle air mass flow [kg/s]", "air_mass_flow", true, 1.0},
      {"fig_6_3_manifold_pressure", "manifold pressure [kPa]", "manifold_pressure", true, 1e-3},
      {"fig_6_4_eta_v", "volumetric efficiency [-]", "eta_v", false, 1.0},
      {"fig_6_5_eta_i", "thermal efficiency [-]", "eta_i", false, 1.0},
      {"fig_6_6_brake_power", "brake (net) power [kW]", "brake_power", false, 1e-3},
      {"speed", "engine speed [rpm]", "engine_speed", true, kRadPerSecToRpm},
  };
  for (const Q& q : qs) {
    Plot p{std::string(q.label) +
               ": fitted model (solid), lookup-table model (dashed), measured run (points)",
           "time [s]",
           q.label,
           {},
           false};
    for (size_t k = 0; k < v.simulation.size(); ++k) {
      if (const DynoLog* run = v.measured[k];
          run != nullptr && q.measured && run->has(q.quantity)) {
        PlotSeries m{fmt::format("{} measured", v.simulation[k].name),
                     {},
                     {},
                     true,
                     false,
                     static_cast<int>(k) + 1};
        const Column& t = run->at("time");
        const Column& y = run->at(q.quantity);
        for (size_t i = 0; i < t.size(); i += 5) {  // 2 Hz of the 10 Hz run
          m.x.push_back(t[i]);
          m.y.push_back(y[i] * q.scale);
        }
        p.series.push_back(std::move(m));
      }
      for (int which = 0; which < 2; ++which) {
        const Trace& t = which == 0 ? v.simulation[k] : v.experimental[k];
        PlotSeries s{fmt::format("{} {}", t.name, which == 0 ? "fitted" : "tables"),
                     {},
                     {},
                     false,
                     which == 1,
                     static_cast<int>(k) + 1};
        const TraceGetter get = TraceValueOf(q.quantity);
        for (const TraceSample& x : t.samples) {
          s.x.push_back(x.time);
          s.y.push_back(get(x) * q.scale);
        }
        if (!s.x.empty()) p.series.push_back(std::move(s));
      }
    }
    if (!p.series.empty()) batch->Add(p, (dir / q.name).string());
  }
}

// The replayed runs (a drive cycle, data/scenario/replay.h): measured (points) against the
// fitted model (line), one figure per quantity and run.
std::vector<std::string> AddReplayFigures(const ValidationResult& v, const fs::path& dir,
                                          GnuplotBatch* batch) {
  struct Q {
    const char* name;
    const char* label;
    const char* column;  // the run's, and the trace's (TraceValueOf)
    double scale;        // SI -> the label's unit
  };
  static const Q qs[] = {
      {"speed", "engine speed [rpm]", "engine_speed", kRadPerSecToRpm},
      {"throttle_angle", "throttle angle [deg]", "throttle_angle", kRadToDeg},
      {"manifold_pressure", "manifold pressure [kPa]", "manifold_pressure", 1e-3},
      {"brake_torque", "brake torque [N*m]", "brake_torque", 1.0}};
  std::vector<std::string> names;
  for (const ReplayResult& r : v.replays) {
    const Column& t = r.run->at("time");
    for (const Q& q : qs) {
      if (!r.run->has(q.column)) continue;
      Plot p{fmt::format("{}: {}, measured (points) and the fitted model replaying it (line)",
                         r.name, q.label),
             "time [s]",
             q.label,
             {},
             false};
      PlotSeries m{"measured", {}, {}, true, false, 1};
      const Column& y = r.run->at(q.column);
      for (size_t i = 0; i < t.size(); i += 5) {  // 2 Hz of a 10 Hz run
        m.x.push_back(t[i] - t.front());
        m.y.push_back(y[i] * q.scale);
      }
      PlotSeries s{"fitted model", {}, {}, false, false, 2};
      const TraceGetter get = TraceValueOf(q.column);
      for (const TraceSample& x : r.simulation.samples) {
        s.x.push_back(x.time);
        s.y.push_back(get(x) * q.scale);
      }
      p.series = {std::move(m), std::move(s)};
      names.push_back(fmt::format("replay_{}_{}", r.name, q.name));
      batch->Add(p, (dir / names.back()).string());
    }
  }
  return names;
}

// Every chosen form's diagnostics (AddFitDiagnostics) at the kept fit's points: the refit's
// own, else the comparison's. Returns the slots whose figures were added.
std::vector<std::string> AddDiagnostics(const Calibration& cal, const fs::path& out,
                                        GnuplotBatch* batch, std::vector<std::string>* written) {
  std::vector<std::string> slots;
  for (const SlotChoice& c : cal.slots) {
    const CandidateScore* p = c.picked();
    if (p == nullptr) continue;
    DiagnosedFit fit{c.slot,
                     p->id,
                     c.result.response,
                     c.refit ? c.refit_observed : c.result.observed,
                     c.refit ? c.refit_predicted : p->prediction,
                     c.refit ? c.refit_inputs : c.result.inputs,
                     c.kept()->points};
    if (AddFitDiagnostics(fit, out, batch, written) && batch != nullptr) slots.push_back(c.slot);
  }
  return slots;
}

// The dynamic fits over their logs, as each fit compared them: the manifold's measured Pm
// over the throttle steps against Pm integrated with the fitted volume (and the fitted
// throttle and VE); the crankshaft's measured speed over the load steps against the speed
// integrated with the fitted inertia and torque bias. At most three logs each.
std::vector<Figure> AddDynamicsFigures(const Dataset& d, const Calibration& cal,
                                       const ParameterSet& params, const fs::path& dir,
                                       GnuplotBatch* batch) {
  std::vector<Figure> figures;
  auto add = [&](const std::string& name, const std::string& title, const std::string& ylabel,
                 const Column& t, const Column& measured, const std::vector<double>& model,
                 double scale, const std::string& caption) {
    PlotSeries m{"measured", {}, {}, true, false, 8}, f{"fitted model", {}, {}, false, false, 1};
    for (size_t i = 0; i < t.size() && i < model.size(); ++i) {
      m.x.push_back(t[i]);
      m.y.push_back(measured[i] * scale);
      f.x.push_back(t[i]);
      f.y.push_back(model[i] * scale);
    }
    batch->Add(Plot{title, "time [s]", ylabel, {m, f}, false}, (dir / name).string());
    figures.push_back({name, caption});
  };
  const auto manifold = cal.fits.find("manifold");
  if (manifold != cal.fits.end() && !manifold->second.params.empty()) {
    const double volume = manifold->second.params.front().value;
    const Mvem model = Mvem::FromParameterSet(params);
    const std::vector<DynoLog> logs = d.LogsFor("manifold");
    for (size_t k = 0; k < logs.size() && k < 3; ++k) {
      const DynoLog& log = logs[k];
      if (!log.has("time") || !log.has("manifold_pressure")) continue;
      add(fmt::format("dynamics_manifold_{}", k + 1),
          fmt::format("manifold pressure over {}: measured against the fitted model (V_m {:.3g} L)",
                      fs::path(log.path).filename().string(), volume * 1e3),
          "manifold pressure [kPa]", log.at("time"), log.at("manifold_pressure"),
          SimulateManifoldPressure(log, model, volume), 1e-3,
          "The manifold fit: the measured manifold pressure over the throttle steps (points) "
          "against the fitted model's, integrated with the fitted volume, throttle and "
          "volumetric efficiency (line).");
    }
  }
  const auto rotational = cal.fits.find("rotational");
  if (rotational != cal.fits.end() && rotational->second.params.size() >= 2) {
    const double inertia = rotational->second.param("inertia").value;
    const double bias = rotational->second.param("torque_bias").value;
    const std::vector<DynoLog> logs = d.LogsFor("rotational");
    for (size_t k = 0; k < logs.size() && k < 3; ++k) {
      const DynoLog& log = logs[k];
      if (WhyNoCrankshaftFit(log)) continue;  // a log without torque or load: the fit said so
      const std::vector<double> speed = IntegrateCrankshaftSpeed(log, inertia, bias);
      add(fmt::format("dynamics_rotational_{}", k + 1),
          fmt::format("engine speed over {}: measured against the fitted crankshaft (I {:.3g} "
                      "kg*m^2)",
                      fs::path(log.path).filename().string(), inertia),
          "engine speed [rpm]", log.at("time"), log.at("engine_speed"), speed, kRadPerSecToRpm,
          "The crankshaft fit: the measured speed over the load steps (points) against the "
          "speed integrated open loop from the measured brake torque and dyno load with the "
          "fitted inertia and torque bias (line); a torque error shows as a drift.");
    }
  }
  return figures;
}

// The fitted sub-models' curves with their 95 % bands (validation/bands.h), over the speed and
// manifold pressure range of the steady points, and for eta_v and eta_i the standard deviation
// of the fitted mean over (speed, Pm), the data points on it.
std::vector<Figure> AddBands(const std::vector<double>& speed, const std::vector<double>& pm,
                             const std::map<std::string, FitResult>& fits,
                             const ParameterSet& params, const fs::path& dir,
                             GnuplotBatch* batch) {
  std::vector<Figure> figures;
  const auto finite = [](const std::vector<double>& v) {
    double lo = INFINITY, hi = -INFINITY;
    for (double x : v) {
      if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
    }
    return std::make_pair(lo, hi);
  };
  auto [w_lo, w_hi] = finite(speed);
  auto [p_lo, p_hi] = finite(pm);
  // Without steady points over speed and Pm (a throttle fit alone): 1000-6000 rpm, 20-95 kPa,
  // and no standard-deviation maps.
  const bool plane = w_hi > w_lo && p_hi > p_lo;
  if (!plane) {
    w_lo = 1000.0 / kRadPerSecToRpm, w_hi = 6000.0 / kRadPerSecToRpm;
    p_lo = 20e3, p_hi = 95e3;
  }
  BandRequest request;
  request.speed_low = w_lo;
  request.speed_high = w_hi;
  // Four pressures over the logged range, to 5 kPa.
  for (int k = 0; k < 4; ++k) {
    const double p = std::round((p_lo + (p_hi - p_lo) * (0.1 + 0.8 * k / 3.0)) / 5e3) * 5e3;
    if (request.pressures.empty() || p > request.pressures.back()) request.pressures.push_back(p);
  }
  for (const auto& [slot, fit] : fits) {
    request.noise[slot] = {fit.stats.s2,
                           static_cast<double>(fit.stats.n) - static_cast<double>(fit.stats.k),
                           fit.stats.relative};
  }
  for (const BandFigure& f : SubModelBands(params, request)) {
    Plot p{f.title, f.xlabel, f.ylabel, {}, false};
    for (size_t k = 0; k < f.curves.size(); ++k) {
      const BandCurve& c = f.curves[k];
      const int color = static_cast<int>(k) + 1;
      if (!c.prediction.empty()) {
        PlotSeries band{k == 0 ? "95 % prediction" : "", c.x, c.y, false, false, color};
        band.low = band.high = c.prediction;
        band.opacity = 0.12;
        p.series.push_back(std::move(band));
      }
      PlotSeries band{k == 0 ? "95 % confidence" : "", c.x, c.y, false, false, color};
      band.low = band.high = c.confidence;
      band.opacity = 0.35;
      p.series.push_back(std::move(band));
      p.series.push_back({c.label, c.x, c.y, false, false, color});
    }
    batch->Add(p, (dir / f.name).string());
    std::string caption = f.title + ".";
    for (const std::string& n : f.notes) caption += " " + n + ".";
    caption[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(caption[0])));
    figures.push_back({f.name, caption});
  }
  for (const StdMap& m : plane ? SubModelStdMaps(params, w_lo, w_hi, p_lo, p_hi, 20)
                               : std::vector<StdMap>{}) {
    Plot p{fmt::format("{}: standard deviation of the fitted {} over speed and manifold pressure, "
                       "with the steady points",
                       m.slot, m.quantity),
           "engine speed [rpm]",
           "manifold pressure [kPa]",
           {},
           false};
    for (double w : m.speed) p.cells.x.push_back(w * kRadPerSecToRpm);
    for (double x : m.pressure) p.cells.y.push_back(x * 1e-3);
    p.cells.value = m.std;
    p.cells.label = "std of " + m.quantity;
    PlotSeries points{"steady points", {}, {}, true, false, 8};
    for (size_t i = 0; i < speed.size(); ++i) {
      points.x.push_back(speed[i] * kRadPerSecToRpm);
      points.y.push_back(pm[i] * 1e-3);
    }
    p.series.push_back(std::move(points));
    batch->Add(p, (dir / m.name).string());
    figures.push_back(
        {m.name,
         fmt::format("The standard deviation of the fitted {} ({}) over the (speed, Pm) plane: the "
                     "square root of the prediction error variance of the fitted mean, from the "
                     "{} fit's covariance; the steady points are marked. It grows away from the "
                     "data.{}",
                     m.quantity, m.slot, m.slot,
                     m.note.empty() ? "" : " Blank where not determined (" + m.note + ").")});
  }
  return figures;
}

// The section of the bands' figures (AddBands).
std::string BandsHtml(const std::vector<Figure>& figures, const fs::path& out) {
  if (figures.empty()) return "";
  std::string html =
      "<h2>Fitted curves, with 95 % bands</h2>\n<p>Each fitted sub-model over its inputs: the "
      "confidence band is where the fitted curve lies, the prediction band where a new "
      "measurement would (the confidence variance plus the fit's residual variance), both "
      "from the slot's parameter covariance by the delta method.</p>\n";
  for (const Figure& f : figures) {
    html += InlineSvg((out / "figures" / (f.name + ".svg")).string(), f.caption);
  }
  return html;
}

// Markdown lines (the page renders them by MarkdownInline): the names in them, a log's, a
// scenario's or a form's, through MarkdownEscape.
std::vector<std::string> TrustStatement(const Calibration& cal, const ValidationResult& v) {
  std::vector<std::string> out;
  bool all = true;
  for (const SlotChoice& c : cal.slots) {
    const CandidateScore* p = c.picked();
    if (p == nullptr) {
      out.push_back(fmt::format("{}: NO FORM: {}.", c.slot, MarkdownEscape(c.why)));
      all = false;
    } else if (!c.validated) {
      out.push_back(fmt::format(
          "{}: NOT VALIDATED. No candidate passes every physics check on the data's envelope; "
          "{} is used, and what it predicts is not to be trusted.",
          c.slot, MarkdownEscape(p->id)));
      all = false;
    } else if (!FullRank(*c.kept())) {
      out.push_back(fmt::format(
          "{}: {} is plausible but rank deficient: the data do not determine every parameter, "
          "so its predictions hold and its separate parameter values do not; the +/- of what "
          "depends on them reads \"not determined\".",
          c.slot, MarkdownEscape(p->id)));
      all = false;
    }
  }
  if (all) {
    out.push_back(
        "Every compared slot is validated: its chosen form passes every physics check on the "
        "data's envelope and the data determine each of its parameters.");
  }
  // Points to look at: the outliers each kept fit flags.
  for (const SlotChoice& c : cal.slots) {
    const FitResult* f = c.kept();
    if (f == nullptr || f->points.flagged.empty()) continue;
    std::string where;
    for (size_t k = 0; k < f->points.flagged.size() && k < 5; ++k) {
      const size_t i = f->points.flagged[k];
      where += fmt::format(
          "{}{} ({:+.1f})", where.empty() ? "" : ", ",
          MarkdownEscape(i < f->points.where.size() ? f->points.where[i]
                                                    : fmt::format("row {}", i + 1)),
          f->points.studentized[i]);
    }
    if (f->points.flagged.size() > 5) where += ", ...";
    out.push_back(fmt::format(
        "{}: {} of {} fitted points flagged as outliers (studentized residual beyond +/-{:g}): "
        "{}; every point's statistics are in points_{}.csv, and `mvemcal fit {} "
        "--exclude-flagged` refits without them.",
        c.slot, f->points.flagged.size(), f->points.studentized.size(),
        PointDiagnostics::kThreshold, where, c.slot, SlotDescriptorOf(c.slot, "report").logs_of));
  }
  const Table61Row* worst = nullptr;
  for (const Table61Row& r : v.table61) {
    if (r.experimental_source != "measured run" || !std::isfinite(r.error_pct)) continue;
    if (worst == nullptr || std::abs(r.error_pct) > std::abs(worst->error_pct)) worst = &r;
  }
  if (worst != nullptr) {
    out.push_back(fmt::format(
        "Against the measured runs (table 6.1, steady phase ends): the largest error is {:+.2f} "
        "% ({}, {}, {}).",
        worst->error_pct, worst->quantity, MarkdownEscape(worst->scenario),
        MarkdownEscape(worst->phase)));
  } else if (!v.table61.empty()) {
    out.push_back(
        "Table 6.1 is against the lookup-table model only: the dataset has no measured "
        "chapter-6 run, so the fitted model is not checked against a measured transient.");
  }
  for (const ReplayResult& r : v.replays) {
    std::string parts;
    for (const TransientError& e : r.errors) {
      parts += fmt::format("{}{} {:.2f} %", parts.empty() ? "" : ", ", e.quantity, e.rms_pct);
    }
    out.push_back(
        fmt::format("Replaying {} (RMS error in % of the measured mean): {}.",
                    MarkdownEscape(r.name), parts));
  }
  return out;
}

// Per log: file, rows, steady points, the slots it feeds.
std::vector<std::vector<std::string>> LogsTable(const Campaign& campaign) {
  const Dataset& d = campaign.dataset();
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < d.logs.size(); ++i) {
    std::string feeds;
    for (const auto& [slot, idx] : d.by_slot) {
      if (std::find(idx.begin(), idx.end(), i) != idx.end())
        feeds += (feeds.empty() ? "" : " ") + slot;
    }
    const size_t points = campaign.PointsOf(d.logs[i]).size();
    rows.push_back({fs::path(d.logs[i].path).filename().string(), std::to_string(d.logs[i].rows()),
                    std::to_string(points), feeds});
  }
  return rows;
}

std::string LogsCsv(const std::vector<std::vector<std::string>>& rows) {
  std::string csv = "file,rows,steady_points,feeds\n";
  for (const std::vector<std::string>& r : rows) {
    // The file and the slots are text; rows and steady points are counts.
    csv += fmt::format("{},{},{},{}\n", CsvField(r.at(0)), r.at(1), r.at(2), CsvField(r.at(3)));
  }
  return csv;
}

// Title, what to trust, the chosen forms.
void AddHeadAndChoices(const Dataset& d, int folds, unsigned long seed, const Calibration& cal,
                       const ValidationResult& v, const std::vector<std::string>& skipped,
                       ReportPages* pages) {
  std::string& md = pages->md;
  std::string& html = pages->html;
  md = fmt::format("# mvemcal report: {}\n\n", MarkdownEscape(d.name));
  html = fmt::format("<h1>mvemcal report: {}</h1>\n", MarkupEscape(d.name));
  html += fmt::format(
      "<p>Engine <b>{}</b> ({} cylinders, {:.3g} L). {} logs. mvemcal {}; {}-fold "
      "cross-validation, fold seed {}.</p>\n",
      MarkupEscape(d.engine.name), d.engine.cylinders, d.engine.DisplacedVolume() * 1e3,
      d.logs.size(), kVersion, folds, seed);
  md += fmt::format("Engine {} ({} cylinders, {:.3g} L), {} logs, mvemcal {}.\n\n",
                    MarkdownEscape(d.engine.name),
                    d.engine.cylinders, d.engine.DisplacedVolume() * 1e3, d.logs.size(), kVersion);
  // What to trust, first.
  html += "<div class=\"verdict\"><p><b>What to trust</b></p><ul>\n";
  md += "## What to trust\n\n";
  for (const std::string& line : TrustStatement(cal, v)) {
    const bool bad = line.find("NOT VALIDATED") != std::string::npos ||
                     line.find("NO FORM") != std::string::npos;
    html += fmt::format("<li{}>{}</li>\n", bad ? " class=\"warn\"" : "", MarkdownInline(line));
    md += "- " + line + "\n";
  }
  for (const std::string& line : skipped) {
    html += fmt::format("<li class=\"warn\">{}</li>\n", MarkupEscape(line));
    md += "- " + MarkdownEscape(line) + "\n";
  }
  html += "</ul></div>\n";
  md += "\n";
  // Summary of the choices.
  std::vector<std::vector<std::string>> pick_rows;
  md +=
      "## Chosen forms\n\n| slot | form | CV RMSE | RMSE | metric | candidates | why |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const SlotChoice& c : cal.slots) {
    const CandidateScore* p = c.picked();
    if (p == nullptr) continue;
    const std::string n = std::to_string(c.result.ranked.size() + c.result.failed.size());
    pick_rows.push_back({c.slot, p->id, Num(p->cv_rmse), Num(p->rmse), c.result.metric, n, c.why});
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", MarkdownEscape(c.slot),
                      MarkdownCode(p->id), Num(p->cv_rmse), Num(p->rmse),
                      MarkdownEscape(c.result.metric), n, MarkdownEscape(c.why));
  }
  html += "<h2>Summary</h2>\n" +
          HtmlTable({"slot", "chosen form", "CV RMSE", "RMSE", "metric", "candidates", "why"},
                    pick_rows, false);
}

// The dynamics, the logs and the warnings.
void AddDynamicsLogsAndWarnings(const Calibration& cal,
                                const std::vector<std::vector<std::string>>& logs_rows,
                                const std::vector<std::string>& warnings, ReportPages* pages) {
  std::string& md = pages->md;
  std::string& html = pages->html;
  // The dynamics, fitted by simulation (manifold) and torque balance (crankshaft).
  if (!cal.dynamics.empty()) {
    std::vector<std::vector<std::string>> rows;
    md +=
        "\n## Dynamics\n\n| slot | parameter | value | std error | 95 % interval | unit | how |\n"
        "|---|---|---|---|---|---|---|\n";
    for (const std::string& slot : cal.dynamics) {
      const FitResult& f = cal.fits.at(slot);
      const ParameterEstimate& p = f.params.front();
      const std::string ci = fmt::format("[{}, {}]", Num(p.ci_low), Num(p.ci_high));
      const Rounded shown = RoundToError(p.value, p.std_error);
      rows.push_back({f.slot, p.name, shown.value, shown.error,
                      fmt::format("[{}, {}]", RoundLike(p.ci_low, p.std_error),
                                  RoundLike(p.ci_high, p.std_error)),
                      p.unit, f.solver_summary});
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", MarkdownEscape(f.slot),
                        MarkdownEscape(p.name), Num(p.value), Num(p.std_error), ci,
                        MarkdownEscape(p.unit), MarkdownEscape(f.solver_summary));
    }
    html += "<h3>Dynamics</h3>\n" +
            HtmlTable({"slot", "parameter", "value", "std error", "95 % interval", "unit", "how"},
                      rows, false);
  }
  html +=
      "<h3>Logs</h3>\n" + HtmlTable({"file", "rows", "steady points", "feeds"}, logs_rows, false);
  if (!warnings.empty()) {
    html += "<h3>Warnings</h3><ul>\n";
    md += "\n## Warnings\n\n";
    for (const std::string& w : warnings) {
      html += "<li class=\"warn\">" + MarkupEscape(w) + "</li>\n";
      md += "- " + MarkdownEscape(w) + "\n";
    }
    html += "</ul>\n";
  }
}

// Table 6.1, the measured runs, closure and the figures.
void AddValidation(const ValidationResult& v, const std::vector<std::string>& replay_figures,
                   const fs::path& out, ReportPages* pages) {
  std::string& md = pages->md;
  std::string& html = pages->html;
  // Validation tables.
  html +=
      "<h2>Validation: table 6.1</h2>\n<p>The fitted model (simulation) against the "
      "measured run of each chapter-6 case (experimental: the median over the last 5 s of "
      "each phase; where the dataset has no run of a case, the lookup-table model stands in, "
      "as experimental_source says), at the steady end of each phase. Error % = (simulation - "
      "experimental) / simulation * 100 (eq 6.5); +/- is the 95 % interval from the "
      "parameter covariance. eta_i is not measured on a dyno. The lookup-table model (every "
      "slot a table smoothed from the measured points) is a second reference, a model, with "
      "its own error against the measured run. Every column (time, the experimental source, "
      "the lookup-table model's value) is in <a href=\"table_6_1.csv\">table_6_1.csv</a>.</p>\n" +
      CsvColumnsToHtmlTable(
          Table61Csv(v.table61),
          {"quantity", "unit", "scenario", "phase", "simulation", "simulation_u95", "experimental",
           "error_pct", "error_pct_u95", "u95_note", "lookup_error_pct"});
  // Where a +/- leans on a parameter the fit left at a bound, the page says so beside it.
  std::map<std::string, std::set<std::string>> caveats;
  for (const Table61Row& r : v.table61) {
    if (!r.u95_caveat.empty()) caveats[r.u95_caveat].insert(r.quantity);
  }
  for (const auto& [bound, quantities] : caveats) {
    html += fmt::format(
        "<p class=\"warn\">The +/- of {} moves with {} at its bound: it treats the parameter as "
        "free, as its interval does, and a linearisation there can understate it (the column "
        "u95_caveat of table_6_1.csv).</p>\n",
        MarkupEscape(fmt::format("{}", fmt::join(quantities, ", "))), MarkupEscape(bound));
  }
  if (!v.transient.empty()) {
    html +=
        "<h2>Validation: the measured runs, whole</h2>\n<p>The fitted model replaying each "
        "run, against the run at every sample (the first second left out): a chapter-6 run "
        "by its scenario (speed setpoint steps and the load step on the fitted load model); "
        "a run that names no scenario (a drive cycle) by its own logged speed setpoint and "
        "measured dyno load, the model's controller finding the throttle.</p>\n" +
        CsvColumnsToHtmlTable(TransientCsv(v.transient), {"scenario", "quantity", "unit", "samples",
                                                          "rms", "max_abs", "rms_pct"});
    md += "\n## Measured runs, whole\n\n" + TransientMarkdown(v.transient);
  }
  html +=
      "<h2>Closure against the measurements</h2>\n<p>The fitted model's steady state at "
      "each measured throttle angle and speed.</p>\n" +
      CsvColumnsToHtmlTable(ClosureCsv(v.closure),
                            {"quantity", "region", "points", "median_abs_error_pct",
                             "p95_abs_error_pct", "worst_error_pct", "median_u95_pct", "u95_note"});
  md += "\n## Table 6.1\n\n" + Table61Markdown(v.table61) + "\n## Closure\n\n" +
        ClosureMarkdown(v.closure);
  // Figures.
  html += "<h2>Simulation against experiment (figures 6.1-6.6)</h2>\n";
  for (const char* f :
       {"speed", "fig_6_1_throttle_angle", "fig_6_2_throttle_flow", "fig_6_3_manifold_pressure",
        "fig_6_4_eta_v", "fig_6_5_eta_i", "fig_6_6_brake_power"}) {
    html += InlineSvg((out / "figures" / (std::string(f) + ".svg")).string(), CaptionOf(f));
  }
  if (!replay_figures.empty()) {
    html += "<h2>Replayed runs: measured against the fitted model</h2>\n";
    for (const std::string& f : replay_figures) {
      html += InlineSvg((out / "figures" / (f + ".svg")).string(),
                        f + ": the measured run (points) against the fitted model replaying it.");
    }
  }
}

// Per slot: the verdict, the fitted parameters, the ranking and its figures.
void AddSlots(const Dataset& d, const Calibration& cal, const fs::path& out,
              const std::vector<std::string>& diagnosed, ReportPages* pages) {
  std::string& md = pages->md;
  std::string& html = pages->html;
  // Per slot: fit tables, ranking, figures.
  html += "<h2>Slots</h2>\n";
  for (const SlotChoice& r : cal.slots) {
    html += fmt::format("<h3>{}</h3>\n<p>{}</p>\n", MarkupEscape(r.slot),
                        MarkdownInline(Verdict(r.result)));
    md += fmt::format("\n## {}\n\n{}\n", MarkdownEscape(r.slot), Verdict(r.result));
    if (r.picked() != nullptr) {
      html += fmt::format("<p>Fitted parameters of <code>{}</code>:</p>\n",
                          MarkupEscape(r.picked()->id)) +
              FitHtmlTable(*r.kept());
    }
    html += fmt::format(
                "<p>Ranking (the key columns: cv_rmse is the {1}-fold cross-validated RMSE, "
                "press_rmse the leave-one-out (PRESS) RMSE from the fit's own leverages; every "
                "column is in <a href=\"compare/{0}/compare.csv\">compare/{0}/compare.csv</a>, "
                "every candidate's parameters with their standard errors and correlations in "
                "<a href=\"compare/{0}/compare.json\">compare/{0}/compare.json</a>):</p>\n",
                MarkupEscape(r.slot), r.result.folds) +
            CsvColumnsToHtmlTable(RankingCsv(r.result),
                                  {"rank", "candidate", "status", "k", "n", "cv_rmse", "press_rmse",
                                   "r2", "adj_r2", "rel_p95_pct", "plausibility"},
                                  40);
    if (!r.result.failed.empty()) {
      html += "<p>Failed candidates:</p><ul>\n";
      for (const CandidateScore& f : r.result.failed) {
        html +=
            fmt::format("<li><code>{}</code>: {}</li>\n", MarkupEscape(f.id), MarkupEscape(f.failure));
      }
      html += "</ul>\n";
    }
    const fs::path cdir = out / "compare" / r.slot;
    for (const char* f : {"fit", "residuals", "g_forms", "f_forms"}) {
      if (fs::exists(cdir / (std::string(f) + ".svg"))) {
        html += InlineSvg((cdir / (std::string(f) + ".svg")).string(), CompareCaption(r.slot, f));
      }
    }
    if (std::find(diagnosed.begin(), diagnosed.end(), r.slot) != diagnosed.end()) {
      const CandidateScore& p = *r.picked();
      const std::string table = "points_" + r.slot + ".csv";
      html += fmt::format(
          "<p>Diagnostics of <code>{}</code>{}:</p>\n", MarkupEscape(p.id),
          fs::exists(out / table)
              ? fmt::format(" (its per-point studentized residuals, leverages and Cook's "
                            "distances, flagged beyond +/-{:g}, are in <a href=\"{}\">{}</a>)",
                            PointDiagnostics::kThreshold, MarkupEscape(table), MarkupEscape(table))
              : std::string(" (no per-point statistics: the fit has none)"));
      html += DiagnosticsHtml(r.slot, out);
    }
  }
  html += fmt::format("<p class=\"note\">Generated by mvemcal {} from the dataset {}.</p>\n",
                      kVersion, MarkupEscape(d.name));
}

// Links to the report's tables, the parameter set and the Markdown summary (the figures are
// inline), by their paths in the report.
std::string FilesSection(const fs::path& out, const std::vector<std::string>& written,
                         const std::string& lead) {
  std::vector<std::string> files;
  for (const std::string& w : written) {
    const fs::path rel = fs::path(w).lexically_relative(out);
    const std::string ext = rel.extension().string();
    if (rel.empty() || *rel.begin() == "..") continue;
    if (ext == ".csv" || ext == ".json" || ext == ".md") files.push_back(rel.generic_string());
  }
  std::sort(files.begin(), files.end());
  std::string html = "<h2>Files</h2>\n<p>" + lead + "</p><ul class=\"files\">\n";
  for (const std::string& f : files) {
    html += fmt::format("<li><a href=\"{0}\">{0}</a></li>\n", MarkupEscape(f));
  }
  return html + "</ul>\n";
}

std::vector<std::string> WriteFitReport(const FitResult& fit, const DiagnosedFit& diagnosed,
                                        const EngineSpec& engine, const std::string& dir) {
  StagedDirectory staged(dir);
  const fs::path& out = staged.path();
  fs::create_directories(out / "figures");
  std::vector<std::string> written;
  auto write = [&](const fs::path& path, const std::string& text) {
    WriteFileAtomically(path.string(), text);
    written.push_back(path.string());
  };
  write(out / "FIT.json", ToJson(fit).dump(2) + "\n");
  write(out / fmt::format("fit_{}.csv", fit.slot), FitCsv(fit));
  GnuplotBatch batch;
  batch.set_png(false);
  const bool diagnosed_any = AddFitDiagnostics(diagnosed, out, &batch, &written);
  // The bands of the fit's curves, from a parameter set of this one fit (by the set's slot
  // name: friction and pumping fits are its "losses").
  ParameterSet set;
  set.engine = engine;
  set.source = "the fit";
  SlotParameters slot = ToSlotParameters(fit);
  std::vector<Figure> bands;
  // The slots whose curves have bands: the throttle's and those of a compared response.
  const std::string name = slot.slot;
  const SlotDescriptor* d = FindSlotDescriptor(name);
  if (d != nullptr && std::string(d->parameters) == name &&
      (d->fitter == SlotFitter::kThrottle ||
       (d->fitter == SlotFitter::kForms && *d->response != '\0'))) {
    set.slots[name] = std::move(slot);
    std::vector<double> speed, pm;
    for (const auto& [input, x] : diagnosed.inputs) {
      if (input == "engine speed [rpm]") {
        for (double v : x) speed.push_back(v / kRadPerSecToRpm);
      } else if (input == "manifold pressure [kPa]") {
        for (double v : x) pm.push_back(v * 1e3);
      }
    }
    bands = AddBands(speed, pm, {{name, fit}}, set, out / "figures", &batch);
  }
  std::string error;
  std::vector<std::string> drawn;
  if (!batch.empty() && !batch.Run(&error, &drawn)) drawn.clear();
  written.insert(written.end(), drawn.begin(), drawn.end());
  std::string html = fmt::format("<h1>mvemcal fit: {} ({})</h1>\n", MarkupEscape(fit.slot),
                                 MarkupEscape(fit.form_id));
  html += fmt::format("<p>{} observations, {} free parameters, R^2 {}, RMSE {} ({}).{}</p>\n",
                      fit.stats.n, fit.stats.k, Num(fit.stats.r2), Num(fit.stats.rmse),
                      fit.stats.relative ? "of relative residuals" : MarkupEscape(diagnosed.response),
                      fit.converged() ? "" : " The fit did NOT converge.");
  if (!fit.warnings.empty() || !error.empty()) {
    html += "<ul>\n";
    for (const std::string& w : fit.warnings) html += "<li class=\"warn\">" + MarkupEscape(w) + "</li>\n";
    if (!error.empty()) html += "<li class=\"warn\">figures: " + MarkupEscape(error) + "</li>\n";
    html += "</ul>\n";
  }
  html += "<h2>Parameters</h2>\n" + FitHtmlTable(fit);
  if (diagnosed_any) {
    const std::string table = "points_" + fit.slot + ".csv";
    html += "<h2>Diagnostics</h2>\n";
    if (fs::exists(out / table)) {
      html += fmt::format(
          "<p>Per-point studentized residuals, leverages and Cook's distances, flagged beyond "
          "+/-{:g}: <a href=\"{}\">{}</a>.</p>\n",
          PointDiagnostics::kThreshold, MarkupEscape(table), MarkupEscape(table));
    }
    html += DiagnosticsHtml(fit.slot, out);
  }
  html += BandsHtml(bands, out);
  html += FilesSection(out, written,
                       "The fit result (<a href=\"FIT.json\">FIT.json</a>, as <code>--out</code> "
                       "writes it) and every table of this report, whole:");
  write(out / "index.html", HtmlPage(fmt::format("mvemcal fit: {}", fit.slot), html));
  staged.Commit(&written);
  return written;
}

}  // namespace mvemcal
