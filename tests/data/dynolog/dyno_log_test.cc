// Reading dyno logs: every malformed file of the corpus is rejected with its line, column and
// message; format variants (BOM, CRLF, quotes, comments, extra columns) load to the same
// values; units convert; a column-mapped foreign log equals its canonical twin.

#include "data/dynolog/dyno_log.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "common/test_util.h"
#include "data/dynolog/dataset.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/malformed_cases.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"
#include "model/units/quantities.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Near;

const std::string kData = std::string(MVEMCAL_TEST_DATA_DIR) + "/data/dynolog/data";
const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

EngineSpec Engine() {
  return LoadEngineSpec(std::string(MVEMCAL_TEST_DATA_DIR) +
                        "/model/engine/data/design_example.json");
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(DynoLog, MalformedCorpusIsRejectedWithPlaceAndReason) {
  const EngineSpec engine = Engine();
  ReadOptions options;
  options.engine = &engine;
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kData + "/malformed")) {
    (void)entry;
    ++files;
  }
  std::set<std::string> named;
  for (const auto& c : mvemcal::testing::kMalformedCases) named.insert(c.file);
  EXPECT_EQ(files, named.size()) << "every corpus file needs its expected error";
  for (const auto& c : mvemcal::testing::kMalformedCases) {
    SCOPED_TRACE(c.file);
    const std::string path = kData + "/malformed/" + c.file;
    try {
      ReadDynoLog(path, options);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_EQ(e.column(), c.column) << e.what();
      EXPECT_NE(e.message().find(c.message), std::string::npos) << e.what();
    }
  }
}

TEST(DynoLog, ValidLogLoadsInSi) {
  const DynoLog log = ReadDynoLog(kData + "/valid.csv", {});
  ASSERT_EQ(log.rows(), 4u);
  EXPECT_TRUE(log.is_time_series());
  EXPECT_EQ(log.metadata.at(0), "bench 3, 2026-12-01");
  EXPECT_TRUE(Near(log.at("engine_speed")[0], 2000.0 * 2.0 * 3.14159265358979323846 / 60.0, 1e-14));
  EXPECT_TRUE(Near(log.at("manifold_pressure")[1], 45100.0, 1e-14));
  EXPECT_TRUE(Near(log.at("throttle_angle")[0], 20.0 * 3.14159265358979323846 / 180.0, 1e-14));
  EXPECT_TRUE(Near(log.at("air_mass_flow")[2], 0.0204, 1e-14));
  EXPECT_EQ(log.lines, (std::vector<int>{3, 4, 5, 6}));
  EXPECT_FALSE(log.has("ambient_pressure"));  // no engine: no defaults
}

TEST(DynoLog, FormatVariantsLoadToTheSameValues) {
  const std::string plain = mvemcal::testing::ReadFile(kData + "/valid.csv");
  const DynoLog reference = ReadDynoLog(kData + "/valid.csv", {});
  // UTF-8 BOM, CRLF line ends, blank line after the comments, quoted numbers and header
  // names, an extra column with a quoted comma, trailing blanks.
  std::string variant =
      "\xEF\xBB\xBF# bench 3, 2026-12-01\r\n\r\n"
      "\"time[s]\",engine_speed[rpm],manifold_pressure[kPa] ,throttle_angle[deg],"
      "air_mass_flow[g/s],operator_note\r\n";
  variant += "0.0,\"2000\",45.0,20.0,20.5,\"warm, stable\"\r\n";
  variant += "0.1,2001, 45.1 ,20.0,20.6,\"say \"\"hi\"\"\"\r\n";
  variant += "0.2,1999,44.9,20.0,+20.4,\r\n";
  variant += "0.3,2000,45.0,20.0,20.5,x";  // no newline at the end
  const DynoLog log = ReadDynoLog(Write("variant.csv", variant), {});
  ASSERT_EQ(log.rows(), reference.rows());
  for (const auto& [q, v] : reference.values) EXPECT_EQ(log.at(q), v) << q;
  EXPECT_EQ(log.ignored_columns, (std::vector<std::string>{"operator_note"}));
}

TEST(DynoLog, TrailingSeparatorsAreNotExtraFields) {
  // A spreadsheet's trailing comma on every row adds empty fields: read as the header says.
  // A non-empty extra field is refused (the malformed corpus' long_row.csv).
  const DynoLog reference = ReadDynoLog(kData + "/valid.csv", {});
  std::string text = mvemcal::testing::ReadFile(kData + "/valid.csv");
  std::string trailing;
  std::istringstream lines(text);
  bool header = true;
  for (std::string line; std::getline(lines, line);) {
    const bool data = !line.empty() && line[0] != '#' && !header;
    if (!line.empty() && line[0] != '#') header = false;
    trailing += line + (data ? ",," : "") + "\n";
  }
  const DynoLog log = ReadDynoLog(Write("trailing.csv", trailing), {});
  ASSERT_EQ(log.rows(), reference.rows());
  for (const auto& [q, v] : reference.values) EXPECT_EQ(log.at(q), v) << q;
}

// Every quantity of the table (model/units/quantities.h) reads in its SI unit, and a value
// outside the limits its row declares is refused at its line, with the row's words. Those
// the reader derives through engine.json (throttle_position, injection_time) are tested
// below with an engine.
TEST(DynoLog, EveryQuantityOfTheTableReadsAndHoldsItsLimits) {
  int checked = 0;
  for (const QuantityInfo& q : CanonicalQuantities()) {
    const std::string name = q.name;
    if (name == "time" || name == "throttle_position" || name == "injection_time") continue;
    SCOPED_TRACE(name);
    const QuantityLimits& l = q.limits;
    const double value = std::isfinite(l.upper) ? 0.5 * (std::max(l.lower, 0.0) + l.upper)
                         : l.plausible != nullptr ? l.typical
                                                  : 1.0;
    const std::string header = fmt::format("time[s],{}[{}]\n", name, SiSymbol(q.dimension));
    ReadOptions options;
    const DynoLog log = ReadDynoLog(
        Write("quantity_" + name + ".csv",
              header + fmt::format("0,{:.17g}\n0.1,{:.17g}\n", value, value)),
        options);
    ASSERT_TRUE(log.has(name));
    EXPECT_EQ(log.at(name)[1], value);
    if (l.expected == nullptr || !std::isfinite(l.lower) || name == "throttle_angle") continue;
    const double below = l.strict_lower ? l.lower : l.lower - 1.0;
    const std::string path = Write("quantity_bad_" + name + ".csv",
                                   header + fmt::format("0,{:.17g}\n0.1,{:.17g}\n", value, below));
    try {
      ReadDynoLog(path, options);
      ADD_FAILURE() << "read " << below;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path + ":3"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(l.expected), std::string::npos) << e.what();
    }
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

// What stands in for a quantity a point's log lacks is the table's: lambda 1, the throttle's
// inlet and the exhaust at the logged ambient, the ambient at engine.json's; nothing for a
// measured quantity.
TEST(DynoLog, StandInsFollowTheQuantityTable) {
  EngineSpec engine = Engine();
  engine.ambient_pressure = 98e3;
  engine.ambient_temperature = 290.0;
  OperatingPoint p;
  p.mean = {{"engine_speed", 300.0}, {"ambient_pressure", 101e3}, {"lambda", 0.9}};
  EXPECT_EQ(MeanOrStandIn(p, "lambda", engine), 0.9);
  EXPECT_EQ(MeanOrStandIn(p, "exhaust_pressure", engine), 101e3);
  EXPECT_EQ(MeanOrStandIn(p, "throttle_inlet_pressure", engine), 101e3);
  EXPECT_EQ(MeanOrStandIn(p, "throttle_inlet_temperature", engine), 290.0);
  EXPECT_EQ(MeanOrStandIn(p, "ambient_temperature", engine), 290.0);
  p.mean.erase("lambda");
  p.mean.erase("ambient_pressure");
  EXPECT_EQ(MeanOrStandIn(p, "lambda", engine), 1.0);
  EXPECT_EQ(MeanOrStandIn(p, "exhaust_pressure", engine), 98e3);
  EXPECT_TRUE(std::isnan(MeanOrStandIn(p, "air_mass_flow", engine)));
  EXPECT_TRUE(std::isnan(MeanOrStandIn(p, "not_a_quantity", engine)));
}

TEST(DynoLog, UnitsOfHeadersConvert) {
  const std::string text =
      "time[ms],engine_speed[krpm],manifold_pressure[psi],throttle_position[%],"
      "air_mass_flow[kg/h],manifold_temperature[degC],ambient_pressure[mbar],brake_torque[Nm],"
      "lambda,spark_advance[rad],fuel_mass_flow[mg/s],load_power[kW]\n"
      "0,3,7.25,50,72,25,1013.25,120,1.0,0.5,2500,12.5\n"
      "100,3,7.25,50,72,25,1013.25,120,1.0,0.5,2500,12.5\n";
  const EngineSpec engine = Engine();
  ReadOptions options;
  options.engine = &engine;
  const DynoLog log = ReadDynoLog(Write("units.csv", text), options);
  EXPECT_TRUE(Near(log.at("time")[1], 0.1, 1e-15));
  EXPECT_TRUE(Near(log.at("engine_speed")[0], 100.0 * 3.14159265358979323846, 1e-14));
  EXPECT_TRUE(Near(log.at("manifold_pressure")[0], 7.25 * 6894.757293168361, 1e-14));
  // 50 % of the travel from 7 to 90 deg: 48.5 deg.
  EXPECT_TRUE(Near(log.at("throttle_angle")[0], 48.5 * 3.14159265358979323846 / 180.0, 1e-14));
  EXPECT_TRUE(Near(log.at("air_mass_flow")[0], 0.02, 1e-14));
  EXPECT_TRUE(Near(log.at("manifold_temperature")[0], 298.15, 1e-14));
  EXPECT_TRUE(Near(log.at("ambient_pressure")[0], 101325.0, 1e-14));
  EXPECT_TRUE(Near(log.at("fuel_mass_flow")[0], 2.5e-3, 1e-14));
  EXPECT_TRUE(Near(log.at("load_power")[0], 12500.0, 1e-14));
  // Defaults from the engine for what the log lacks.
  EXPECT_TRUE(Near(log.at("ambient_temperature")[0], 300.0, 1e-14));
  EXPECT_TRUE(log.column("ambient_temperature")->defaulted);
  EXPECT_TRUE(log.column("throttle_angle")->derived);
}

TEST(DynoLog, ColumnMappedForeignLogEqualsItsCanonicalTwin) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  ReadOptions canonical_options;
  canonical_options.engine = &engine;
  const DynoLog canonical = ReadDynoLog(kDataset + "/throttle_sweep.csv", canonical_options);
  ReadOptions foreign_options = canonical_options;
  foreign_options.column_map = LoadColumnMap(kDataset + "/throttle_sweep_liu.columns.json");
  const DynoLog foreign = ReadDynoLog(kDataset + "/throttle_sweep_liu.csv", foreign_options);
  ASSERT_EQ(foreign.rows(), canonical.rows());
  for (const char* q : {"engine_speed", "throttle_angle", "manifold_pressure", "air_mass_flow",
                        "ambient_pressure", "ambient_temperature", "manifold_temperature"}) {
    for (size_t i = 0; i < canonical.rows(); ++i) {
      ASSERT_TRUE(Near(foreign.at(q)[i], canonical.at(q)[i], 1e-9, 1e-12)) << q << " row " << i;
    }
  }
  EXPECT_EQ(foreign.ignored_columns, (std::vector<std::string>{"operator_note"}));
}

TEST(DynoLog, DropInvalidDropsAndCounts) {
  ReadOptions options;
  options.relax.drop_invalid = true;
  const DynoLog log = ReadDynoLog(kData + "/malformed/nan_cell.csv", options);
  EXPECT_EQ(log.rows(), 3u);
  EXPECT_EQ(log.dropped_rows, 1u);
  EXPECT_EQ(log.lines, (std::vector<int>{3, 5, 6}));
  // Non-numeric text is never dropped silently.
  EXPECT_THROW(ReadDynoLog(kData + "/malformed/non_numeric.csv", options), InputError);
}

// One finding of each relaxable kind, at known lines and columns: strict, the read stops at
// the first and names the --relax that would let it through; with a check relaxed, only the
// rows it concerns change, and the log says what it let through.
TEST(DynoLog, EachRelaxedCheckLetsOnlyItsRowsThroughAndSaysSo) {
  const std::string path = Write("relaxable.csv",
                                 "time[s],engine_speed[rpm],manifold_pressure[kPa]\n"  // line 1
                                 "0.0,3000,50\n"
                                 "0.1,3000,51\n"
                                 "0.1,3000,52\n"    // 4: repeats 0.1 s
                                 "0.2,3000,53,x\n"  // 5: a fourth field
                                 "0.3,3000,1200\n"  // 6: 1.2 MPa, beyond a test cell's
                                 "0.4,3000,nan\n"   // 7: NaN
                                 "0.5,3000,55\n"
                                 "0.6,3000,56,y\n");  // 9: a fourth field again
  struct Case {
    const char* check;
    const char* where;
    const char* hint;
  };
  const Case cases[] = {
      {"duplicate-time", "relaxable.csv:4:1:", "--relax duplicate-time"},
      {"extra-fields", "relaxable.csv:5:13:", "--relax extra-fields"},
      {"range", "relaxable.csv:6:10:", "--relax range"},
      {"drop-invalid", "relaxable.csv:7:10:", "--drop-invalid"},
  };
  // Strict by default: the first finding stops the read.
  {
    const std::string message = testing::ErrorOf<InputError>([&] { ReadDynoLog(path, {}); });
    EXPECT_NE(message.find(cases[0].where), std::string::npos) << message;
  }
  // Every check but one relaxed: the read stops at that one's line, naming its --relax.
  // (Holding range holds drop-invalid too, which would drop the implausible row.)
  for (const Case& held : cases) {
    SCOPED_TRACE(held.check);
    ReadOptions options;
    for (const Case& c : cases) {
      const bool drops_it = std::string(held.check) == "range" && &c == &cases[3];
      if (&c != &held && !drops_it) ParseRelaxations(c.check, &options.relax);
    }
    const std::string message = testing::ErrorOf<InputError>([&] { ReadDynoLog(path, options); });
    EXPECT_NE(message.find(held.where), std::string::npos) << message;
    EXPECT_NE(message.find(held.hint), std::string::npos) << message;
  }
  // drop-invalid drops an implausible row unless range keeps it.
  ReadOptions dropping;
  ParseRelaxations("drop-invalid,extra-fields,duplicate-time", &dropping.relax);
  EXPECT_EQ(ReadDynoLog(path, dropping).lines, (std::vector<int>{2, 3, 5, 8, 9}));
  // All relaxed: the repeated time and the NaN rows dropped, the extra fields ignored, the
  // 1.2 MPa kept; each check's count and first place recorded.
  ReadOptions all;
  ParseRelaxations("all", &all.relax);
  const DynoLog log = ReadDynoLog(path, all);
  EXPECT_EQ(log.lines, (std::vector<int>{2, 3, 5, 6, 8, 9}));
  EXPECT_EQ(log.at("manifold_pressure"), (Column{50e3, 51e3, 53e3, 1200e3, 55e3, 56e3}));
  EXPECT_EQ(log.dropped_rows, 2u);
  ASSERT_EQ(log.relaxed.size(), 4u);
  std::map<std::string, std::pair<size_t, std::string>> found;
  for (const RelaxedFinding& f : log.relaxed) found[f.check] = {f.rows, f.first};
  const std::map<std::string, size_t> rows = {
      {"duplicate-time", 1}, {"extra-fields", 2}, {"range", 1}, {"drop-invalid", 1}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.check);
    EXPECT_EQ(found[c.check].first, rows.at(c.check));
    EXPECT_NE(found[c.check].second.find(c.where), std::string::npos) << found[c.check].second;
  }
  const std::vector<std::string> warnings = RelaxedWarnings(log);
  ASSERT_EQ(warnings.size(), 4u);
  EXPECT_NE(warnings[1].find("relaxable.csv: 2 rows relaxed by extra-fields (extra fields "
                             "ignored); the first: "),
            std::string::npos)
      << warnings[1];
  // One row with two implausible values counts once, and a row dropped later (here for its
  // NaN) not at all; a value beyond a double in SI (1e306 kPa) is invalid, never kept.
  const DynoLog twice = ReadDynoLog(
      Write("implausible_twice.csv",
            "time[s],engine_speed[rpm],manifold_pressure[kPa],ambient_temperature[K]\n"
            "0.0,3000,1200,90\n0.1,3000,1300,nan\n0.2,3000,1e306,300\n0.3,3000,50,300\n"),
      all);
  EXPECT_EQ(twice.lines, (std::vector<int>{2, 5}));
  ASSERT_EQ(twice.relaxed.size(), 2u);
  EXPECT_EQ(twice.relaxed[0].check, "range");
  EXPECT_EQ(twice.relaxed[0].rows, 1u);
  EXPECT_EQ(twice.relaxed[1].check, "drop-invalid");
  EXPECT_EQ(twice.relaxed[1].rows, 2u);
  EXPECT_NE(twice.relaxed[1].first.find("implausible_twice.csv:3:"), std::string::npos)
      << twice.relaxed[1].first;
  // Time running backwards, an impossible value and a non-number are never relaxed.
  for (const char* row : {"0.05,3000,57", "0.7,3000,-5", "0.7,3000,abc"}) {
    SCOPED_TRACE(row);
    const std::string bad = Write("unrelaxable.csv",
                                  "time[s],engine_speed[rpm],manifold_pressure[kPa]\n0.1,3000,"
                                  "50\n" +
                                      std::string(row) + "\n");
    EXPECT_THROW(ReadDynoLog(bad, all), InputError);
  }
  // Names are checked.
  Relaxations r;
  EXPECT_NE(testing::ErrorOf<InputError>([&] { ParseRelaxations("range,bogus", &r); })
                .find("'bogus' is not a relaxable check: expected drop-invalid, extra-fields, "
                      "duplicate-time, range or all"),
            std::string::npos);
}

TEST(DynoLog, RequiredColumnsAndRowsForAUse) {
  ReadOptions options;
  options.required = {"engine_speed", "brake_torque"};
  options.use = "the thermal fit";
  try {
    ReadDynoLog(kData + "/valid.csv", options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(e.message().find("missing required column 'brake_torque' for the thermal fit"),
              std::string::npos)
        << e.what();
  }
  ReadOptions rows;
  rows.min_rows = 10;
  rows.use = "the throttle fit";
  try {
    ReadDynoLog(kData + "/valid.csv", rows);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("only 4 data rows: the throttle fit needs at least 10"),
              std::string::npos)
        << e.what();
  }
}

TEST(DynoLog, ColumnMapErrors) {
  ReadOptions options;
  options.column_map["brake_torque"] = {"T_b", "N*m"};
  options.required = {"brake_torque"};
  try {
    ReadDynoLog(kData + "/valid.csv", options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("unknown column 'T_b'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParseColumnMap(R"({"engine_speed": {"column": "N", "unit": "kPa"}})", "map.json"),
               InputError);
  EXPECT_THROW(ParseColumnMap(R"({"speed": {"column": "N", "unit": "rpm"}})", "map.json"),
               InputError);
}

TEST(DynoLog, ThrottlePositionNeedsTheEngine) {
  try {
    ReadDynoLog(kDataset + "/speed_load_map.csv", {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("needs the engine's closed and open angles"), std::string::npos);
  }
}

TEST(DynoLog, MissingFileIsAnInputError) {
  EXPECT_THROW(ReadDynoLog("/nonexistent/log.csv", {}), InputError);
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// The bundled campaign lists its throttle sweep twice, the second time under foreign names
// and units (N in rev/s, alpha as a position, pressures in Pa, flow in kg/s): read once, and
// said. A copy with one flow cell changed by 1 % is a measurement of its own and is kept.
TEST(Dataset, ALogThatRepeatsAnotherIsReadOnce) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / "dataset_twins";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"engine.json", "manifest.json", "throttle_sweep.csv",
                        "throttle_sweep_liu.csv", "throttle_sweep_liu.columns.json"}) {
    fs::copy_file(fs::path(kDataset) / f, dir / f);
  }
  {
    std::vector<std::string> notes;
    const Dataset d = LoadDataset(kDataset);
    const std::vector<DynoLog> logs = d.DistinctLogsFor("throttle", &notes);
    ASSERT_EQ(logs.size(), 1u);
    EXPECT_EQ(fs::path(logs[0].path).filename(), "throttle_sweep.csv");
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("throttle_sweep_liu.csv: its 336 rows repeat throttle_sweep.csv"),
              std::string::npos)
        << notes[0];
  }
  // One cell 1 % off: m_dot_at of the first row, 0.00174161 -> 0.00175903.
  std::ifstream in(dir / "throttle_sweep_liu.csv");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const size_t at = s.find("0.00174161");
  ASSERT_NE(at, std::string::npos);
  s.replace(at, 10, "0.00175903");
  std::ofstream(dir / "throttle_sweep_liu.csv") << s;
  // The manifest lists logs this copy does not have: a manifest of the two sweeps alone.
  std::ofstream(dir / "manifest.json") << R"({"engine": "engine.json", "logs": [
           {"file": "throttle_sweep.csv", "feeds": ["throttle"]},
           {"file": "throttle_sweep_liu.csv", "columns": "throttle_sweep_liu.columns.json",
            "feeds": ["throttle"]}]})";
  std::vector<std::string> notes;
  EXPECT_EQ(LoadDataset(dir.string()).DistinctLogsFor("throttle", &notes).size(), 2u);
  EXPECT_TRUE(notes.empty());
}

// A manifest is read strictly: each wrong type, unknown key or unknown slot is exit 2 at its
// line and column (they were internal errors, or silently ignored: "engine": 7 ran). The
// manifest's "engine" names the engine file.
TEST(Dataset, AManifestIsCheckedKeyByKeyAtItsLine) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / "dataset_manifest";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"engine.json", "throttle_sweep.csv"}) {
    fs::copy_file(fs::path(kDataset) / f, dir / f);
  }
  struct Case {
    const char* manifest;
    const char* where;
    const char* what;
  };
  const Case cases[] = {
      {"[1]", ":1:1:", "expected an object with a \"logs\" array"},
      {"{\"logs\": {}}", ":1:2:", "expected an object with a \"logs\" array"},
      {"{\"engine\": 7,\n \"logs\": []}", ":1:2:", "\"engine\" must be a non-empty string"},
      {"{\"logs\": [\n  \"x\"]}", ":2:3:", "log entry 1 must be an object with a \"file\""},
      {"{\"logs\": [{\"file\": \"throttle_sweep.csv\"},\n {\"file\": 7}]}",
       ":2:3:", "\"file\" must be a non-empty string"},
      {"{\"logs\": [{\"file\": \"throttle_sweep.csv\",\n  \"feeds\": \"throttle\"}]}",
       ":2:3:", "\"feeds\" must be an array of slot names"},
      {"{\"logs\": [{\"file\": \"throttle_sweep.csv\", \"feeds\": [\"throttle\",\n \"bogus\"]}]}",
       ":2:2:", "unknown slot \"bogus\" under \"feeds\""},
      {"{\"logs\": [{\"file\": \"throttle_sweep.csv\",\n \"fil\\u00e9\": 1}]}",
       ":2:2:", "unknown key 'fil\u00e9' in a log entry"},
      {"{\"logs\": [{\"file\": \"throttle_sweep.csv\", \"columns\": 5}]}",
       ":1:42:", "\"columns\" must be a non-empty string"},
      {"{\"engine\": \"other.json\", \"logs\": []}", "other.json", "cannot open the engine file"},
      {"{\"logs\": [{\"file\": \"throttle_sweep.csv\",\n \"relax\": \"range\"}]}",
       ":2:2:", "\"relax\" must be an array of check names"},
      {"{\"logs\": [{\"file\": \"throttle_sweep.csv\", \"relax\": [\"range\",\n \"rnage\"]}]}",
       ":2:2:", "\"relax\" entry \"rnage\": 'rnage' is not a relaxable check"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.manifest);
    std::ofstream(dir / "manifest.json", std::ios::trunc) << c.manifest;
    const std::string message =
        testing::ErrorOf<InputError>([&] { LoadDataset(dir.string()); });
    EXPECT_NE(message.find(c.where), std::string::npos) << message;
    EXPECT_NE(message.find(c.what), std::string::npos) << message;
  }
  std::ofstream(dir / "manifest.json", std::ios::trunc)
      << R"({"engine": "engine.json", "description": "two sweeps", "logs": [
           {"file": "throttle_sweep.csv", "kind": "steady points", "feeds": ["throttle"]}]})";
  EXPECT_EQ(LoadDataset(dir.string()).LogsFor("throttle").size(), 1u);
  const size_t rows = LoadDataset(dir.string()).logs[0].rows();
  // "relax" relaxes that log's checks; LoadDataset's own `relax` every log's.
  std::string sweep = testing::ReadFile((dir / "throttle_sweep.csv").string());
  sweep.insert(sweep.size() - 1, ",1.5");  // an extra field on the last row
  std::ofstream(dir / "throttle_sweep.csv", std::ios::trunc) << sweep;
  EXPECT_THROW(LoadDataset(dir.string()), InputError);
  Relaxations extra;
  extra.extra_fields = true;
  EXPECT_EQ(LoadDataset(dir.string(), extra).logs[0].relaxed.size(), 1u);
  std::ofstream(dir / "manifest.json", std::ios::trunc)
      << R"({"logs": [{"file": "throttle_sweep.csv", "relax": ["extra-fields"]}]})";
  const Dataset relaxed = LoadDataset(dir.string());
  ASSERT_EQ(relaxed.logs[0].relaxed.size(), 1u);
  EXPECT_EQ(relaxed.logs[0].relaxed[0].check, "extra-fields");
  EXPECT_EQ(relaxed.logs[0].rows(), rows);  // the row kept, its extra field ignored
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// Injectors: the pulse widths that pass known fuel flows (from the injector law, with a
// 0.6 ms dead time, 3.5 g/s static flow, one pulse per cylinder and cycle on the 4-cylinder
// design example) read back as those flows; without injector constants the log needs its
// fuel flow, and an engine.json's injector section round-trips.
TEST(DynoLog, InjectionTimeBecomesFuelFlowThroughTheInjectors) {
  nlohmann::json j = EngineSpecToJson(Engine());
  j["injector"] = {{"static_flow", "3.5 g/s"}, {"dead_time", "0.6 ms"}, {"pulses_per_cycle", 1}};
  const EngineSpec engine = ParseEngineSpec(j.dump(), "engine.json");
  ASSERT_TRUE(engine.injector.given());
  EXPECT_TRUE(Near(engine.injector.static_flow, 3.5e-3, 1e-15));
  EXPECT_TRUE(Near(engine.injector.dead_time, 0.6e-3, 1e-15));
  const EngineSpec back = ParseEngineSpec(EngineSpecToJson(engine).dump(), "back.json");
  EXPECT_EQ(back.injector.static_flow, engine.injector.static_flow);
  EXPECT_EQ(back.injector.dead_time, engine.injector.dead_time);
  EXPECT_FALSE(EngineSpecToJson(Engine()).contains("injector"));

  const double speeds_rpm[] = {1000, 2500, 4000, 6000};
  const double fuel_gs[] = {0.3, 0.9, 1.8, 3.2};
  std::string csv = "engine_speed[rpm],injection_time[ms]\n";
  for (int i = 0; i < 4; ++i) {
    const double cycles_per_second = speeds_rpm[i] / 60.0 / 2.0;
    const double open_s = fuel_gs[i] * 1e-3 / (engine.cylinders * 3.5e-3 * cycles_per_second);
    csv += fmt::format("{:.0f},{:.12g}\n", speeds_rpm[i], (open_s + 0.6e-3) * 1e3);
  }
  const std::string path = Write("injection_time.csv", csv);
  ReadOptions o;
  o.engine = &engine;
  o.required = {"engine_speed", "fuel_mass_flow"};
  const DynoLog log = ReadDynoLog(path, o);
  ASSERT_TRUE(log.has("fuel_mass_flow"));
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(Near(log.at("fuel_mass_flow")[static_cast<size_t>(i)], fuel_gs[i] * 1e-3, 1e-10))
        << i;
  }
  // Without injector constants the fuel flow is missing, named as such.
  ReadOptions plain = o;
  const EngineSpec no_injector = Engine();
  plain.engine = &no_injector;
  try {
    ReadDynoLog(path, plain);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing required column 'fuel_mass_flow'"),
              std::string::npos)
        << e.what();
  }
  // An injector section without its static flow names the key.
  j["injector"].erase("static_flow");
  EXPECT_THROW(ParseEngineSpec(j.dump(), "engine.json"), InputError);
}

}  // namespace
}  // namespace mvemcal
