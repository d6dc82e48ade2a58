#include "export/dcm.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <map>
#include <sstream>

#include "model/common/error.h"
#include "model/common/text_escape.h"
#include "model/forms/form.h"
#include "model/forms/maps.h"
#include "sim/mvem.h"

namespace mvemcal {
namespace {

// Pressure ratios of the throttle-flow curves.
constexpr std::array<double, 5> kCurvePressureRatios = {0.30, 0.50, 0.70, 0.90, 0.95};

bool IdentifierChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

// A DCM identifier from a slot and parameter name: [A-Za-z0-9_], others as '_' (the names
// mvemcal's forms give are of that alphabet already; a parameter set is the user's file, and
// a slot read by name may carry others).
std::string Identifier(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    if (!IdentifierChar(c)) c = '_';
  }
  return out;
}

// What WriteDcm takes for a name: letters, digits, underscores and dots between them (the
// alphabet of DcmEntry::name), not starting with a digit: one token that no line of the file
// can be broken at.
void CheckName(const std::string& name) {
  const bool ok = !name.empty() && !(name.front() >= '0' && name.front() <= '9') &&
                  name.front() != '.' && name.back() != '.' &&
                  std::all_of(name.begin(), name.end(),
                              [](char c) { return IdentifierChar(c) || c == '.'; });
  if (!ok) {
    throw InputError(fmt::format("'{}' is not a DCM name (letters, digits, '_' and '.')",
                                 OneLine(name)));
  }
}

// Every number of an entry finite: DCM has no inf or nan (ReadDcm refuses them).
void CheckFinite(const DcmEntry& e) {
  auto check = [&e](const std::vector<double>& v, const char* what) {
    const auto bad = std::find_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); });
    if (bad == v.end()) return;
    throw InputError(fmt::format(
        "{} ({}): {} {} of {} is {}: the parameter set gives no finite value there, and a DCM "
        "holds finite numbers only",
        e.name, OneLine(e.description), what, bad - v.begin() + 1, v.size(), *bad));
  };
  check(e.values, "value");
  check(e.x, "x node");
  check(e.y, "y node");
}

// Nodes from `first` to `last` by `step`, both ends included.
std::vector<double> Nodes(double first, double last, double step) {
  std::vector<double> out;
  const int n = static_cast<int>(std::floor((last - first) / step + 1e-9));
  for (int i = 0; i <= n; ++i) out.push_back(first + i * step);
  if (last - out.back() > 1e-9 * std::abs(last)) out.push_back(last);
  return out;
}

MapGrid GridOf(const ParameterSet& set, DcmGrid grid) {
  if (grid == DcmGrid::kData) {
    for (const char* slot : {"ve", "spark", "thermal"}) {
      if (set.has(slot) && !set.at(slot).grid.empty()) return set.at(slot).grid;
    }
    return {DefaultMapSpeedNodes(), DefaultMapPressureNodes()};
  }
  const std::vector<double> speed = DefaultMapSpeedNodes();
  const std::vector<double> pressure = DefaultMapPressureNodes();
  const MapSpacing& s = set.engine.map_grid;
  return {
      s.speed_step > 0.0 ? Nodes(speed.front(), speed.back(), s.speed_step) : speed,
      s.pressure_step > 0.0 ? Nodes(pressure.front(), pressure.back(), s.pressure_step) : pressure};
}

// Throttle angles [rad] from closed to open: the ends and every 5 deg between.
std::vector<double> ThrottleAngles(const EngineSpec& e) {
  std::vector<double> out = {e.throttle.closed_angle};
  for (double deg = 5.0 * std::floor(e.throttle.closed_angle / kDegToRad / 5.0) + 5.0;
       deg * kDegToRad < e.throttle.open_angle - 1e-9; deg += 5.0) {
    if (deg * kDegToRad > e.throttle.closed_angle + 1e-9) out.push_back(deg * kDegToRad);
  }
  out.push_back(e.throttle.open_angle);
  return out;
}

// An axis in the units a calibration tool shows, to 12 significant digits (3000 rpm, not the
// 3000.0000000000005 that 314.159... rad/s gives).
std::vector<double> Scaled(const std::vector<double>& v, double factor) {
  std::vector<double> out;
  for (double x : v) out.push_back(std::stod(fmt::format("{:.12g}", x * factor)));
  return out;
}

// 17 significant digits: what a double needs to read back exactly.
std::string Number(double v) { return fmt::format("{:.17g}", v); }

// Values, six to a line, after `keyword`.
void WriteValues(const std::string& keyword, const std::vector<double>& values, std::string* out) {
  for (size_t i = 0; i < values.size(); i += 6) {
    *out += "   " + keyword;
    for (size_t j = i; j < std::min(values.size(), i + 6); ++j) *out += "   " + Number(values[j]);
    *out += '\n';
  }
}

// A DCM text on its line: control characters as \xNN, a double quote as a single one.
std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : OneLine(text)) out += c == '"' ? '\'' : c;
  return out + "\"";
}

// Every scalar parameter of `set`, after the computed entries of `out`; map cells
// ("cell_...") and table slots are the maps. Two parameters whose names map to one identifier
// (k.1 and k_1) are refused.
void AppendScalarParameters(const ParameterSet& set, std::vector<DcmEntry>* out) {
  std::map<std::string, std::string> named;  // identifier -> the slot's parameter
  for (const DcmEntry& entry : *out) named.emplace(entry.name, "computed " + entry.name);
  for (const auto& [slot, p] : set.slots) {
    if (p.form_id == kTableFormId) continue;
    const nlohmann::json* fitted = p.fit.contains("parameters") && p.fit["parameters"].is_array()
                                       ? &p.fit["parameters"]
                                       : nullptr;
    for (size_t i = 0; i < p.names.size() && i < p.values.size(); ++i) {
      if (p.names[i].rfind("cell_", 0) == 0) continue;
      DcmEntry v;
      v.name = Identifier("MVEM_" + slot + "_" + p.names[i]);
      const std::string what = slot + " parameter " + p.names[i];
      if (const auto [it, fresh] = named.emplace(v.name, what); !fresh) {
        throw InputError(fmt::format("the {} and the {} are both {} in a DCM: rename one",
                                     OneLine(it->second), OneLine(what), v.name));
      }
      v.description = fmt::format("{} of {} ({})", p.names[i], slot, p.form_id);
      if (fitted != nullptr && i < fitted->size() && (*fitted)[i].value("name", "") == p.names[i]) {
        v.unit_value = (*fitted)[i].value("unit", "");
      }
      v.values = {p.values[i]};
      out->push_back(std::move(v));
    }
  }
}

}  // namespace

std::vector<DcmEntry> DcmOfParameterSet(const ParameterSet& set, DcmGrid grid) {
  // The model the simulator runs, without a fuel film: its maps at lambda 1 exactly.
  ParameterSet steady = set;
  steady.slots.erase("fuel_film");
  const Mvem model = Mvem::FromParameterSet(steady);
  const EngineSpec& e = set.engine;
  std::vector<DcmEntry> out;

  const MapGrid g = GridOf(set, grid);
  MvemInputs u;
  u.ambient_pressure = e.ambient_pressure;
  u.ambient_temperature = e.ambient_temperature;
  u.lambda = 1.0;
  u.throttle_override = e.throttle.open_angle;  // no controller; the maps do not read it
  auto map = [&](std::string name, std::string description, std::string unit) {
    DcmEntry m;
    m.kind = DcmEntry::Kind::kMap;
    m.name = std::move(name);
    m.description = std::move(description);
    m.unit_x = "rpm";
    m.unit_y = "kPa";
    m.unit_value = std::move(unit);
    m.x = Scaled(g.speed, kRadPerSecToRpm);
    m.y = Scaled(g.pressure, 1e-3);
    return m;
  };
  DcmEntry eta_v = map("MVEM_eta_v", "volumetric efficiency (" + set.at("ve").form_id + ")", "-");
  DcmEntry eta_i = map("MVEM_eta_i",
                       "indicated efficiency at lambda 1 (" + set.at("thermal").form_id + ")", "-");
  DcmEntry spark = map("MVEM_spark_advance", "spark advance, the engine's spark map", "deg");
  for (double pm : g.pressure) {
    for (double w : g.speed) {
      const double x[kStates] = {pm, w, 0.0, 0.0, e.manifold_temperature, 0.0};
      double dx[kStates];
      MvemSignals<double> s;
      model.CalcTimeDerivatives(x, u, dx, &s);
      eta_v.values.push_back(s.eta_v);
      eta_i.values.push_back(s.eta_i);
      spark.values.push_back(s.spark_advance / kDegToRad);
    }
  }
  out.push_back(std::move(eta_v));
  out.push_back(std::move(eta_i));
  if (!model.spark().empty()) out.push_back(std::move(spark));

  const std::vector<double> angles = ThrottleAngles(e);
  for (double pr : kCurvePressureRatios) {
    DcmEntry c;
    c.kind = DcmEntry::Kind::kCurve;
    c.name = fmt::format("MVEM_throttle_flow_PR{:03.0f}", pr * 100.0);
    c.description =
        fmt::format("throttle air flow at Pm/P0 = {:.2f}, {:g} kPa and {:g} K upstream ({})", pr,
                    u.inlet_pressure() * 1e-3, u.inlet_temperature(), model.throttle().id);
    c.unit_x = "deg";
    c.unit_value = "g/s";
    c.x = Scaled(angles, 1.0 / kDegToRad);
    for (double a : angles)
      c.values.push_back(1e3 * model.ThrottleFlow(a, pr * u.inlet_pressure(), u));
    out.push_back(std::move(c));
  }
  const ThrottleSubmodel& t = model.throttle();
  if (t.kind == ThrottleSubmodel::Kind::kProduct && !t.g.empty()) {
    DcmEntry c;
    c.kind = DcmEntry::Kind::kCurve;
    c.name = "MVEM_throttle_g";
    c.description = "throttle angle function g(phi) (" + t.g.id() + "), flow = M_thr g f";
    c.unit_x = "deg";
    c.unit_value = "-";
    c.x = Scaled(angles, 1.0 / kDegToRad);
    for (double a : angles) {
      double signals[kSimSignals] = {};
      signals[static_cast<int>(SimSignal::kThrottleAngle)] = a;
      c.values.push_back(t.g(model.constants(), signals));
    }
    out.push_back(std::move(c));
  }

  AppendScalarParameters(set, &out);
  return out;
}

std::string WriteDcm(const std::vector<DcmEntry>& entries, const std::vector<std::string>& header) {
  std::string out;
  // A comment stays one line: nothing in it can start a block.
  for (const std::string& h : header) out += "* " + OneLine(h) + "\n";
  out += "\nKONSERVIERUNG_FORMAT 2.0\n";
  for (const DcmEntry& e : entries) {
    CheckName(e.name);
    CheckFinite(e);
    out += '\n';
    switch (e.kind) {
      case DcmEntry::Kind::kValue:
        out += "FESTWERT " + e.name + "\n";
        break;
      case DcmEntry::Kind::kCurve:
        out += fmt::format("KENNLINIE {} {}\n", e.name, e.x.size());
        break;
      case DcmEntry::Kind::kMap:
        out += fmt::format("KENNFELD {} {} {}\n", e.name, e.x.size(), e.y.size());
        break;
    }
    out += "   LANGNAME " + Quoted(e.description) + "\n";
    if (e.kind != DcmEntry::Kind::kValue) out += "   EINHEIT_X " + Quoted(e.unit_x) + "\n";
    if (e.kind == DcmEntry::Kind::kMap) out += "   EINHEIT_Y " + Quoted(e.unit_y) + "\n";
    out += "   EINHEIT_W " + Quoted(e.unit_value) + "\n";
    if (e.kind == DcmEntry::Kind::kValue) {
      out += "   WERT " + Number(e.values.front()) + "\n";
    } else {
      WriteValues("ST/X", e.x, &out);
      if (e.kind == DcmEntry::Kind::kCurve) {
        WriteValues("WERT", e.values, &out);
      } else {
        for (size_t iy = 0; iy < e.y.size(); ++iy) {
          out += "   ST/Y   " + Number(e.y[iy]) + "\n";
          WriteValues("WERT",
                      std::vector<double>(e.values.begin() + iy * e.x.size(),
                                          e.values.begin() + (iy + 1) * e.x.size()),
                      &out);
        }
      }
    }
    out += "END\n";
  }
  return out;
}

namespace {

// One line of a DCM file as tokens with their columns (a quoted string is one token), and
// the numbers, counts and texts among them: an InputError naming line and column where a
// token is not one.
struct DcmLine {
  const std::string& source;
  int line_no = 0;
  const std::string& line;
  std::vector<std::pair<std::string, size_t>> tokens;

  DcmLine(const std::string& source_, int line_no_, const std::string& line_)
      : source(source_), line_no(line_no_), line(line_) {
    for (size_t i = 0; i < line.size();) {
      if (line[i] == ' ' || line[i] == '\t') {
        ++i;
        continue;
      }
      const size_t start = i;
      if (tokens.empty() && (line[i] == '*' || line[i] == '!' || line[i] == '.')) {
        tokens.emplace_back(line.substr(i), start);  // a comment: read as it is, quotes too
        return;
      }
      if (line[i] == '"') {
        const size_t end = line.find('"', i + 1);
        if (end == std::string::npos) Fail(i, "a text without its closing '\"'");
        tokens.emplace_back(line.substr(i + 1, end - i - 1), start);
        i = end + 1;
        continue;
      }
      while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
      tokens.emplace_back(line.substr(start, i - start), start);
    }
  }

  [[noreturn]] void Fail(size_t column, const std::string& what) const {
    throw InputError(source, line_no, static_cast<int>(column) + 1, what);
  }
  bool BlankOrComment() const {
    return tokens.empty() || tokens[0].first[0] == '*' || tokens[0].first[0] == '!' ||
           tokens[0].first[0] == '.';
  }
  const std::string& key() const { return tokens[0].first; }
  double Number(size_t k) const {
    if (k >= tokens.size()) Fail(line.size(), "expected a number");
    double v = 0.0;
    const std::string& t = tokens[k].first;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v)) {
      Fail(tokens[k].second, fmt::format("'{}' is not a finite number", Printable(t)));
    }
    return v;
  }
  size_t Count(size_t k) const {
    const double v = Number(k);
    if (!(v >= 1.0 && v <= 1e6) || v != std::floor(v)) {
      Fail(tokens[k].second, "expected a count of nodes from 1 to 10^6");
    }
    return static_cast<size_t>(v);
  }
  std::string Text(size_t k) const {
    if (k >= tokens.size()) Fail(line.size(), "expected a text in double quotes");
    return tokens[k].first;
  }
};

// A block's first line: FESTWERT, KENNLINIE or KENNFELD with its name and node counts.
DcmEntry BlockHeader(const DcmLine& l, size_t* nx, size_t* ny) {
  const std::string& key = l.key();
  DcmEntry e;
  if (key == "FESTWERT") {
    e.kind = DcmEntry::Kind::kValue;
  } else if (key == "KENNLINIE") {
    e.kind = DcmEntry::Kind::kCurve;
    *nx = l.Count(2);
  } else if (key == "KENNFELD") {
    e.kind = DcmEntry::Kind::kMap;
    *nx = l.Count(2);
    *ny = l.Count(3);
  } else {
    l.Fail(l.tokens[0].second,
           fmt::format("'{}': expected FESTWERT, KENNLINIE or KENNFELD", Printable(key)));
  }
  e.name = l.Text(1);
  return e;
}

// A line inside the block of `e` (nx by ny nodes as its header said); true at its END, which
// checks that the block holds what its header promised.
bool BlockLine(const DcmLine& l, size_t nx, size_t ny, DcmEntry* e_out) {
  DcmEntry& e = *e_out;
  const std::string& key = l.key();
  if (key == "END") {
    const size_t expected = e.kind == DcmEntry::Kind::kValue   ? 1
                            : e.kind == DcmEntry::Kind::kCurve ? nx
                                                               : nx * ny;
    if (e.values.size() != expected || (e.kind != DcmEntry::Kind::kValue && e.x.size() != nx) ||
        (e.kind == DcmEntry::Kind::kMap && e.y.size() != ny)) {
      l.Fail(l.tokens[0].second,
             fmt::format("{} ends with {} values, {} x and {} y nodes: its header promised {}",
                         e.name, e.values.size(), e.x.size(), e.y.size(), expected));
    }
    return true;
  }
  if (key == "LANGNAME") {
    e.description = l.Text(1);
  } else if (key == "EINHEIT_X") {
    e.unit_x = l.Text(1);
  } else if (key == "EINHEIT_Y") {
    e.unit_y = l.Text(1);
  } else if (key == "EINHEIT_W") {
    e.unit_value = l.Text(1);
  } else if (key == "FUNKTION" || key == "DISPLAYNAME") {
    // kept by calibration tools; nothing of the model
  } else if (key == "ST/X" && e.kind != DcmEntry::Kind::kValue) {
    for (size_t k = 1; k < l.tokens.size(); ++k) e.x.push_back(l.Number(k));
  } else if (key == "ST/Y" && e.kind == DcmEntry::Kind::kMap) {
    if (e.values.size() != e.y.size() * nx) {
      l.Fail(l.tokens[0].second, fmt::format("ST/Y before the previous row's {} values", nx));
    }
    e.y.push_back(l.Number(1));
  } else if (key == "WERT") {
    for (size_t k = 1; k < l.tokens.size(); ++k) e.values.push_back(l.Number(k));
  } else {
    l.Fail(l.tokens[0].second,
           fmt::format("'{}' is not a keyword of {} (or END is missing)", Printable(key), e.name));
  }
  return false;
}

}  // namespace

std::vector<DcmEntry> ReadDcm(const std::string& text, const std::string& source) {
  std::vector<DcmEntry> out;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool format_seen = false;
  DcmEntry* open = nullptr;  // the block being read
  size_t nx = 0, ny = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const DcmLine l(source, line_no, line);
    if (l.BlankOrComment()) continue;
    if (open != nullptr) {
      if (BlockLine(l, nx, ny, open)) open = nullptr;
      continue;
    }
    if (l.key() == "KONSERVIERUNG_FORMAT") {
      if (l.tokens.size() < 2 || l.tokens[1].first != "2.0") {
        l.Fail(l.tokens.size() < 2 ? line.size() : l.tokens[1].second, "expected format 2.0");
      }
      format_seen = true;
      continue;
    }
    if (!format_seen) l.Fail(l.tokens[0].second, "expected KONSERVIERUNG_FORMAT 2.0 first");
    out.push_back(BlockHeader(l, &nx, &ny));
    open = &out.back();
  }
  if (open != nullptr) {
    throw InputError(source, line_no, 0, fmt::format("{} has no END", open->name));
  }
  if (!format_seen) throw InputError(source, 0, 0, "not a DCM file: no KONSERVIERUNG_FORMAT 2.0");
  return out;
}

}  // namespace mvemcal
