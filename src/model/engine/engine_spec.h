#pragma once
// engine.json (DESIGN.md section 4): geometry and constants of one engine. A bare number is
// SI; a string with a unit ("85 mm", "7 deg", "1 bar", "43 MJ/kg") is accepted everywhere.
// Loading validates every key: unknown, missing, non-positive or implausible values are
// InputErrors naming the key (and its line and column in the file).

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/forms/constants.h"

namespace mvemcal {

// Which CSV column holds a canonical quantity, and in which unit (a column map entry).
struct ColumnMapping {
  std::string column;
  std::string unit;
};

// engine.json's optional "throttle" section. Without it (a position sensor, geometry
// unknown) the throttle's travel is nominal: a position of 0-100 % is an equivalent angle of
// 0-90 deg, g is fitted over it, and the physical forms (which need the bore) are refused.
struct ThrottleSpec {
  double bore = 0.0;          // m
  double pin_diameter = 0.0;  // m
  double closed_angle = 0.0;  // rad
  double open_angle = 0.0;    // rad
  bool geometry_given = true;
};

struct FuelSpec {
  double lower_heating_value = 43e6;  // J/kg
  double stoichiometric_afr = 14.67;  // -
};

// The injectors ("injector" in engine.json, optional): a log's injection_time becomes fuel
// flow, m_f = cylinders * pulses_per_cycle * max(t_inj - dead_time, 0) * static_flow * n / 2
// (n in rev/s: one cycle per two revolutions).
struct InjectorSpec {
  double static_flow = 0.0;       // kg/s of one injector held open; 0: no injector data
  double dead_time = 0.0;         // s of each pulse that passes no fuel
  double pulses_per_cycle = 1.0;  // injections per cylinder and cycle
  bool given() const { return static_flow > 0.0; }
};

// engine.json's optional "map_grid": node spacings for every map fitted over (speed, Pm)
// (ve.map, eta_i.map, spark.map, the lookup-table model's); 0: the data's own levels (speed)
// and about 12.5 kPa (pressure). The nodes always span the data's envelope.
struct MapSpacing {
  double speed_step = 0.0;     // rad/s
  double pressure_step = 0.0;  // Pa
};

struct EngineSpec {
  std::string name;
  std::string provenance;
  int cylinders = 0;
  double bore = 0.0;                  // m
  double stroke = 0.0;                // m
  double compression_ratio = 0.0;     // -
  double manifold_volume = 0.0;       // m^3
  double manifold_temperature = 0.0;  // K
  double ambient_pressure = 0.0;      // Pa, throttle upstream
  double ambient_temperature = 0.0;   // K, throttle upstream
  double gas_constant = 287.0;        // J/(kg*K)
  double gamma = 1.4;                 // -
  double inertia = 0.0;               // kg*m^2
  ThrottleSpec throttle;
  FuelSpec fuel;
  InjectorSpec injector;
  MapSpacing map_grid;
  std::map<std::string, ColumnMapping> columns;  // canonical quantity -> column
  // Keys that were absent and took their documented default ("gamma", "fuel.lower_heating_value").
  std::vector<std::string> defaulted;

  // Total swept volume N_cyl * pi/4 * B^2 * S [m^3].
  double DisplacedVolume() const;
  // The constants the sub-model forms read.
  Constants FormConstants() const;
};

// Parses and validates engine.json text; `source` names the file in error messages.
EngineSpec ParseEngineSpec(const std::string& text, const std::string& source);
EngineSpec LoadEngineSpec(const std::string& path);

// A column map on its own (the "columns" object of engine.json as a separate file):
// {"engine_speed": {"column": "N", "unit": "rev/s"}, ...}; validated the same way.
std::map<std::string, ColumnMapping> ParseColumnMap(const std::string& text,
                                                    const std::string& source);
std::map<std::string, ColumnMapping> LoadColumnMap(const std::string& path);

// JSON text to a value, strictly: a syntax error, a key twice in one object, nesting deeper
// than kMaxJsonDepth or a number out of range is an InputError with line and column (where
// there is one).
inline constexpr int kMaxJsonDepth = 64;
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);

// SI numbers throughout (a bare number is SI), so ParseEngineSpec(ToJson(e)) == e.
nlohmann::json EngineSpecToJson(const EngineSpec& engine);
// Writes atomically (temporary file, then rename): never a half-written file.
void SaveEngineSpec(const EngineSpec& engine, const std::string& path);

}  // namespace mvemcal
