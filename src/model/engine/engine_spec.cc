#include "model/engine/engine_spec.h"

#include "model/common/json_location.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/units/quantities.h"
#include "model/units/units.h"
#include "model/common/read_file.h"

namespace mvemcal {
namespace {

using nlohmann::json;

// One scalar key of engine.json: where it goes, its dimension, whether it is required (or its
// default), and its plausible range (SI) with the unit to show that range in.
struct KeySpec {
  const char* path;  // "bore", "throttle.closed_angle"
  Dimension dimension;
  bool required;
  double default_value;
  double lower;
  double upper;
  const char* display_unit;
  std::function<double&(EngineSpec&)> field;
};

const std::vector<KeySpec>& ScalarKeys() {
  static const std::vector<KeySpec> keys = {
      {"bore", Dimension::kLength, true, 0, 0.030, 0.200, "mm",
       [](EngineSpec& e) -> double& { return e.bore; }},
      {"stroke", Dimension::kLength, true, 0, 0.030, 0.200, "mm",
       [](EngineSpec& e) -> double& { return e.stroke; }},
      {"compression_ratio", Dimension::kDimensionless, true, 0, 4.0, 25.0, "-",
       [](EngineSpec& e) -> double& { return e.compression_ratio; }},
      {"manifold_volume", Dimension::kVolume, true, 0, 1e-4, 0.05, "L",
       [](EngineSpec& e) -> double& { return e.manifold_volume; }},
      {"ambient_pressure", Dimension::kPressure, false, 100e3, 50e3, 350e3, "kPa",
       [](EngineSpec& e) -> double& { return e.ambient_pressure; }},
      {"ambient_temperature", Dimension::kTemperature, false, 300.0, 220.0, 400.0, "K",
       [](EngineSpec& e) -> double& { return e.ambient_temperature; }},
      // manifold_temperature defaults to ambient_temperature (handled below).
      {"manifold_temperature", Dimension::kTemperature, false, 0.0, 220.0, 450.0, "K",
       [](EngineSpec& e) -> double& { return e.manifold_temperature; }},
      {"gas_constant", Dimension::kSpecificGasConstant, false, 287.0, 250.0, 320.0, "J/(kg*K)",
       [](EngineSpec& e) -> double& { return e.gas_constant; }},
      {"gamma", Dimension::kDimensionless, false, 1.4, 1.2, 1.67, "-",
       [](EngineSpec& e) -> double& { return e.gamma; }},
      {"inertia", Dimension::kInertia, false, 0.2, 0.01, 20.0, "kg*m^2",
       [](EngineSpec& e) -> double& { return e.inertia; }},
      {"throttle.bore", Dimension::kLength, true, 0, 0.015, 0.150, "mm",
       [](EngineSpec& e) -> double& { return e.throttle.bore; }},
      {"throttle.pin_diameter", Dimension::kLength, true, 0, 0.0, 0.030, "mm",
       [](EngineSpec& e) -> double& { return e.throttle.pin_diameter; }},
      {"throttle.closed_angle", Dimension::kAngle, true, 0, 0.0,
       20.0 * 3.14159265358979323846 / 180.0, "deg",
       [](EngineSpec& e) -> double& { return e.throttle.closed_angle; }},
      {"throttle.open_angle", Dimension::kAngle, true, 0, 45.0 * 3.14159265358979323846 / 180.0,
       3.14159265358979323846 / 2.0, "deg",
       [](EngineSpec& e) -> double& { return e.throttle.open_angle; }},
      {"fuel.lower_heating_value", Dimension::kSpecificEnergy, false, 43e6, 15e6, 125e6, "MJ/kg",
       [](EngineSpec& e) -> double& { return e.fuel.lower_heating_value; }},
      {"fuel.stoichiometric_afr", Dimension::kDimensionless, false, 14.67, 2.0, 40.0, "-",
       [](EngineSpec& e) -> double& { return e.fuel.stoichiometric_afr; }},
      // Optional as a whole: static_flow 0 (absent) means no injector data.
      {"injector.static_flow", Dimension::kMassFlow, false, 0.0, 1e-4, 0.1, "g/s",
       [](EngineSpec& e) -> double& { return e.injector.static_flow; }},
      {"injector.dead_time", Dimension::kTime, false, 0.0, 0.0, 5e-3, "ms",
       [](EngineSpec& e) -> double& { return e.injector.dead_time; }},
      {"injector.pulses_per_cycle", Dimension::kDimensionless, false, 1.0, 1.0, 4.0, "-",
       [](EngineSpec& e) -> double& { return e.injector.pulses_per_cycle; }},
      // Optional as a whole: 0 (absent) means the data's own spacing.
      {"map_grid.speed_step", Dimension::kAngularSpeed, false, 0.0, 50.0 * 3.14159265358979323846 / 30.0,
       3000.0 * 3.14159265358979323846 / 30.0, "rpm",
       [](EngineSpec& e) -> double& { return e.map_grid.speed_step; }},
      {"map_grid.pressure_step", Dimension::kPressure, false, 0.0, 1e3, 100e3, "kPa",
       [](EngineSpec& e) -> double& { return e.map_grid.pressure_step; }},
  };
  return keys;
}

// Best-effort 1-based line and column of a key in the JSON text ("throttle.bore" finds
// "bore" after "throttle"), so errors can point into the file.
std::pair<int, int> LocateKey(const std::string& text, const std::string& path) {
  size_t from = 0;
  size_t pos = std::string::npos;
  size_t start = 0;
  while (start <= path.size()) {
    const size_t dot = path.find('.', start);
    const std::string part =
        path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    pos = text.find("\"" + part + "\"", from);
    if (pos == std::string::npos) return {0, 0};
    from = pos + 1;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return LineColumnOfByte(text, pos);
}


class Validator {
 public:
  Validator(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    const auto [line, column] = LocateKey(text_, key);
    throw InputError(source_, line, column, message);
  }

  const json* Child(const json& root, const std::string& path) const {
    const json* node = &root;
    size_t start = 0;
    while (true) {
      const size_t dot = path.find('.', start);
      const std::string part =
          path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
      if (!node->is_object()) return nullptr;
      const auto it = node->find(part);
      if (it == node->end()) return nullptr;
      node = &*it;
      if (dot == std::string::npos) return node;
      start = dot + 1;
    }
  }

  double Quantity(const json& value, const KeySpec& key) const {
    const std::string what = fmt::format("key '{}'", key.path);
    if (value.is_number()) return value.get<double>();
    if (value.is_string()) {
      try {
        return ParseQuantity(value.get<std::string>(), key.dimension, what);
      } catch (const InputError& e) {
        Fail(key.path, e.message());
      }
    }
    Fail(key.path, fmt::format("key '{}' must be a number (SI) or a string with a unit, e.g. "
                               "\"{} {}\"; got {}",
                               key.path, 1, key.display_unit, value.dump()));
  }

  std::string Show(double si, const char* display_unit, Dimension dim) const {
    const Unit& unit = ParseUnit(display_unit, dim, "display");
    return fmt::format("{:g} {}", unit.FromSi(si), display_unit);
  }

 private:
  const std::string& text_;
  const std::string& source_;
};

void CheckKnownKeys(const json& object, const std::vector<std::string>& known,
                    const std::string& prefix, const Validator& v) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      v.Fail(prefix + it.key(),
             fmt::format("unknown key '{}{}': expected one of {}", prefix, it.key(), list));
    }
  }
}

// Column map: canonical quantity -> {column, unit}; the unit must be of the quantity's
// dimension. `prefix` is the key path of the map ("columns." in engine.json, "" in a separate
// column-map file).
std::map<std::string, ColumnMapping> ParseColumns(const json& object, const std::string& prefix,
                                                  const Validator& v) {
  std::map<std::string, ColumnMapping> columns;
  if (!object.is_object()) v.Fail(prefix, "a column map must be a JSON object");
  for (auto it = object.begin(); it != object.end(); ++it) {
    const std::string path = prefix + it.key();
    const QuantityInfo* q = FindQuantity(it.key());
    if (q == nullptr) {
      std::string list;
      for (const QuantityInfo& known : CanonicalQuantities()) {
        list += (list.empty() ? "" : ", ") + std::string(known.name);
      }
      v.Fail(path, fmt::format("unknown quantity '{}' in the column map: expected one of {}",
                               it.key(), list));
    }
    const json& entry = it.value();
    if (!entry.is_object() || !entry.contains("column") || !entry["column"].is_string() ||
        !entry.contains("unit") || !entry["unit"].is_string()) {
      v.Fail(path, fmt::format("column map entry '{}' must be {{\"column\": \"NAME\", \"unit\": "
                               "\"UNIT\"}}",
                               it.key()));
    }
    for (auto field = entry.begin(); field != entry.end(); ++field) {
      if (field.key() != "column" && field.key() != "unit") {
        v.Fail(path, fmt::format("unknown key '{}' in column map entry '{}': expected column, "
                                 "unit",
                                 field.key(), it.key()));
      }
    }
    const std::string unit = entry["unit"].get<std::string>();
    try {
      ParseUnit(unit, q->dimension, fmt::format("column map entry '{}'", it.key()));
    } catch (const InputError& err) {
      v.Fail(path, err.message());
    }
    columns[it.key()] = {entry["column"].get<std::string>(), unit};
  }
  return columns;
}

}  // namespace

namespace {

// The byte where the n-th occurrence (from 1) of the key `key` (decoded: "fil\u00e9" is
// "filé") followed by a colon begins, or where the nesting first exceeds `depth` (key
// empty): outside strings, by a scan of the text.
size_t ByteOf(const std::string& text, const std::string& key, int occurrence, int depth) {
  int level = 0, seen = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {
      const size_t start = i;
      const std::string decoded = DecodeJsonString(text, &i);  // i: past the closing quote
      if (!key.empty() && decoded == key) {
        size_t j = i;
        while (j < text.size() && std::isspace(static_cast<unsigned char>(text[j]))) ++j;
        if (j < text.size() && text[j] == ':' && ++seen == occurrence) return start;
      }
      --i;  // the loop's ++i
    } else if (c == '{' || c == '[') {
      if (key.empty() && ++level > depth) return i;
    } else if (c == '}' || c == ']') {
      --level;
    }
  }
  return 0;
}

// The byte where the first number outside strings begins whose value overflows a double
// (nlohmann reports 1e400 without a position), npos when there is none.
size_t ByteOfOverflowingNumber(const std::string& text) {
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      size_t end = i;
      while (end < text.size() && std::strchr("+-.eE0123456789", text[end]) != nullptr) ++end;
      if (!std::isfinite(std::strtod(text.substr(i, end - i).c_str(), nullptr))) return i;
      i = end - 1;
    }
  }
  return std::string::npos;
}

}  // namespace

json ParseJsonText(const std::string& text, const std::string& source) {
  // Strict: a key twice in one object is an error (nlohmann would keep the last silently),
  // and so is nesting deeper than kMaxJsonDepth, checked as the parser reads (no deep value
  // is ever built, and none is destroyed recursively).
  std::vector<std::set<std::string>> keys;  // of the open objects
  std::map<std::string, int> occurrences;   // of each key, in document order
  auto fail = [&](size_t byte, const std::string& what) {
    const auto [line, column] = LineColumnOfByte(text, byte);
    throw InputError(source, line, column, what);
  };
  const json::parser_callback_t strict = [&](int depth, json::parse_event_t event, json& parsed) {
    if (depth > kMaxJsonDepth) {
      fail(ByteOf(text, "", 0, kMaxJsonDepth),
           fmt::format("JSON nested deeper than {} levels (the limit)", kMaxJsonDepth));
    }
    if (event == json::parse_event_t::object_start) {
      keys.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      if (!keys.empty()) keys.pop_back();
    } else if (event == json::parse_event_t::key && !keys.empty()) {
      const std::string key = parsed.get<std::string>();
      const int n = ++occurrences[key];
      if (!keys.back().insert(key).second) {
        fail(ByteOf(text, key, n, 0),
             fmt::format("duplicate key \"{}\" in one object (which one is meant?)", key));
      }
    }
    return true;
  };
  try {
    return json::parse(text, strict);
  } catch (const json::parse_error& e) {
    const auto [line, column] = LineColumnOfByte(text, e.byte == 0 ? 0 : e.byte - 1);
    std::string what = e.what();
    const size_t colon = what.rfind(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw InputError(source, line, column, "invalid JSON: " + what);
  } catch (const json::exception& e) {  // a number out of range (1e400), ...
    std::string what = e.what();
    const size_t bracket = what.find("] ");
    if (bracket != std::string::npos) what = what.substr(bracket + 2);
    const size_t byte = ByteOfOverflowingNumber(text);
    const auto [line, column] =
        byte == std::string::npos ? std::pair<int, int>{0, 0} : LineColumnOfByte(text, byte);
    throw InputError(source, line, column, "invalid JSON: " + what);
  }
}

std::map<std::string, ColumnMapping> ParseColumnMap(const std::string& text,
                                                    const std::string& source) {
  const json root = ParseJsonText(text, source);
  Validator v(text, source);
  return ParseColumns(root, "", v);
}

std::map<std::string, ColumnMapping> LoadColumnMap(const std::string& path) {
  return ParseColumnMap(ReadInputFile(path, "column map", kMaxJsonFileBytes), path);
}

double EngineSpec::DisplacedVolume() const {
  return cylinders * 3.14159265358979323846 / 4.0 * bore * bore * stroke;
}

Constants EngineSpec::FormConstants() const {
  Constants c;
  c.cylinders = cylinders;
  c.bore = bore;
  c.stroke = stroke;
  c.compression_ratio = compression_ratio;
  c.gas_constant = gas_constant;
  c.gamma = gamma;
  c.throttle_bore = throttle.bore;
  c.pin_diameter = throttle.pin_diameter;
  c.closed_angle = throttle.closed_angle;
  c.open_angle = throttle.open_angle;
  c.lower_heating_value = fuel.lower_heating_value;
  c.stoichiometric_afr = fuel.stoichiometric_afr;
  return c;
}

namespace {

// The keys of engine.json and of its sections, each known; every section an object.
void CheckEngineKeys(const json& root, const Validator& v) {
  CheckKnownKeys(
      root,
      {"name", "provenance", "cylinders", "bore", "stroke", "compression_ratio", "manifold_volume",
       "manifold_temperature", "ambient_pressure", "ambient_temperature", "gas_constant", "gamma",
       "inertia", "throttle", "fuel", "injector", "map_grid", "columns"},
      "", v);
  for (const char* section : {"throttle", "fuel", "injector", "map_grid", "columns"}) {
    const auto it = root.find(section);
    if (it != root.end() && !it->is_object()) {
      v.Fail(section, fmt::format("key '{}' must be an object", section));
    }
  }
  if (root.contains("throttle")) {
    CheckKnownKeys(root["throttle"], {"bore", "pin_diameter", "closed_angle", "open_angle"},
                   "throttle.", v);
  }
  if (root.contains("fuel")) {
    CheckKnownKeys(root["fuel"], {"lower_heating_value", "stoichiometric_afr"}, "fuel.", v);
  }
  if (root.contains("map_grid")) {
    CheckKnownKeys(root["map_grid"], {"speed_step", "pressure_step"}, "map_grid.", v);
  }
  if (root.contains("injector")) {
    CheckKnownKeys(root["injector"], {"static_flow", "dead_time", "pulses_per_cycle"}, "injector.",
                   v);
    if (!root["injector"].contains("static_flow")) {
      v.Fail("injector",
             "key 'injector' needs 'static_flow' (one injector's flow held open, "
             "e.g. \"3 g/s\")");
    }
  }
}

// cylinders: a positive integer.
int ParseCylinders(const json& root, const Validator& v) {
  if (!root.contains("cylinders")) {
    v.Fail("cylinders", "missing required key 'cylinders' (number of cylinders, e.g. 4)");
  }
  const json& n = root["cylinders"];
  if (!n.is_number_integer() || n.get<long long>() < 1 || n.get<long long>() > 16) {
    v.Fail("cylinders", fmt::format("key 'cylinders' = {} is implausible: expected an integer "
                                    "from 1 to 16",
                                    n.dump()));
  }
  return n.get<int>();
}

// The scalar keys (ScalarKeys) into `e`, each in its range or defaulted; the throttle's
// nominal travel without throttle geometry.
void ParseScalarKeys(const json& root, const Validator& v, EngineSpec* e_out) {
  EngineSpec& e = *e_out;
  for (const KeySpec& key : ScalarKeys()) {
    const json* value = v.Child(root, key.path);
    double& field = key.field(e);
    const bool throttle_key = std::string(key.path).rfind("throttle.", 0) == 0;
    if (throttle_key && !e.throttle.geometry_given) {
      // No geometry: the nominal travel, 0 to 90 deg (the bore stays 0: unknown).
      field = std::string(key.path) == "throttle.open_angle" ? 3.14159265358979323846 / 2.0 : 0.0;
      continue;
    }
    if (value == nullptr) {
      if (key.required) {
        v.Fail(key.path,
               fmt::format("missing required key '{}' (a {}, e.g. \"{}\")", key.path,
                           DimensionName(key.dimension),
                           v.Show(0.5 * (key.lower + key.upper), key.display_unit, key.dimension)));
      }
      field = key.default_value;
      // No injector (map_grid) section is no injector data (the data's spacing), not a
      // defaulted key.
      const std::string path = key.path;
      const std::string section = path.substr(0, path.find('.'));
      const bool optional_section = section == "injector" || section == "map_grid";
      if (!optional_section || root.contains(section)) e.defaulted.push_back(key.path);
      continue;
    }
    field = v.Quantity(*value, key);
    if (!std::isfinite(field)) v.Fail(key.path, fmt::format("key '{}' is not finite", key.path));
    if (field < 0.0 || (field == 0.0 && key.lower > 0.0)) {
      v.Fail(key.path, fmt::format("key '{}' = {} must be positive", key.path,
                                   v.Show(field, key.display_unit, key.dimension)));
    }
    if (field < key.lower || field > key.upper) {
      v.Fail(key.path, fmt::format("key '{}' = {} is implausible: expected a {} between {} and {}",
                                   key.path, v.Show(field, key.display_unit, key.dimension),
                                   DimensionName(key.dimension),
                                   v.Show(key.lower, key.display_unit, key.dimension),
                                   v.Show(key.upper, key.display_unit, key.dimension)));
    }
  }
  if (std::find(e.defaulted.begin(), e.defaulted.end(), "manifold_temperature") !=
      e.defaulted.end()) {
    e.manifold_temperature = e.ambient_temperature;
  }
}

// Relations between keys: the throttle's pin inside its bore, its closed angle below its open
// one, a plausible displacement.
void CheckRelations(const EngineSpec& e, const Validator& v) {
  if (e.throttle.geometry_given && e.throttle.pin_diameter >= e.throttle.bore) {
    v.Fail("throttle.pin_diameter",
           fmt::format("key 'throttle.pin_diameter' = {:g} mm must be "
                       "smaller than throttle.bore = {:g} mm",
                       e.throttle.pin_diameter * 1e3, e.throttle.bore * 1e3));
  }
  if (e.throttle.closed_angle >= e.throttle.open_angle) {
    v.Fail("throttle.closed_angle",
           fmt::format("key 'throttle.closed_angle' = {:g} deg must be below throttle.open_angle "
                       "= {:g} deg",
                       e.throttle.closed_angle * 180.0 / 3.14159265358979323846,
                       e.throttle.open_angle * 180.0 / 3.14159265358979323846));
  }
  const double displaced = e.DisplacedVolume();
  if (displaced < 50e-6 || displaced > 10e-3) {
    v.Fail("bore", fmt::format("bore, stroke and cylinders give a displacement of {:.3g} L, "
                               "outside 0.05-10 L",
                               displaced * 1e3));
  }
}

}  // namespace

EngineSpec ParseEngineSpec(const std::string& text, const std::string& source) {
  const json root = ParseJsonText(text, source);
  Validator v(text, source);
  if (!root.is_object()) {
    throw InputError(source, 1, 1, "engine.json must be a JSON object of keys and values");
  }
  CheckEngineKeys(root, v);

  EngineSpec e;
  e.throttle.geometry_given = root.contains("throttle");
  for (const char* key : {"name", "provenance"}) {
    if (!root.contains(key)) continue;
    if (!root[key].is_string()) v.Fail(key, fmt::format("key '{}' must be a string", key));
    (std::string(key) == "name" ? e.name : e.provenance) = root[key].get<std::string>();
  }
  e.cylinders = ParseCylinders(root, v);
  ParseScalarKeys(root, v, &e);
  CheckRelations(e, v);

  if (root.contains("columns")) e.columns = ParseColumns(root["columns"], "columns.", v);
  return e;
}

EngineSpec LoadEngineSpec(const std::string& path) {
  return ParseEngineSpec(ReadInputFile(path, "engine file", kMaxJsonFileBytes), path);
}

json EngineSpecToJson(const EngineSpec& e) {
  json j;
  if (!e.name.empty()) j["name"] = e.name;
  if (!e.provenance.empty()) j["provenance"] = e.provenance;
  j["cylinders"] = e.cylinders;
  EngineSpec copy = e;
  for (const KeySpec& key : ScalarKeys()) {
    const double value = key.field(copy);
    const std::string path = key.path;
    if (path.rfind("injector.", 0) == 0 && !e.injector.given()) continue;
    if (path.rfind("throttle.", 0) == 0 && !e.throttle.geometry_given) continue;
    if (path.rfind("map_grid.", 0) == 0 && value == 0.0) continue;
    const size_t dot = path.find('.');
    if (dot == std::string::npos) {
      j[path] = value;
    } else {
      j[path.substr(0, dot)][path.substr(dot + 1)] = value;
    }
  }
  for (const auto& [quantity, mapping] : e.columns) {
    j["columns"][quantity] = {{"column", mapping.column}, {"unit", mapping.unit}};
  }
  return j;
}

void SaveEngineSpec(const EngineSpec& engine, const std::string& path) {
  WriteFileAtomically(path, EngineSpecToJson(engine).dump(2) + "\n");
}

}  // namespace mvemcal
