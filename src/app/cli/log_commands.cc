// `mvemcal inspect LOG.csv --engine E` and `mvemcal generate-dataset --out DIR`.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "app/cli/commands.h"
#include "app/cli/relax_options.h"
#include "app/cli/steady_options.h"
#include "data/dynolog/campaign.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/steady_state.h"
#include "data/synth/reference_engine.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/common/output_path.h"
#include "model/engine/engine_spec.h"
#include "model/units/quantities.h"
#include "model/units/units.h"

namespace mvemcal {
namespace {

struct InspectOptions {
  std::string log;
  std::string engine;
  std::string columns;
  RelaxOptions relax;
  SteadyFlags steady;
  std::string use_slot;    // --for SLOT: require what that slot's fit needs
  std::string points_out;  // --points-out FILE: the operating points as a CSV
};

// The metadata file written beside the points of --points-out PATH: PATH's stem + .meta.json.
std::string MetaPathOf(const std::string& path) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + ".meta.json")).string();
}

// Writes the operating points as a canonical steady-points CSV, SI units, with each
// quantity's standard deviation and the sample count. Temporary file, then rename.
void WritePoints(const std::string& path, const DynoLog& log,
                 const std::vector<OperatingPoint>& points) {
  std::vector<std::string> quantities;
  // Time is a window's, not a point's; throttle position is written as its angle.
  for (const LogColumn& c : log.columns) {
    if (c.quantity != "time" && c.quantity != "throttle_position") quantities.push_back(c.quantity);
  }
  // A plain CSV (pandas.read_csv reads it as it is); the log's '#' lines go beside it, into
  // PATH's stem + ".meta.json", with the log they came from.
  std::string text;
  std::string header;
  for (const std::string& q : quantities) {
    const char* unit = SiSymbol(FindQuantity(q)->dimension);
    header += fmt::format("{}[{}],", q, unit);
  }
  for (const std::string& q : quantities) {
    header += fmt::format("{}_std[{}],", q, SiSymbol(FindQuantity(q)->dimension));
  }
  text += header + "samples[-],window_start[s],window_end[s],first_line[-],last_line[-]\n";
  for (const OperatingPoint& p : points) {
    std::string row;
    for (const std::string& q : quantities) row += fmt::format("{:.10g},", p.mean.at(q));
    for (const std::string& q : quantities) row += fmt::format("{:.6g},", p.stddev.at(q));
    text += row + fmt::format("{},{:.10g},{:.10g},{},{}\n", p.count, p.t_begin, p.t_end,
                              p.first_line, p.last_line);
  }
  nlohmann::json meta = {{"operating_points_of", log.path},
                         {"written_by", "mvemcal inspect --points-out"},
                         {"metadata", log.metadata}};
  WriteFileAtomically(MetaPathOf(path), meta.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  WriteFileAtomically(path, text);
}

// The unit an engineer reads a quantity in, for the ranges table.
const char* DisplayUnit(const std::string& quantity) {
  const QuantityInfo* q = FindQuantity(quantity);
  if (q == nullptr) return "-";
  switch (q->dimension) {
    case Dimension::kPressure:
      return "kPa";
    case Dimension::kAngularSpeed:
      return "rpm";
    case Dimension::kAngle:
      return "deg";
    case Dimension::kMassFlow:
      return "g/s";
    case Dimension::kPower:
      return "kW";
    default:
      return SiSymbol(q->dimension);
  }
}

double Show(const std::string& quantity, double si) {
  const QuantityInfo* q = FindQuantity(quantity);
  if (q == nullptr) return si;
  return FindUnit(DisplayUnit(quantity))->FromSi(si);
}

void RunInspect(const InspectOptions& o) {
  std::unique_ptr<EngineSpec> engine;
  if (!o.engine.empty()) engine = std::make_unique<EngineSpec>(LoadEngineSpec(o.engine));
  ReadOptions read;
  read.engine = engine.get();
  if (!o.columns.empty()) read.column_map = LoadColumnMap(o.columns);
  read.relax = o.relax.Get();
  read.use = "inspect";
  if (!o.use_slot.empty()) {
    const SlotDescriptor& slot = SlotDescriptorOf(o.use_slot, "--for");
    read.required = slot.reads;
    read.use = fmt::format("the {} fit", o.use_slot);
    read.min_rows = slot.min_rows;
  }
  const SteadyStateOptions steady = o.steady.Get();
  const DynoLog log = ReadDynoLog(o.log, read);
  // The windows and points the fits take with these options.
  const Campaign campaign = CampaignOfLogs({log}, {}, steady);

  // Text from the log (its path, '#' lines, headers) through Printable (error.h): an escape
  // sequence in it is shown as \x1b, never sent to the terminal.
  std::cout << Printable(fmt::format("{}: {} rows, {}\n", log.path, log.rows(),
                                     log.is_time_series() ? "time series"
                                                          : "table of steady points"));
  for (const std::string& m : log.metadata) std::cout << "  # " << Printable(m) << '\n';
  if (const std::string boost = BoostWarning(log); !boost.empty()) {
    std::cout << "  warning: " << Printable(boost) << '\n';
  }
  for (const std::string& w : RelaxedWarnings(log)) {
    std::cout << "  warning: " << Printable(w) << '\n';
  }
  std::cout << fmt::format("\n  {:<22} {:<26} {:<10} {:>12} {:>12} {:>12}  {}\n", "quantity",
                           "column", "file unit", "min", "mean", "max", "shown in");
  for (const LogColumn& c : log.columns) {
    const Column& v = log.at(c.quantity);
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    double sum = 0.0;
    for (double x : v) sum += x;
    const std::string source = c.defaulted ? "(engine.json default)"
                               : c.derived ? "(" + c.unit + ")"
                                           : fmt::format("{} (col {})", c.header, c.field);
    std::cout << fmt::format("  {:<22} {:<26} {:<10} {:>12.5g} {:>12.5g} {:>12.5g}  {}\n",
                             c.quantity, Printable(source),
                             Printable(c.defaulted || c.derived ? "" : c.unit),
                             Show(c.quantity, *lo), Show(c.quantity, sum / v.size()),
                             Show(c.quantity, *hi), DisplayUnit(c.quantity));
  }
  if (!log.ignored_columns.empty()) {
    std::string list;
    for (const std::string& c : log.ignored_columns) list += (list.empty() ? "" : ", ") + c;
    std::cout << "  ignored columns: " << Printable(list) << '\n';
  }

  if (log.is_time_series()) {
    const std::vector<SteadyWindow>& windows = campaign.WindowsOf(log);
    const std::vector<OperatingPoint>& points = campaign.PointsOf(log);
    size_t kept = 0;
    for (const SteadyWindow& w : windows) kept += w.end - w.begin;
    std::cout << fmt::format(
        "\n  steady-state windows: {} (min {:g} s; tolerances {:g} rpm, {:g} kPa, {:g} deg, "
        "{:g} % flow; {} of {} rows kept, transitions dropped)\n",
        windows.size(), steady.min_duration, o.steady.speed_tolerance_rpm,
        o.steady.pressure_tolerance_kpa, o.steady.throttle_tolerance_deg,
        o.steady.flow_tolerance_percent, kept, log.rows());
    std::vector<std::string> shown;
    for (const char* q :
         {"engine_speed", "throttle_angle", "manifold_pressure", "air_mass_flow", "brake_torque"}) {
      if (log.has(q)) shown.push_back(q);
    }
    std::string head = fmt::format("  {:>4} {:>9} {:>9} {:>6}", "#", "t0 [s]", "t1 [s]", "n");
    for (const std::string& q : shown)
      head += fmt::format(" {:>22}", q + " [" + DisplayUnit(q) + "]");
    std::cout << head << '\n';
    for (size_t i = 0; i < points.size(); ++i) {
      const OperatingPoint& p = points[i];
      std::string line =
          fmt::format("  {:>4} {:>9.2f} {:>9.2f} {:>6}", i + 1, p.t_begin, p.t_end, p.count);
      for (const std::string& q : shown) {
        line += fmt::format(" {:>12.5g} +/- {:<6.2g}", Show(q, p.mean.at(q)),
                            std::abs(Show(q, p.stddev.at(q)) - Show(q, 0.0)));
      }
      std::cout << line << '\n';
    }
  }

  if (!o.points_out.empty()) {
    const std::vector<OperatingPoint>& points = campaign.PointsOf(log);
    WritePoints(o.points_out, log, points);
    std::cout << fmt::format("\n  wrote {} operating points to {}\n", points.size(),
                             Printable(o.points_out));
  }

  std::cout << "\n  slots this log can feed:\n";
  for (const LogUse& use : LogUses(log)) {
    std::cout << fmt::format("    {:<11} {:<4} {}\n", use.slot, use.feeds ? "yes" : "no",
                             Printable(use.reason));
  }
}

}  // namespace

void RegisterInspectCommand(CLI::App& app) {
  auto o = std::make_shared<InspectOptions>();
  CLI::App* cmd = app.add_subcommand(
      "inspect",
      "Read and check a dyno log: columns, units, ranges, steady-state windows and the "
      "slots it can feed");
  cmd->add_option("LOG", o->log, "Dyno log CSV")->required();
  cmd->add_option("--engine", o->engine, "engine.json (throttle range, defaults, column map)");
  cmd->add_option("--columns", o->columns, "Column map JSON for foreign column names");
  AddRelaxOptions(cmd, &o->relax);
  cmd->add_option("--for", o->use_slot,
                  "Check the log has what this slot's fit needs (columns, rows); exit 2 if not");
  cmd->add_option("--points-out", o->points_out,
                  "Write the operating points (steady windows, or the rows of a table) as CSV")
      ->check(OutputFile());
  AddSteadyOptions(cmd, &o->steady);
  cmd->callback([o]() {
    // The metadata beside --points-out is an output too (the command line checked the points).
    if (!o->points_out.empty()) {
      CheckOutputFile("--points-out", MetaPathOf(o->points_out), {o->log, o->engine, o->columns});
    }
    RunInspect(*o);
  });
}

void RegisterGenerateCommand(CLI::App& app) {
  auto out = std::make_shared<std::string>();
  auto seed = std::make_shared<uint64_t>(20261214);
  auto engine = std::make_shared<std::string>("reference");
  CLI::App* cmd = app.add_subcommand(
      "generate-dataset",
      "Write a synthetic campaign (truth model documented in its README): the reference "
      "engine, or the turbocharged one");
  cmd->add_option("--out", *out, "Output directory")->required()->check(OutputDirectory());
  cmd->add_option("--engine", *engine, "reference (chapter 6) or boosted (turbocharged)")
      ->check(CLI::IsMember({"reference", "boosted"}))
      ->capture_default_str();
  cmd->add_option("--seed", *seed, "Random seed; the same seed reproduces the files byte for byte")
      ->capture_default_str();
  cmd->callback([out, seed, engine]() {
    if (*engine == "boosted") {
      synth::WriteBoostedCampaign(*out, *seed);
    } else {
      synth::WriteReferenceCampaign(*out, *seed);
    }
    std::cout << fmt::format("wrote the {}-engine campaign to {} (seed {})\n", *engine, *out,
                             *seed);
  });
}

}  // namespace mvemcal
