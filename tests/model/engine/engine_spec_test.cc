// engine.json: the DESIGN.md example loads as written, values land in SI, every kind of bad
// value is an error naming the key (and its line), and save/load round-trips.

#include "model/engine/engine_spec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "model/common/error.h"
#include "common/test_util.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Near;
using mvemcal::testing::ReadFile;

const std::string kExample =
    std::string(MVEMCAL_TEST_DATA_DIR) + "/model/engine/data/design_example.json";

TEST(EngineSpec, DesignExampleLoadsAsWritten) {
  const EngineSpec e = LoadEngineSpec(kExample);
  EXPECT_EQ(e.name, "reference-engine");
  EXPECT_EQ(e.cylinders, 4);
  EXPECT_TRUE(Near(e.bore, 0.085, 1e-15));
  EXPECT_TRUE(Near(e.stroke, 0.100, 1e-15));
  EXPECT_TRUE(Near(e.compression_ratio, 9.8, 1e-15));
  EXPECT_TRUE(Near(e.manifold_volume, 0.004, 1e-15));
  EXPECT_TRUE(Near(e.ambient_pressure, 1e5, 1e-15));
  EXPECT_TRUE(Near(e.inertia, 0.2, 1e-15));
  EXPECT_TRUE(Near(e.throttle.bore, 0.064, 1e-15));
  EXPECT_TRUE(Near(e.throttle.pin_diameter, 0.008, 1e-15));
  EXPECT_TRUE(Near(e.throttle.closed_angle, 7.0 * 3.14159265358979323846 / 180.0, 1e-15));
  EXPECT_TRUE(Near(e.throttle.open_angle, 3.14159265358979323846 / 2.0, 1e-15));
  EXPECT_TRUE(Near(e.fuel.lower_heating_value, 43e6, 1e-15));
  ASSERT_EQ(e.columns.count("engine_speed"), 1u);
  EXPECT_EQ(e.columns.at("engine_speed").column, "N");
  EXPECT_EQ(e.columns.at("engine_speed").unit, "rev/s");
  EXPECT_TRUE(e.defaulted.empty());
  // 4 * pi/4 * 0.085^2 * 0.1 = 2.2698 L.
  EXPECT_TRUE(Near(e.DisplacedVolume(), 2.2698006922186264e-3, 1e-12));
  EXPECT_TRUE(Near(e.FormConstants().DisplacementPerCylinder(), 5.674501730546566e-4, 1e-12));
}

const char* kMinimal = R"({
  "cylinders": 4,
  "bore": 0.085,
  "stroke": "100 mm",
  "compression_ratio": 9.8,
  "manifold_volume": "4 L",
  "throttle": { "bore": "64 mm", "pin_diameter": "8 mm",
                "closed_angle": "7 deg", "open_angle": "90 deg" }
})";

TEST(EngineSpec, OptionalKeysTakeDocumentedDefaults) {
  const EngineSpec e = ParseEngineSpec(kMinimal, "minimal.json");
  EXPECT_DOUBLE_EQ(e.gamma, 1.4);
  EXPECT_DOUBLE_EQ(e.gas_constant, 287.0);
  EXPECT_DOUBLE_EQ(e.ambient_pressure, 100e3);
  EXPECT_DOUBLE_EQ(e.manifold_temperature, e.ambient_temperature);
  EXPECT_DOUBLE_EQ(e.fuel.stoichiometric_afr, 14.67);
  EXPECT_NE(std::find(e.defaulted.begin(), e.defaulted.end(), "gamma"), e.defaulted.end());
}

// Replaces the first occurrence of `from` in the minimal file.
std::string Edit(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const size_t pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

void ExpectError(const std::string& text, const std::string& needle, int line = -1) {
  try {
    ParseEngineSpec(text, "engine.json");
    ADD_FAILURE() << "expected an error containing '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), "engine.json");
    if (line >= 0) {
      EXPECT_EQ(e.line(), line) << e.what();
    }
  }
}

// The optional map_grid section: steps with units, round-tripped; absent, the data's
// spacing (0, not a defaulted key); unknown keys and implausible steps name the key.
TEST(EngineSpec, MapGridSpacingIsOptionalAndChecked) {
  EXPECT_EQ(ParseEngineSpec(kMinimal, "minimal.json").map_grid.speed_step, 0.0);
  const std::string with = Edit("\"manifold_volume\": \"4 L\",",
                                "\"manifold_volume\": \"4 L\", \"map_grid\": {\"speed_step\": "
                                "\"500 rpm\", \"pressure_step\": \"10 kPa\"},");
  const EngineSpec e = ParseEngineSpec(with, "engine.json");
  EXPECT_NEAR(e.map_grid.speed_step, 500.0 * 3.14159265358979323846 / 30.0, 1e-9);
  EXPECT_DOUBLE_EQ(e.map_grid.pressure_step, 10e3);
  const EngineSpec back = ParseEngineSpec(EngineSpecToJson(e).dump(), "again.json");
  EXPECT_DOUBLE_EQ(back.map_grid.pressure_step, 10e3);
  EXPECT_EQ(std::find(e.defaulted.begin(), e.defaulted.end(), "map_grid.speed_step"),
            e.defaulted.end());
  ExpectError(Edit("\"manifold_volume\": \"4 L\",",
                   "\"manifold_volume\": \"4 L\", \"map_grid\": {\"speed_steps\": 10},"),
              "map_grid.speed_steps");
  ExpectError(Edit("\"manifold_volume\": \"4 L\",",
                   "\"manifold_volume\": \"4 L\", \"map_grid\": {\"pressure_step\": \"0.1 kPa\"},"),
              "map_grid.pressure_step");
}

TEST(EngineSpec, MissingRequiredKeyNamesIt) {
  ExpectError(Edit("\"stroke\": \"100 mm\",", ""), "missing required key 'stroke'");
  ExpectError(Edit("\"cylinders\": 4,", ""), "missing required key 'cylinders'");
  ExpectError(Edit("\"pin_diameter\": \"8 mm\",", ""),
              "missing required key 'throttle.pin_diameter'");
}

TEST(EngineSpec, NegativeAndImplausibleValuesNameTheKeyAndLine) {
  ExpectError(Edit("\"bore\": 0.085", "\"bore\": -0.085"), "key 'bore'", 3);
  ExpectError(Edit("\"bore\": 0.085", "\"bore\": -0.085"), "must be positive");
  ExpectError(Edit("\"bore\": 0.085", "\"bore\": \"850 mm\""), "implausible");
  ExpectError(Edit("\"compression_ratio\": 9.8", "\"compression_ratio\": 40"),
              "key 'compression_ratio'", 5);
  ExpectError(Edit("\"cylinders\": 4", "\"cylinders\": 4.5"), "key 'cylinders'", 2);
  ExpectError(Edit("\"open_angle\": \"90 deg\"", "\"open_angle\": \"120 deg\""),
              "key 'throttle.open_angle'", 8);
  ExpectError(Edit("\"pin_diameter\": \"8 mm\"", "\"pin_diameter\": \"70 mm\""),
              "throttle.pin_diameter");
}

TEST(EngineSpec, StrictJsonDuplicateKeysDeepNestingAndHugeNumbers) {
  // A key twice in one object names the second's line; the same key in two objects is fine.
  ExpectError(Edit("\"bore\": 0.085,", "\"bore\": 0.085,\n  \"bore\": 0.09,"),
              "duplicate key \"bore\"", 4);
  // Keys compare decoded, and the place is the decoded twin's: "b\u006fre" is "bore", and a
  // "bore" inside a string value is no key.
  try {
    ParseJsonText("{\"note\": \"\\\"bore\\\": 1\",\n \"bore\": 1,\n  \"b\\u006fre\": 2}", "esc.json");
    ADD_FAILURE() << "duplicate escaped key accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3) << e.what();
    EXPECT_EQ(e.column(), 3) << e.what();
    EXPECT_NE(std::string(e.what()).find("duplicate key \"bore\""), std::string::npos) << e.what();
  }
  // Nesting beyond the limit, 10^5 deep: an error, not a stack overflow.
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  try {
    ParseJsonText("{\"a\": " + deep + "}", "deep.json");
    ADD_FAILURE() << "deep JSON accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("deeper than 64 levels"), std::string::npos) << e.what();
    EXPECT_EQ(e.line(), 1);
  }
  EXPECT_NO_THROW(ParseJsonText("{\"a\": {\"x\": 1}, \"b\": {\"x\": 2}}", "two.json"));
  // Out of range: at the number's line (5) and column (24), which the JSON library leaves out;
  // a 1e400 inside a string is not a number.
  ExpectError(Edit("\"compression_ratio\": 9.8", "\"compression_ratio\": 1e400"),
              "engine.json:5:24: invalid JSON", 5);
  ExpectError(Edit("\"stroke\": \"100 mm\"", "\"stroke\": \"1e400 mm\", \"extra\": -2e999"),
              "engine.json:4:34: invalid JSON", 4);
}

TEST(EngineSpec, UnitErrorsNameTheKey) {
  ExpectError(Edit("\"stroke\": \"100 mm\"", "\"stroke\": \"100 kPa\""), "key 'stroke'", 4);
  ExpectError(Edit("\"stroke\": \"100 mm\"", "\"stroke\": \"100 kPa\""), "pressure");
  ExpectError(Edit("\"stroke\": \"100 mm\"", "\"stroke\": \"100 furlong\""),
              "unknown unit 'furlong'");
  ExpectError(Edit("\"stroke\": \"100 mm\"", "\"stroke\": true"), "key 'stroke' must be a number");
}

TEST(EngineSpec, UnknownKeysAreErrors) {
  ExpectError(Edit("\"cylinders\": 4", "\"cylindres\": 4"), "unknown key 'cylindres'", 2);
  ExpectError(Edit("\"bore\": \"64 mm\"", "\"diameter\": \"64 mm\""),
              "unknown key 'throttle.diameter'");
}

TEST(EngineSpec, ColumnMapIsValidated) {
  const std::string with_columns =
      Edit("\"cylinders\": 4,",
           "\"cylinders\": 4, \"columns\": {\"manifold_pressure\": {\"column\": "
           "\"p_im\", \"unit\": \"K\"}},");
  ExpectError(with_columns, "column map entry 'manifold_pressure'");
  ExpectError(with_columns, "temperature");
  ExpectError(Edit("\"cylinders\": 4,",
                   "\"cylinders\": 4, \"columns\": {\"speed\": {\"column\": "
                   "\"N\", \"unit\": \"rpm\"}},"),
              "unknown quantity 'speed'");
}

TEST(EngineSpec, SyntaxErrorsPointToLineAndColumn) {
  try {
    ParseEngineSpec("{\n  \"cylinders\": 4,\n  \"bore\": ,\n}", "broken.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "broken.json");
    EXPECT_EQ(e.line(), 3) << e.what();
    EXPECT_GT(e.column(), 0);
    EXPECT_NE(std::string(e.what()).find("invalid JSON"), std::string::npos);
  }
  ExpectError("[1, 2]", "must be a JSON object");
}

TEST(EngineSpec, SaveAndLoadRoundTrip) {
  const EngineSpec a = LoadEngineSpec(kExample);
  const std::string path = ::testing::TempDir() + "/roundtrip_engine.json";
  SaveEngineSpec(a, path);
  const EngineSpec b = LoadEngineSpec(path);
  EXPECT_EQ(EngineSpecToJson(a), EngineSpecToJson(b));
  EXPECT_EQ(b.columns.at("engine_speed").unit, "rev/s");
  EXPECT_FALSE(mvemcal::testing::TemporaryLeftBeside(path));
  std::remove(path.c_str());
}

TEST(EngineSpec, MissingFileIsAnInputError) {
  EXPECT_THROW(LoadEngineSpec("/nonexistent/engine.json"), InputError);
}

}  // namespace
}  // namespace mvemcal
