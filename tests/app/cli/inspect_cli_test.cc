// `mvemcal inspect` on bad logs: exit code 2, one line naming file, line and column with the
// reason, and no output file; on good logs: exit 0, the windows and the slots it can feed.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include "common/test_util.h"
#include "data/dynolog/malformed_cases.h"

namespace mvemcal {
namespace {

using mvemcal::testing::FileExists;
using mvemcal::testing::RunMvemcal;
using mvemcal::testing::TemporaryLeftBeside;

const std::string kData = std::string(MVEMCAL_TEST_DATA_DIR) + "/data/dynolog/data";
const std::string kEngine =
    std::string(MVEMCAL_TEST_DATA_DIR) + "/model/engine/data/design_example.json";
const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

std::string Place(const std::string& file, int line, int column) {
  std::string where = file;
  if (line > 0) where += ":" + std::to_string(line);
  if (line > 0 && column > 0) where += ":" + std::to_string(column);
  return where + ": ";
}

TEST(InspectCli, EveryMalformedLogExitsTwoWithPlaceAndWritesNothing) {
  const std::string out = ::testing::TempDir() + "/inspect_points_should_not_exist.csv";
  for (const auto& c : mvemcal::testing::kMalformedCases) {
    SCOPED_TRACE(c.file);
    std::remove(out.c_str());
    const std::string log = kData + "/malformed/" + c.file;
    const auto r = RunMvemcal("inspect " + log + " --engine " + kEngine + " --points-out " + out,
                              "inspect_bad");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.find("mvemcal: " + Place(log, c.line, c.column)), 0u) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(FileExists(out));
    EXPECT_FALSE(TemporaryLeftBeside(out));
  }
}

// Damaged .mat logs: a 7.3 file that segfaults HDF5 when read in-process (the fixture of
// mat_log_test.cc) and a level-5 file cut inside its second variable (the fuzz seed's first
// 300 bytes): exit 2 with one line naming the file, nothing on stdout.
TEST(InspectCli, DamagedMatLogsExitTwoWithOneLine) {
  const std::string cut = ::testing::TempDir() + "/inspect_cut.mat";
  {
    std::ifstream in(kData + "/../../../../fuzz/seeds/mat_log/plain.mat", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 300u);
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, 300);
  }
  const std::string crash = kData + "/hdf5_crash.mat";
  for (const auto& [log, message] :
       {std::pair<std::string, std::string>{crash,
                                            "reading this MATLAB 7.3 file: the file is damaged"},
        {cut, "variable 'Tamb' at byte 232: its data claims 72 bytes, the file ends after 60"}}) {
    SCOPED_TRACE(log);
    const auto r = RunMvemcal("inspect " + log + " --engine " + kEngine, "inspect_mat");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.find("mvemcal: " + log + ": "), 0u) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

// An escape sequence in a log's file name and in its '#' lines reaches the terminal as
// \x1b, never as the byte.
TEST(InspectCli, ControlCharactersOfTheLogArePrintedAsEscapes) {
  const std::string log = ::testing::TempDir() + "/inspect_\x1b[31mred.csv";
  {
    std::ifstream in(kData + "/valid.csv");
    std::ofstream out(log);
    out << "# note \x1b]0;title\x07\n" << in.rdbuf();
  }
  const auto r = RunMvemcal("inspect '" + log + "' --engine " + kEngine, "inspect_escape");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("inspect_\\x1b[31mred.csv"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("# note \\x1b]0;title\\x07"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos);
  EXPECT_EQ(r.out.find('\x07'), std::string::npos);
  std::remove(log.c_str());
}

TEST(InspectCli, MissingColumnOrRowsForASlotExitTwo) {
  const auto r = RunMvemcal(
      "inspect " + kData + "/valid.csv --engine " + kEngine + " --for thermal", "inspect_for");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing required column 'brake_torque' for the thermal fit"),
            std::string::npos)
      << r.err;
  const auto rows = RunMvemcal("inspect " + kData + "/valid.csv --engine " + kEngine + " --for ve",
                               "inspect_rows");
  EXPECT_EQ(rows.exit_code, 2);
  EXPECT_NE(rows.err.find("only 4 data rows: the ve fit needs at least 5"), std::string::npos)
      << rows.err;
  EXPECT_EQ(RunMvemcal("inspect " + kData + "/valid.csv --for bogus", "inspect_bogus").exit_code,
            2);
  EXPECT_EQ(RunMvemcal("inspect /nonexistent.csv", "inspect_missing").exit_code, 2);
}

// A cell holding a terminal escape sequence and a carriage return: the error quotes it with
// the control characters shown as \xNN, so the input cannot restyle the terminal or
// overwrite the message.
TEST(InspectCli, ControlCharactersInTheInputAreNotEchoed) {
  const std::string log = ::testing::TempDir() + "/inspect_escape.csv";
  std::ofstream(log, std::ios::binary)
      << "time[s],engine_speed[rpm]\n0,3000\n0.1,\x1b[31m3000\r\x7f\n";
  const auto r = RunMvemcal("inspect " + log + " --engine " + kEngine, "inspect_escape");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("\\x1b[31m3000\\x0d\\x7f"), std::string::npos) << r.err;
  for (const char c : r.err) {
    const auto u = static_cast<unsigned char>(c);
    EXPECT_TRUE((u >= 0x20 && u != 0x7f) || c == '\n') << "byte " << static_cast<int>(u);
  }
}

TEST(InspectCli, DropInvalidReportsHowMany) {
  const auto r = RunMvemcal(
      "inspect " + kData + "/malformed/nan_cell.csv --engine " + kEngine + " --drop-invalid",
      "inspect_drop");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("warning: nan_cell.csv: 1 row relaxed by drop-invalid (dropped); the "
                       "first: "),
            std::string::npos)
      << r.out;
}

TEST(InspectCli, BundledMapShowsWindowsAndSlotsAndWritesPoints) {
  const std::string out = ::testing::TempDir() + "/inspect_map_points.csv";
  std::remove(out.c_str());
  const auto r = RunMvemcal("inspect " + kDataset + "/speed_load_map.csv --engine " + kDataset +
                                "/engine.json --points-out " + out,
                            "inspect_map");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 42 base points and 36 lambda / spark variations, each held 12 s.
  EXPECT_NE(r.out.find("steady-state windows: 78"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("thermal     yes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("load        no   missing load_power"), std::string::npos) << r.out;
  EXPECT_TRUE(FileExists(out));
  {
    // A plain CSV: its first line is the header, every header name[unit], every row as many
    // fields; the log's '#' lines are in the sidecar.
    std::ifstream in(out);
    std::string header, line;
    std::getline(in, header);
    EXPECT_EQ(header.rfind("engine_speed[rad/s],", 0), 0u) << header;
    const auto fields = std::count(header.begin(), header.end(), ',') + 1;
    size_t bracketed = 0;
    for (size_t at = header.find(']'); at != std::string::npos; at = header.find(']', at + 1)) {
      ++bracketed;
    }
    EXPECT_EQ(bracketed, static_cast<size_t>(fields)) << header;
    size_t rows = 0;
    while (std::getline(in, line)) {
      ++rows;
      EXPECT_NE(line[0], '#');
      EXPECT_EQ(std::count(line.begin(), line.end(), ',') + 1, fields);
    }
    EXPECT_EQ(rows, 78u);
    const std::string meta = ::testing::TempDir() + "/inspect_map_points.meta.json";
    ASSERT_TRUE(FileExists(meta));
    std::ifstream m(meta);
    std::stringstream text;
    text << m.rdbuf();
    EXPECT_NE(text.str().find("synthetic speed x load map"), std::string::npos) << text.str();
    std::remove(meta.c_str());
  }
  // The points file reads back as a table of 78 steady points.
  const auto back =
      RunMvemcal("inspect " + out + " --engine " + kDataset + "/engine.json", "inspect_points");
  EXPECT_EQ(back.exit_code, 0) << back.err;
  EXPECT_NE(back.out.find("78 rows, table of steady points"), std::string::npos) << back.out;
  std::remove(out.c_str());
}

TEST(InspectCli, MotoringLogFeedsFrictionAndPumpingNotThermal) {
  const auto r =
      RunMvemcal("inspect " + kDataset + "/motoring.csv --engine " + kDataset + "/engine.json",
                 "inspect_motoring");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("steady-state windows: 33"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("friction    yes  motoring"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("thermal     no   motoring"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// A boosted engine's map logged with the ambient only: inspect warns, naming the column to map.
TEST(InspectCli, ManifoldPressureAboveAmbientWithoutAnInletColumnWarns) {
  const std::string log = ::testing::TempDir() + "/boosted_without_inlet.csv";
  {
    std::FILE* f = std::fopen(log.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("engine_speed[rpm],manifold_pressure[kPa],ambient_pressure[kPa]\n", f);
    for (int i = 0; i < 6; ++i) std::fprintf(f, "%d,%d,100\n", 2000 + 500 * i, 60 + 30 * i);
    std::fclose(f);
  }
  const auto r = RunMvemcal("inspect " + log, "inspect_boost");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("warning: " + log +
                       ": 4 of 6 rows have a manifold pressure above 1.05 x "
                       "ambient (up to 2.10 x)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("throttle_inlet_pressure"), std::string::npos) << r.out;
  std::remove(log.c_str());
}

}  // namespace
}  // namespace mvemcal
