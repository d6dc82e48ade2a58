// Unit conversion of every supported unit against values from their definitions (NIST SP 811
// conversion factors), round trips, and the errors for unknown units and wrong dimensions.

#include "model/units/units.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "model/common/error.h"
#include "common/test_util.h"
#include "model/units/quantities.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Near;

constexpr double kPi = 3.14159265358979323846;

struct Case {
  const char* text;
  Dimension dimension;
  double si;  // from the unit's definition, not from the code
};

// psi: 1 lbf/in^2 = 0.45359237 kg * 9.80665 m/s^2 / (0.0254 m)^2 = 6894.757293168 Pa.
// degF: K = (F - 32) * 5/9 + 273.15.
const Case kCases[] = {
    {"0.5 -", Dimension::kDimensionless, 0.5},
    {"0.5 1", Dimension::kDimensionless, 0.5},
    {"50 %", Dimension::kDimensionless, 0.5},
    {"101325 Pa", Dimension::kPressure, 101325.0},
    {"1013.25 hPa", Dimension::kPressure, 101325.0},
    {"100 kPa", Dimension::kPressure, 1e5},
    {"0.1 MPa", Dimension::kPressure, 1e5},
    {"1013.25 mbar", Dimension::kPressure, 101325.0},
    {"1 bar", Dimension::kPressure, 1e5},
    {"14.5 psi", Dimension::kPressure, 14.5 * 0.45359237 * 9.80665 / (0.0254 * 0.0254)},
    {"1 atm", Dimension::kPressure, 101325.0},
    {"300 K", Dimension::kTemperature, 300.0},
    {"25 degC", Dimension::kTemperature, 298.15},
    {"25 \xC2\xB0"
     "C",
     Dimension::kTemperature, 298.15},
    {"212 degF", Dimension::kTemperature, 373.15},
    {"32 \xC2\xB0"
     "F",
     Dimension::kTemperature, 273.15},
    {"100 rad/s", Dimension::kAngularSpeed, 100.0},
    {"3000 rpm", Dimension::kAngularSpeed, 3000.0 * 2.0 * kPi / 60.0},
    {"3000 1/min", Dimension::kAngularSpeed, 100.0 * kPi},
    {"3 krpm", Dimension::kAngularSpeed, 100.0 * kPi},
    {"50 rev/s", Dimension::kAngularSpeed, 100.0 * kPi},
    {"50 rps", Dimension::kAngularSpeed, 100.0 * kPi},
    {"1 rad", Dimension::kAngle, 1.0},
    {"90 deg", Dimension::kAngle, kPi / 2.0},
    {"90 \xC2\xB0", Dimension::kAngle, kPi / 2.0},
    {"0.05 kg/s", Dimension::kMassFlow, 0.05},
    {"50 g/s", Dimension::kMassFlow, 0.05},
    {"50000 mg/s", Dimension::kMassFlow, 0.05},
    {"180 kg/h", Dimension::kMassFlow, 0.05},
    {"3 kg/min", Dimension::kMassFlow, 0.05},
    {"3000 g/min", Dimension::kMassFlow, 0.05},
    {"180000 g/h", Dimension::kMassFlow, 0.05},
    {"120 N*m", Dimension::kTorque, 120.0},
    {"120 Nm", Dimension::kTorque, 120.0},
    {"120 N.m", Dimension::kTorque, 120.0},
    {"120 N m", Dimension::kTorque, 120.0},
    {"0.12 kN*m", Dimension::kTorque, 120.0},
    {"1500 W", Dimension::kPower, 1500.0},
    {"1.5 kW", Dimension::kPower, 1500.0},
    {"0.0015 MW", Dimension::kPower, 1500.0},
    {"2 s", Dimension::kTime, 2.0},
    {"2000 ms", Dimension::kTime, 2.0},
    {"2e6 us", Dimension::kTime, 2.0},
    {"1 min", Dimension::kTime, 60.0},
    {"1 h", Dimension::kTime, 3600.0},
    {"0.085 m", Dimension::kLength, 0.085},
    {"8.5 cm", Dimension::kLength, 0.085},
    {"85 mm", Dimension::kLength, 0.085},
    {"2 in", Dimension::kLength, 0.0508},
    {"1 m^2", Dimension::kArea, 1.0},
    {"1 cm^2", Dimension::kArea, 1e-4},
    {"1 mm^2", Dimension::kArea, 1e-6},
    {"0.004 m^3", Dimension::kVolume, 0.004},
    {"4 L", Dimension::kVolume, 0.004},
    {"4 l", Dimension::kVolume, 0.004},
    {"4 dm^3", Dimension::kVolume, 0.004},
    {"4000 cm^3", Dimension::kVolume, 0.004},
    {"4000 cc", Dimension::kVolume, 0.004},
    {"4000 mL", Dimension::kVolume, 0.004},
    {"2 kg", Dimension::kMass, 2.0},
    {"2000 g", Dimension::kMass, 2.0},
    {"43e6 J/kg", Dimension::kSpecificEnergy, 43e6},
    {"43000 kJ/kg", Dimension::kSpecificEnergy, 43e6},
    {"43 MJ/kg", Dimension::kSpecificEnergy, 43e6},
    {"0.2 kg*m^2", Dimension::kInertia, 0.2},
    {"0.2 kg*m2", Dimension::kInertia, 0.2},
    {"0.2 kg.m^2", Dimension::kInertia, 0.2},
    {"287 J/(kg*K)", Dimension::kSpecificGasConstant, 287.0},
    {"287 J/kg/K", Dimension::kSpecificGasConstant, 287.0},
    {"0.287 kJ/(kg*K)", Dimension::kSpecificGasConstant, 287.0},
};

TEST(Units, EverySupportedUnitConvertsToSi) {
  for (const Case& c : kCases) {
    EXPECT_TRUE(Near(ParseQuantity(c.text, c.dimension, "test"), c.si, 1e-12, 1e-12)) << c.text;
  }
}

TEST(Units, EveryUnitInTheTableIsCoveredByACase) {
  // A unit added to the table without a conversion test fails here.
  for (int d = 0; d <= static_cast<int>(Dimension::kSpecificGasConstant); ++d) {
    for (const Unit* unit : UnitsOf(static_cast<Dimension>(d))) {
      bool covered = false;
      for (const Case& c : kCases) {
        const std::string text = c.text;
        covered |= text.substr(text.find(' ') + 1) == unit->symbol;
      }
      EXPECT_TRUE(covered) << "no conversion test for unit '" << unit->symbol << "'";
    }
  }
}

TEST(Units, RoundTripThroughSi) {
  for (int d = 0; d <= static_cast<int>(Dimension::kSpecificGasConstant); ++d) {
    for (const Unit* unit : UnitsOf(static_cast<Dimension>(d))) {
      for (double v : {-40.0, 0.0, 1.0, 123.456, 1e5}) {
        EXPECT_TRUE(Near(unit->FromSi(unit->ToSi(v)), v, 1e-12, 1e-12)) << unit->symbol;
      }
    }
  }
}

TEST(Units, BareNumberIsSi) {
  EXPECT_DOUBLE_EQ(ParseQuantity("0.085", Dimension::kLength, "bore"), 0.085);
  EXPECT_DOUBLE_EQ(ParseQuantity("  1e5  ", Dimension::kPressure, "p"), 1e5);
}

TEST(Units, UnknownUnitIsAnErrorNamingIt) {
  try {
    ParseUnit("furlong", Dimension::kLength, "bore");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("unknown unit 'furlong'"), std::string::npos) << m;
    EXPECT_NE(m.find("bore"), std::string::npos) << m;
    EXPECT_NE(m.find("length"), std::string::npos) << m;
    EXPECT_NE(m.find("mm"), std::string::npos) << m;  // lists what is accepted
  }
}

TEST(Units, WrongDimensionIsAnErrorNamingBoth) {
  try {
    ParseQuantity("100 kPa", Dimension::kTemperature, "manifold_temperature");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'kPa'"), std::string::npos) << m;
    EXPECT_NE(m.find("pressure"), std::string::npos) << m;
    EXPECT_NE(m.find("temperature"), std::string::npos) << m;
    EXPECT_NE(m.find("manifold_temperature"), std::string::npos) << m;
  }
}

TEST(Units, MalformedQuantities) {
  EXPECT_THROW(ParseQuantity("", Dimension::kLength, "x"), InputError);
  EXPECT_THROW(ParseQuantity("mm", Dimension::kLength, "x"), InputError);
  EXPECT_THROW(ParseQuantity("inf mm", Dimension::kLength, "x"), InputError);
  EXPECT_THROW(ParseQuantity("nan", Dimension::kLength, "x"), InputError);
  EXPECT_THROW(ParseQuantity("85 mm mm", Dimension::kLength, "x"), InputError);
}

TEST(Units, UnitsAreCaseSensitiveWhereCaseMatters) {
  EXPECT_EQ(FindUnit("Mbar"), nullptr);  // not a megabar
  ASSERT_NE(FindUnit("mbar"), nullptr);
  EXPECT_DOUBLE_EQ(FindUnit("mbar")->scale, 100.0);
}

TEST(Quantities, CanonicalColumnsHaveTheirDimensions) {
  ASSERT_NE(FindQuantity("manifold_pressure"), nullptr);
  EXPECT_EQ(FindQuantity("manifold_pressure")->dimension, Dimension::kPressure);
  EXPECT_EQ(FindQuantity("engine_speed")->dimension, Dimension::kAngularSpeed);
  EXPECT_EQ(FindQuantity("throttle_position")->dimension, Dimension::kDimensionless);
  EXPECT_EQ(FindQuantity("brake_torque")->dimension, Dimension::kTorque);
  EXPECT_EQ(FindQuantity("no_such_column"), nullptr);
}

}  // namespace
}  // namespace mvemcal
