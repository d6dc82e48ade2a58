// `mvemcal simulate` and `mvemcal validate` end to end on the committed parameter set of the
// bundled engine: a speed step to 3000 rpm settles at the setpoint with both steppers and the
// two traces agree; the validation tables are written; a bad scenario or option exits 2,
// names the file and key, and writes nothing.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/test_util.h"

namespace mvemcal {
namespace {

using mvemcal::testing::FileExists;
using mvemcal::testing::ReadFile;
using mvemcal::testing::RunMvemcal;

const std::string kRoot = std::string(MVEMCAL_TEST_DATA_DIR) + "/..";
const std::string kParams = kRoot + "/reports/reference-engine/parameters.json";

std::string WriteText(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// The CSV's rows as columns by header name.
std::vector<std::vector<std::string>> Rows(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream l(line);
    std::string c;
    while (std::getline(l, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

size_t Column(const std::vector<std::string>& header, const std::string& name) {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return i;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(SimulateCli, SpeedStepSettlesWithBothSteppersAndTheyAgree) {
  const std::string scenario =
      WriteText("sim_cli_step.json",
                R"({"name": "step", "end_time": "30 s", "output_interval": "0.5 s",
          "initial_speed": "2000 rpm", "speed": [{"at": "10 s", "ramp": "1 s", "to": "3000 rpm"}],
          "load_steps": [{"at": "20 s", "power": "2 kW"}]})");
  std::vector<std::vector<std::vector<std::string>>> traces;
  for (const std::string stepper : {"rosenbrock4", "dopri5"}) {
    const std::string out = ::testing::TempDir() + "/sim_cli_" + stepper + ".csv";
    std::remove(out.c_str());
    const auto r = RunMvemcal("simulate --params " + kParams + " --scenario " + scenario +
                                  " --stepper " + stepper + " --tolerance 1e-6 --out " + out,
                              "sim_" + stepper);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find(stepper), std::string::npos) << r.out;
    traces.push_back(Rows(ReadFile(out)));
  }
  const auto& a = traces[0];
  const auto& b = traces[1];
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 60u);
  const auto& header = a[0];
  for (const char* name : {"time[s]", "engine_speed[rpm]", "manifold_pressure[kPa]",
                           "throttle_angle[deg]", "throttle_air_flow[kg/s]", "eta_v[-]", "eta_i[-]",
                           "brake_power[kW]", "net_power[kW]", "brake_torque[N*m]"}) {
    Column(header, name);
  }
  const size_t speed = Column(header, "engine_speed[rpm]");
  const size_t pm = Column(header, "manifold_pressure[kPa]");
  const size_t net = Column(header, "net_power[kW]");
  EXPECT_NEAR(std::stod(a.back()[speed]), 3000.0, 1.0);
  EXPECT_NEAR(std::stod(a.back()[net]), 0.0, 0.05);  // settled: brake = load
  for (size_t i = 1; i < a.size(); ++i) {
    EXPECT_NEAR(std::stod(a[i][speed]), std::stod(b[i][speed]), 1e-3 * std::stod(b[i][speed]))
        << "row " << i;
    EXPECT_NEAR(std::stod(a[i][pm]), std::stod(b[i][pm]), 1e-3 * std::stod(b[i][pm]))
        << "row " << i;
  }
}

TEST(SimulateCli, ValidateWritesTheTables) {
  const std::string dir = ::testing::TempDir() + "/validate_cli";
  std::filesystem::remove_all(dir);
  const auto r = RunMvemcal("validate --params " + kParams + " --dataset " + kRoot +
                                "/datasets/reference-engine --out " + dir,
                            "validate_ok");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"table_6_1.csv", "closure.csv", "closure_points.csv", "validation.md"}) {
    EXPECT_TRUE(FileExists(dir + "/" + f)) << f;
  }
  const auto rows = Rows(ReadFile(dir + "/table_6_1.csv"));
  EXPECT_GT(rows.size(), 10u);
}

// A run of one's own, replayed: the bundled drive cycle (generated on the truth engine, its
// setpoint and dyno load logged) drives the committed parameter set; the model's controller
// finds the throttle, and the measured throttle and Pm are matched within 1 % and 2.5 % RMS
// of their means (the committed fit's own: 0.34 % and 1.45 %; ignoring the logged load, the
// fitted road load alone, would miss the run's extra 0-5 kW).
TEST(SimulateCli, ValidateReplaysARunOfOnesOwn) {
  const std::string dir = ::testing::TempDir() + "/validate_replay";
  std::filesystem::remove_all(dir);
  const auto r = RunMvemcal("validate --params " + kParams + " --data " + kRoot +
                                "/datasets/reference-engine/drive_cycle.csv --out " + dir,
                            "validate_replay");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(FileExists(dir + "/replay_drive_cycle.csv"));
  EXPECT_TRUE(FileExists(dir + "/validation.md"));
  EXPECT_FALSE(FileExists(dir + "/table_6_1.csv"));  // no dataset, no table 6.1
  const auto rows = Rows(ReadFile(dir + "/transient.csv"));
  ASSERT_FALSE(rows.empty());
  const auto& h = rows[0];
  const size_t quantity = std::find(h.begin(), h.end(), "quantity") - h.begin();
  const size_t pct = std::find(h.begin(), h.end(), "rms_pct") - h.begin();
  ASSERT_LT(pct, h.size());
  auto rms_of = [&](const std::string& csv_path) {
    const auto table = Rows(ReadFile(csv_path));
    std::map<std::string, double> rms;
    for (size_t i = 1; i < table.size(); ++i) rms[table[i][quantity]] = std::stod(table[i][pct]);
    return rms;
  };
  const std::map<std::string, double> rms = rms_of(dir + "/transient.csv");
  EXPECT_LT(rms.at("throttle angle"), 1.0);
  EXPECT_LT(rms.at("manifold pressure"), 2.5);
  EXPECT_LT(rms.at("engine speed"), 0.5);

  // Open loop on the measured throttle: the throttle is an input, not compared.
  std::filesystem::remove_all(dir + "_throttle");
  const auto t = RunMvemcal("validate --params " + kParams + " --data " + kRoot +
                                "/datasets/reference-engine/drive_cycle.csv --replay throttle "
                                "--out " + dir + "_throttle",
                            "validate_replay_throttle");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  // Open loop the speed integrates the torque balance against the measured load: it stays
  // within 2 % RMS (measured 0.8 %), Pm within 2.5 %.
  const std::map<std::string, double> open = rms_of(dir + "_throttle/transient.csv");
  EXPECT_EQ(open.count("throttle angle"), 0u);
  EXPECT_LT(open.at("engine speed"), 2.0);
  EXPECT_LT(open.at("manifold pressure"), 2.5);
}

// A run that lacks what the replay needs exits 2, names the file and the column, and writes
// nothing.
TEST(SimulateCli, ReplayWithoutAColumnItNeedsExitsTwoAndWritesNothing) {
  const std::string run = WriteText("replay_no_load.csv",
                                    "time[s],engine_speed[rpm],throttle_angle[deg]\n"
                                    "0,2000,12\n0.1,2000,12\n0.2,2000,12\n");
  struct Case {
    std::string file, args, column;
  };
  const std::string no_angle = WriteText("replay_no_angle.csv",
                                         "time[s],engine_speed[rpm],load_power[kW]\n"
                                         "0,2000,5\n0.1,2000,5\n0.2,2000,5\n");
  const Case cases[] = {{run, "", "'load_power'"},
                        {run, "--replay throttle", "'load_power'"},
                        {no_angle, "--replay throttle", "'throttle_angle'"}};
  for (const Case& c : cases) {
    const std::string dir = ::testing::TempDir() + "/replay_should_not_exist";
    std::filesystem::remove_all(dir);
    const auto r = RunMvemcal(
        "validate --params " + kParams + " --data " + c.file + " " + c.args + " --out " + dir,
        "replay_bad");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(std::filesystem::path(c.file).filename().string()), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.column), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir)) << c.args;
  }
  const std::string no_time = WriteText("replay_no_time.csv",
                                        "engine_speed[rpm],load_power[kW]\n2000,5\n2000,5\n");
  const std::string nowhere = ::testing::TempDir() + "/replay_should_not_exist";
  std::filesystem::remove_all(nowhere);
  const auto r = RunMvemcal(
      "validate --params " + kParams + " --data " + no_time + " --out " + nowhere,
      "replay_bad_time");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("'time'"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(nowhere));
}

TEST(SimulateCli, BadScenarioOrOptionExitsTwoAndWritesNothing) {
  const std::string out = ::testing::TempDir() + "/sim_cli_should_not_exist.csv";
  std::remove(out.c_str());
  struct Case {
    std::string args, message;
  };
  const std::string bad_stepper = WriteText("sim_cli_bad_stepper.json", R"({"stepper": "euler"})");
  const std::string bad_key = WriteText("sim_cli_bad_key.json", R"({"end_tiem": "3 s"})");
  const std::string bad_unit = WriteText("sim_cli_bad_unit.json", R"({"end_time": "3 kg"})");
  // Out of their physical range, or asking for unbounded work (each ran or allocated before).
  const std::string lean = WriteText("sim_cli_lambda.json", R"({"lambda": -1})");
  const std::string egr = WriteText("sim_cli_egr.json", R"({"egr_flow": "-2 g/s"})");
  const std::string long_run = WriteText("sim_cli_long.json", R"({"end_time": "1e9 s"})");
  const std::string dense = WriteText("sim_cli_dense.json", R"({"output_interval": 1e-300})");
  // Values of the wrong JSON type (the fuzzer's finding: a name given as an array).
  const std::string array_name = WriteText("sim_cli_array_name.json", R"({"name": [{"at": 1}]})");
  const std::string number_cases = WriteText("sim_cli_number_cases.json", R"({"cases": [1]})");
  const std::string speed_number = WriteText("sim_cli_speed_number.json", R"({"speed": [1]})");
  // A parameter set with a value of the wrong JSON type (exit 1 "internal error" before).
  std::string params = ReadFile(kParams);
  params.replace(params.find("\"name\": \"M_thr\""), std::string("\"name\": \"M_thr\"").size(),
                 "\"name\": 5");
  const std::string typed = WriteText("sim_cli_typed_params.json", params);
  const Case cases[] = {
      {"--scenario " + lean, "\"lambda\": expected 0.5 to 2"},
      {"--scenario " + egr, "\"egr_flow\": expected a flow of at least 0"},
      {"--scenario " + long_run, "\"end_time\": expected at most 100000 s (the limit)"},
      {"--scenario " + dense, "\"output_interval\": expected at most 1e+07 samples"},
      {"--scenario " + bad_stepper, "\"stepper\": expected \"rosenbrock4\" or \"dopri5\""},
      {"--scenario " + array_name, "a value of the wrong JSON type"},
      {"--scenario " + number_cases, "\"cases\": every case is an object"},
      {"--scenario " + speed_number, "a value of the wrong JSON type"},
      {"--scenario " + bad_key, "unknown key \"end_tiem\""},
      {"--scenario " + bad_unit, "end_time"},
      {"--stepper euler", "--stepper: expected rosenbrock4 or dopri5"},
      {"--tolerance 2", "--tolerance"},
  };
  {
    const auto r = RunMvemcal("simulate --params " + typed + " --out " + out, "sim_bad_typed");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("slots.throttle: a value of the wrong type"), std::string::npos) << r.err;
    EXPECT_FALSE(FileExists(out));
  }
  for (const Case& c : cases) {
    const auto r =
        RunMvemcal("simulate --params " + kParams + " " + c.args + " --out " + out, "sim_bad");
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(FileExists(out)) << c.args;
  }
  // The file is named in the error.
  const auto r =
      RunMvemcal("simulate --params " + kParams + " --scenario " + bad_stepper + " --out " + out,
                 "sim_bad_name");
  EXPECT_NE(r.err.find("sim_cli_bad_stepper.json"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace mvemcal
