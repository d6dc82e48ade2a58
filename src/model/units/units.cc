#include "model/units/units.h"

#include <fmt/format.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string>

#include "model/common/error.h"

namespace mvemcal {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Spellings are case-sensitive where case carries meaning (mbar, MPa, MJ/kg).
const std::vector<Unit>& Table() {
  static const std::vector<Unit> table = {
      {"-", Dimension::kDimensionless, 1.0, 0.0},
      {"1", Dimension::kDimensionless, 1.0, 0.0},
      {"%", Dimension::kDimensionless, 0.01, 0.0},

      {"Pa", Dimension::kPressure, 1.0, 0.0},
      {"hPa", Dimension::kPressure, 1e2, 0.0},
      {"kPa", Dimension::kPressure, 1e3, 0.0},
      {"MPa", Dimension::kPressure, 1e6, 0.0},
      {"mbar", Dimension::kPressure, 1e2, 0.0},
      {"bar", Dimension::kPressure, 1e5, 0.0},
      {"psi", Dimension::kPressure, 6894.757293168361, 0.0},
      {"atm", Dimension::kPressure, 101325.0, 0.0},

      {"K", Dimension::kTemperature, 1.0, 0.0},
      {"degC", Dimension::kTemperature, 1.0, 273.15},
      {"\xC2\xB0"
       "C",
       Dimension::kTemperature, 1.0, 273.15},
      {"degF", Dimension::kTemperature, 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0},
      {"\xC2\xB0"
       "F",
       Dimension::kTemperature, 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0},

      {"rad/s", Dimension::kAngularSpeed, 1.0, 0.0},
      {"rpm", Dimension::kAngularSpeed, 2.0 * kPi / 60.0, 0.0},
      {"1/min", Dimension::kAngularSpeed, 2.0 * kPi / 60.0, 0.0},
      {"krpm", Dimension::kAngularSpeed, 2.0 * kPi / 60.0 * 1e3, 0.0},
      {"rev/s", Dimension::kAngularSpeed, 2.0 * kPi, 0.0},
      {"rps", Dimension::kAngularSpeed, 2.0 * kPi, 0.0},

      {"rad", Dimension::kAngle, 1.0, 0.0},
      {"deg", Dimension::kAngle, kPi / 180.0, 0.0},
      {"\xC2\xB0", Dimension::kAngle, kPi / 180.0, 0.0},

      {"kg/s", Dimension::kMassFlow, 1.0, 0.0},
      {"g/s", Dimension::kMassFlow, 1e-3, 0.0},
      {"mg/s", Dimension::kMassFlow, 1e-6, 0.0},
      {"kg/h", Dimension::kMassFlow, 1.0 / 3600.0, 0.0},
      {"kg/min", Dimension::kMassFlow, 1.0 / 60.0, 0.0},
      {"g/min", Dimension::kMassFlow, 1e-3 / 60.0, 0.0},
      {"g/h", Dimension::kMassFlow, 1e-3 / 3600.0, 0.0},

      {"N*m", Dimension::kTorque, 1.0, 0.0},
      {"Nm", Dimension::kTorque, 1.0, 0.0},
      {"N.m", Dimension::kTorque, 1.0, 0.0},
      {"N m", Dimension::kTorque, 1.0, 0.0},
      {"kN*m", Dimension::kTorque, 1e3, 0.0},

      {"W", Dimension::kPower, 1.0, 0.0},
      {"kW", Dimension::kPower, 1e3, 0.0},
      {"MW", Dimension::kPower, 1e6, 0.0},

      {"s", Dimension::kTime, 1.0, 0.0},
      {"ms", Dimension::kTime, 1e-3, 0.0},
      {"us", Dimension::kTime, 1e-6, 0.0},
      {"min", Dimension::kTime, 60.0, 0.0},
      {"h", Dimension::kTime, 3600.0, 0.0},

      {"m", Dimension::kLength, 1.0, 0.0},
      {"cm", Dimension::kLength, 1e-2, 0.0},
      {"mm", Dimension::kLength, 1e-3, 0.0},
      {"in", Dimension::kLength, 0.0254, 0.0},

      {"m^2", Dimension::kArea, 1.0, 0.0},
      {"cm^2", Dimension::kArea, 1e-4, 0.0},
      {"mm^2", Dimension::kArea, 1e-6, 0.0},

      {"m^3", Dimension::kVolume, 1.0, 0.0},
      {"L", Dimension::kVolume, 1e-3, 0.0},
      {"l", Dimension::kVolume, 1e-3, 0.0},
      {"dm^3", Dimension::kVolume, 1e-3, 0.0},
      {"cm^3", Dimension::kVolume, 1e-6, 0.0},
      {"cc", Dimension::kVolume, 1e-6, 0.0},
      {"mL", Dimension::kVolume, 1e-6, 0.0},

      {"kg", Dimension::kMass, 1.0, 0.0},
      {"g", Dimension::kMass, 1e-3, 0.0},

      {"J/kg", Dimension::kSpecificEnergy, 1.0, 0.0},
      {"kJ/kg", Dimension::kSpecificEnergy, 1e3, 0.0},
      {"MJ/kg", Dimension::kSpecificEnergy, 1e6, 0.0},

      {"kg*m^2", Dimension::kInertia, 1.0, 0.0},
      {"kg*m2", Dimension::kInertia, 1.0, 0.0},
      {"kg.m^2", Dimension::kInertia, 1.0, 0.0},

      {"J/(kg*K)", Dimension::kSpecificGasConstant, 1.0, 0.0},
      {"J/kg/K", Dimension::kSpecificGasConstant, 1.0, 0.0},
      {"kJ/(kg*K)", Dimension::kSpecificGasConstant, 1e3, 0.0},
  };
  return table;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::string KnownList(Dimension dimension) {
  std::string out;
  for (const Unit* unit : UnitsOf(dimension)) {
    if (!out.empty()) out += ' ';
    out += unit->symbol;
  }
  return out;
}

}  // namespace

const char* DimensionName(Dimension dimension) {
  switch (dimension) {
    case Dimension::kDimensionless:
      return "dimensionless quantity";
    case Dimension::kPressure:
      return "pressure";
    case Dimension::kTemperature:
      return "temperature";
    case Dimension::kAngularSpeed:
      return "rotational speed";
    case Dimension::kAngle:
      return "angle";
    case Dimension::kMassFlow:
      return "mass flow";
    case Dimension::kTorque:
      return "torque";
    case Dimension::kPower:
      return "power";
    case Dimension::kTime:
      return "time";
    case Dimension::kLength:
      return "length";
    case Dimension::kArea:
      return "area";
    case Dimension::kVolume:
      return "volume";
    case Dimension::kMass:
      return "mass";
    case Dimension::kSpecificEnergy:
      return "specific energy";
    case Dimension::kInertia:
      return "moment of inertia";
    case Dimension::kSpecificGasConstant:
      return "specific gas constant";
  }
  return "?";
}

const char* SiSymbol(Dimension dimension) {
  switch (dimension) {
    case Dimension::kDimensionless:
      return "-";
    case Dimension::kPressure:
      return "Pa";
    case Dimension::kTemperature:
      return "K";
    case Dimension::kAngularSpeed:
      return "rad/s";
    case Dimension::kAngle:
      return "rad";
    case Dimension::kMassFlow:
      return "kg/s";
    case Dimension::kTorque:
      return "N*m";
    case Dimension::kPower:
      return "W";
    case Dimension::kTime:
      return "s";
    case Dimension::kLength:
      return "m";
    case Dimension::kArea:
      return "m^2";
    case Dimension::kVolume:
      return "m^3";
    case Dimension::kMass:
      return "kg";
    case Dimension::kSpecificEnergy:
      return "J/kg";
    case Dimension::kInertia:
      return "kg*m^2";
    case Dimension::kSpecificGasConstant:
      return "J/(kg*K)";
  }
  return "?";
}

const Unit* FindUnit(std::string_view symbol) {
  symbol = Trim(symbol);
  for (const Unit& unit : Table()) {
    if (unit.symbol == symbol) return &unit;
  }
  return nullptr;
}

std::vector<const Unit*> UnitsOf(Dimension dimension) {
  std::vector<const Unit*> out;
  for (const Unit& unit : Table()) {
    if (unit.dimension == dimension) out.push_back(&unit);
  }
  return out;
}

const Unit& ParseUnit(std::string_view symbol, Dimension expected, std::string_view what) {
  const Unit* unit = FindUnit(symbol);
  if (unit == nullptr) {
    throw InputError(fmt::format("unknown unit '{}' for {}: expected a {} unit, one of: {}",
                                 Trim(symbol), what, DimensionName(expected), KnownList(expected)));
  }
  if (unit->dimension != expected) {
    throw InputError(fmt::format("unit '{}' for {} is a {} unit: expected a {} unit, one of: {}",
                                 unit->symbol, what, DimensionName(unit->dimension),
                                 DimensionName(expected), KnownList(expected)));
  }
  return *unit;
}

double ParseQuantity(std::string_view text, Dimension expected, std::string_view what) {
  const std::string trimmed(Trim(text));
  if (trimmed.empty()) {
    throw InputError(fmt::format("empty value for {}: expected a number with a {} unit", what,
                                 DimensionName(expected)));
  }
  const char* begin = trimmed.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (end == begin) {
    throw InputError(
        fmt::format("'{}' for {} does not start with a number: expected e.g. "
                    "'1.5 {}'",
                    trimmed, what, KnownList(expected).substr(0, KnownList(expected).find(' '))));
  }
  if (!std::isfinite(value)) {
    throw InputError(fmt::format("'{}' for {} is not a finite number", trimmed, what));
  }
  const std::string_view rest = Trim(std::string_view(end));
  if (rest.empty()) return value;  // a bare number is SI
  return ParseUnit(rest, expected, what).ToSi(value);
}

}  // namespace mvemcal
