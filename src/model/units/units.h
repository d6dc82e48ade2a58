#pragma once
// One parser for every unit the project accepts (DESIGN.md section 4): CSV headers, column
// maps and engine.json all go through ParseUnit / ParseQuantity. Values are converted to SI
// on the way in; an unknown unit, or a unit of another dimension than the one expected, is
// an InputError that names the unit and what was expected.

#include <string>
#include <string_view>
#include <vector>

namespace mvemcal {

enum class Dimension {
  kDimensionless,  // "-", "1", "%": lambda, pressure ratios, throttle position
  kPressure,
  kTemperature,
  kAngularSpeed,
  kAngle,
  kMassFlow,
  kTorque,
  kPower,
  kTime,
  kLength,
  kArea,
  kVolume,
  kMass,
  kSpecificEnergy,       // heating values
  kInertia,              // kg*m^2
  kSpecificGasConstant,  // J/(kg*K)
};

// "pressure", "temperature", ...: the word used in error messages.
const char* DimensionName(Dimension dimension);
// The SI unit values of this dimension are stored in ("Pa", "K", "rad/s", ...).
const char* SiSymbol(Dimension dimension);

// An affine map to SI: si = value * scale + offset (the offset is non-zero only for
// temperatures in degC and degF).
struct Unit {
  std::string symbol;
  Dimension dimension = Dimension::kDimensionless;
  double scale = 1.0;
  double offset = 0.0;

  double ToSi(double value) const { return value * scale + offset; }
  double FromSi(double si) const { return (si - offset) / scale; }
};

// The unit spelled `symbol` (surrounding blanks ignored), or nullptr when there is none.
const Unit* FindUnit(std::string_view symbol);

// The unit spelled `symbol`, which must be of `expected` dimension. `what` names the
// quantity in the error message ("manifold_pressure", "engine.json key 'bore'").
// Throws InputError (no location: the caller adds file, line and column).
const Unit& ParseUnit(std::string_view symbol, Dimension expected, std::string_view what);

// "85 mm", "1 bar", "-7.5e-1 deg": a number, optional blanks, a unit of the expected
// dimension. Returns the value in SI. A bare number is taken as SI already.
double ParseQuantity(std::string_view text, Dimension expected, std::string_view what);

// Every unit known for a dimension, for help texts and tests.
std::vector<const Unit*> UnitsOf(Dimension dimension);

}  // namespace mvemcal
