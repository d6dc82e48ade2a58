// DCM export of the bundled engine's fitted parameter set (reports/reference-engine, the
// output of `mvemcal run`): the file reads back exactly; the maps' nodes are the fitted
// maps' own cells; the exported maps and curves predict the truth engine that generated
// the campaign (data/synth, seed 20261214) where the campaign measured it; a malformed DCM
// is refused at its line.

#include "export/dcm.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>

#include "common/test_util.h"
#include "data/synth/reference_engine.h"
#include "model/common/error.h"
#include "model/forms/form.h"
#include "model/params/parameter_set.h"

namespace mvemcal {
namespace {

const std::string kParams =
    std::string(MVEMCAL_TEST_DATA_DIR) + "/../reports/reference-engine/parameters.json";

std::map<std::string, DcmEntry> ByName(const std::vector<DcmEntry>& entries) {
  std::map<std::string, DcmEntry> out;
  for (const DcmEntry& e : entries) out[e.name] = e;
  return out;
}

TEST(Dcm, ReadsBackExactly) {
  const std::vector<DcmEntry> written =
      DcmOfParameterSet(LoadParameterSet(kParams), DcmGrid::kData);
  const std::vector<DcmEntry> read =
      ReadDcm(WriteDcm(written, {"a header", "of two lines"}), "engine.dcm");
  ASSERT_EQ(read.size(), written.size());
  for (size_t i = 0; i < read.size(); ++i) {
    SCOPED_TRACE(written[i].name);
    EXPECT_EQ(read[i].kind, written[i].kind);
    EXPECT_EQ(read[i].name, written[i].name);
    EXPECT_EQ(read[i].description, written[i].description);
    EXPECT_EQ(read[i].unit_x, written[i].unit_x);
    EXPECT_EQ(read[i].unit_y, written[i].unit_y);
    EXPECT_EQ(read[i].unit_value, written[i].unit_value);
    EXPECT_EQ(read[i].x, written[i].x);
    EXPECT_EQ(read[i].y, written[i].y);
    ASSERT_EQ(read[i].values.size(), written[i].values.size());
    for (size_t k = 0; k < read[i].values.size(); ++k) {
      EXPECT_NEAR(read[i].values[k], written[i].values[k], 1e-9 * std::abs(written[i].values[k]));
    }
  }
}

// The bundled set's ve and spark slots are maps (ve.map, spark.map): at their nodes the
// exported KENNFELD is each cell's fitted value, as parameters.json lists it
// ("cell_<rpm>rpm_<kPa>kPa").
TEST(Dcm, MapNodesAreTheFittedCells) {
  const ParameterSet set = LoadParameterSet(kParams);
  ASSERT_EQ(set.at("ve").form_id, "ve.map");
  ASSERT_EQ(set.at("spark").form_id, "spark.map");
  const auto dcm = ByName(DcmOfParameterSet(set, DcmGrid::kData));
  for (const auto& [slot, name, scale] :
       {std::tuple<const char*, const char*, double>{"ve", "MVEM_eta_v", 1.0},
        {"spark", "MVEM_spark_advance", 180.0 / kPi}}) {
    SCOPED_TRACE(name);
    const DcmEntry& map = dcm.at(name);
    ASSERT_EQ(map.kind, DcmEntry::Kind::kMap);
    const SlotParameters& p = set.at(slot);
    size_t checked = 0;
    for (size_t ix = 0; ix < map.x.size(); ++ix) {
      for (size_t iy = 0; iy < map.y.size(); ++iy) {
        const std::string cell = fmt::format("cell_{:g}rpm_{:g}kPa", map.x[ix], map.y[iy]);
        EXPECT_NEAR(map.at(ix, iy), p.value(cell) * scale, 1e-12) << cell;
        ++checked;
      }
    }
    EXPECT_EQ(checked, 63u);
  }
}

// What a calibration engineer takes from the file is the engine: inside the measured
// envelope the maps and throttle curves are within a few percent of the truth.
TEST(Dcm, PredictsTheTruthEngineWhereItWasMeasured) {
  synth::TruthModel truth;
  truth.engine = synth::ReferenceEngineSpec();
  const ParameterSet set = LoadParameterSet(kParams);
  const auto dcm = ByName(DcmOfParameterSet(set, DcmGrid::kData));
  const DcmEntry& ve = dcm.at("MVEM_eta_v");
  double worst_ve = 0.0;
  for (size_t ix = 0; ix < ve.x.size(); ++ix) {
    for (size_t iy = 0; iy < ve.y.size(); ++iy) {
      if (ve.x[ix] < 2000 || ve.x[ix] > 5000 || ve.y[iy] < 30 || ve.y[iy] > 90) continue;
      const double w = ve.x[ix] / kRadPerSecToRpm, pm = ve.y[iy] * 1e3;
      worst_ve =
          std::max(worst_ve, std::abs(ve.at(ix, iy) / truth.VolumetricEfficiency(w, pm) - 1));
    }
  }
  EXPECT_LT(worst_ve, 0.02);
  std::cout << fmt::format("eta_v: largest error against the truth {:.2f} %\n", 100 * worst_ve);
  for (const char* name : {"MVEM_throttle_flow_PR030", "MVEM_throttle_flow_PR050",
                           "MVEM_throttle_flow_PR070", "MVEM_throttle_flow_PR090"}) {
    SCOPED_TRACE(name);
    const DcmEntry& c = dcm.at(name);
    ASSERT_EQ(c.kind, DcmEntry::Kind::kCurve);
    EXPECT_EQ(c.unit_x, "deg");
    EXPECT_EQ(c.unit_value, "g/s");
    const double pr = std::stod(std::string(name).substr(std::string(name).size() - 3)) / 100.0;
    double worst = 0.0;
    for (size_t i = 0; i < c.x.size(); ++i) {
      // The sweep's angles; it crosses these pressure ratios only in part (measured here:
      // 2.2-2.9 % at worst, the fitted form's error off its data).
      if (c.x[i] < 15.0 || c.x[i] > 60.0) continue;
      const double t =
          1e3 * truth.ThrottleFlow(c.x[i] * kDegToRad, pr * truth.engine.ambient_pressure);
      worst = std::max(worst, std::abs(c.values[i] / t - 1.0));
    }
    EXPECT_LT(worst, 0.05);
    std::cout << fmt::format("{}: largest error against the truth {:.2f} %\n", name, 100 * worst);
  }
  EXPECT_DOUBLE_EQ(dcm.at("MVEM_throttle_M_thr").values.at(0), set.at("throttle").value("M_thr"));
  EXPECT_EQ(dcm.at("MVEM_throttle_M_thr").unit_value, "kg/s");
}

TEST(Dcm, EngineGridTakesEngineJsonSpacings) {
  ParameterSet set = LoadParameterSet(kParams);
  set.engine.map_grid.speed_step = 500.0 / kRadPerSecToRpm;
  set.engine.map_grid.pressure_step = 10e3;
  const DcmEntry map = ByName(DcmOfParameterSet(set, DcmGrid::kEngine)).at("MVEM_eta_v");
  ASSERT_EQ(map.x.size(), 11u);  // 1000, 1500, ..., 6000 rpm
  ASSERT_EQ(map.y.size(), 9u);   // 20, 30, ..., 100 kPa
  EXPECT_NEAR(map.x[1], 1500.0, 1e-9);
  EXPECT_NEAR(map.y.back(), 100.0, 1e-9);
}

// The lines of a DCM that open a block, as the reader would take them (the first word of a
// line that is not a comment).
std::vector<std::string> BlockLines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '*') continue;
    for (const char* key : {"FESTWERT ", "KENNLINIE ", "KENNFELD "}) {
      if (line.compare(start, std::string(key).size(), key) == 0) out.push_back(line.substr(start));
    }
  }
  return out;
}

// A newline in a header line (the engine's name, the file's) stays in its comment: the file
// holds exactly the computed blocks with their values, and no line opens a block that the
// writer did not write.
TEST(Dcm, ALineBreakInTheHeaderCannotAddABlock) {
  const std::vector<DcmEntry> computed =
      DcmOfParameterSet(LoadParameterSet(kParams), DcmGrid::kData);
  const std::string forged =
      "evil\nFESTWERT MVEM_throttle_M_thr\n   WERT 0\nEND\r\nKONSERVIERUNG_FORMAT 2.0\n"
      "FESTWERT MVEM_forged\n   WERT 42\nEND\n\x1b[2J";
  const std::string text = WriteDcm(computed, {"mvemcal: " + forged + " of p.json", forged});
  const std::vector<DcmEntry> read = ReadDcm(text, "engine.dcm");
  ASSERT_EQ(read.size(), computed.size());
  for (size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].name, computed[i].name);
    ASSERT_EQ(read[i].values.size(), computed[i].values.size()) << computed[i].name;
    for (size_t k = 0; k < read[i].values.size(); ++k) {
      EXPECT_NEAR(read[i].values[k], computed[i].values[k],
                  1e-9 * std::abs(computed[i].values[k]))
          << computed[i].name;
    }
  }
  const std::vector<std::string> blocks = BlockLines(text);
  ASSERT_EQ(blocks.size(), computed.size());
  for (size_t i = 0; i < blocks.size(); ++i) {
    EXPECT_NE(blocks[i].find(" " + computed[i].name), std::string::npos) << blocks[i];
  }
  EXPECT_EQ(text.find("MVEM_forged\n"), std::string::npos);
  EXPECT_EQ(text.find('\x1b'), std::string::npos);
  EXPECT_NE(text.find("* mvemcal: evil\\x0aFESTWERT MVEM_throttle_M_thr\\x0a"), std::string::npos)
      << text.substr(0, 300);
  // Every line before the format line is a comment.
  const std::string head = text.substr(0, text.find("KONSERVIERUNG_FORMAT 2.0\n\n"));
  std::istringstream in(head);
  for (std::string line; std::getline(in, line);) {
    EXPECT_TRUE(line.empty() || line.rfind("* ", 0) == 0) << line;
  }
}

// A comment is text to the end of its line, quotes included (found by fuzz_dcm: a header
// with one '"', as an engine named 2" would give, was refused by the reader of the DCM that
// mvemcal itself wrote).
TEST(Dcm, AQuoteInACommentIsPartOfTheComment) {
  const std::vector<DcmEntry> computed =
      DcmOfParameterSet(LoadParameterSet(kParams), DcmGrid::kData);
  const std::string text = WriteDcm(computed, {"engine 2\" bore \"x", "FESTWERT a \"b"});
  EXPECT_EQ(ReadDcm(text, "engine.dcm").size(), computed.size());
  EXPECT_EQ(ReadDcm("* one \"\n! two \"\nKONSERVIERUNG_FORMAT 2.0\n", "c.dcm").size(), 0u);
}

// Parameter names that map to one DCM name (k.1 and k_1: MVEM_rotational_k_1; the rotational
// slot's parameters are read by name, so a set may carry more) are refused, naming both,
// rather than one overwriting the other in a calibration tool.
TEST(Dcm, TwoParametersOfOneDcmNameAreRefusedNamingBoth) {
  ParameterSet set = LoadParameterSet(kParams);
  SlotParameters& rotational = set.slots.at("rotational");
  rotational.names.insert(rotational.names.end(), {"k.1", "k_1"});
  rotational.values.insert(rotational.values.end(), {1.0, 2.0});
  const std::string message =
      testing::ErrorOf<InputError>([&] { DcmOfParameterSet(set, DcmGrid::kData); });
  EXPECT_NE(message.find("rotational parameter k.1"), std::string::npos) << message;
  EXPECT_NE(message.find("rotational parameter k_1"), std::string::npos) << message;
  EXPECT_NE(message.find("MVEM_rotational_k_1"), std::string::npos) << message;
}

// M_thr = 1e308 makes the throttle flow curves inf: the writer refuses (the reader would
// refuse the file), naming the entry, and names a FESTWERT that is not finite itself.
TEST(Dcm, ValuesThatAreNotFiniteAreRefusedNamingTheEntry) {
  ParameterSet set = LoadParameterSet(kParams);
  SlotParameters& throttle = set.slots.at("throttle");
  const auto m_thr = std::find(throttle.names.begin(), throttle.names.end(), "M_thr");
  ASSERT_NE(m_thr, throttle.names.end());
  throttle.values[m_thr - throttle.names.begin()] = 1e308;
  const std::vector<DcmEntry> entries = DcmOfParameterSet(set, DcmGrid::kData);
  const std::string message = testing::ErrorOf<InputError>([&] { WriteDcm(entries, {}); });
  EXPECT_NE(message.find("MVEM_throttle_flow_PR030"), std::string::npos) << message;
  EXPECT_NE(message.find("is inf"), std::string::npos) << message;

  DcmEntry value;
  value.name = "MVEM_load_p6";
  value.values = {NAN};
  const std::string nan = testing::ErrorOf<InputError>([&] { WriteDcm({value}, {}); });
  EXPECT_NE(nan.find("MVEM_load_p6"), std::string::npos) << nan;
  EXPECT_NE(nan.find("is nan"), std::string::npos) << nan;
}

TEST(Dcm, MalformedFilesAreRefusedAtTheirLine) {
  struct Case {
    const char* text;
    const char* where;
    const char* what;
  };
  const Case cases[] = {
      {"FESTWERT a\nWERT 1\nEND\n", "x.dcm:1:1:", "expected KONSERVIERUNG_FORMAT 2.0 first"},
      {"KONSERVIERUNG_FORMAT 1.0\n", "x.dcm:1:22:", "expected format 2.0"},
      {"KONSERVIERUNG_FORMAT 2.0\nFESTWERT a\n   WERT 1,5\nEND\n",
       "x.dcm:3:9:", "'1,5' is not a finite number"},
      {"KONSERVIERUNG_FORMAT 2.0\nKENNLINIE c 3\n ST/X 1 2 3\n WERT 1 2\nEND\n",
       "x.dcm:5:1:", "c ends with 2 values"},
      {"KONSERVIERUNG_FORMAT 2.0\nFESTWERT a\n WERT 1\n", "x.dcm:3:", "a has no END"},
      {"KONSERVIERUNG_FORMAT 2.0\nFESTWERT a\n LANGNAME \"open\nEND\n", "x.dcm:3:11:", "closing"},
      {"KONSERVIERUNG_FORMAT 2.0\nSTUETZSTELLENVERTEILUNG s 3\n",
       "x.dcm:2:1:", "expected FESTWERT, KENNLINIE or KENNFELD"},
      {"KONSERVIERUNG_FORMAT 2.0\nKENNFELD m 2 0\n", "x.dcm:2:14:", "a count of nodes"},
      {"", "x.dcm", "no KONSERVIERUNG_FORMAT 2.0"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string message = testing::ErrorOf<InputError>([&] { ReadDcm(c.text, "x.dcm"); });
    EXPECT_NE(message.find(c.where), std::string::npos) << message;
    EXPECT_NE(message.find(c.what), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace mvemcal
