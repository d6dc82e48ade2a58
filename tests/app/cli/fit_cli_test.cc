// `mvemcal fit custom`: a NIST problem end to end (certified values, JSON contract with
// provenance), and bad usage or bad input exiting 2 with the place and no output file.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "common/test_util.h"

namespace mvemcal {
namespace {

using mvemcal::testing::FileExists;
using mvemcal::testing::ReadFile;
using mvemcal::testing::RunMvemcal;

// NIST Misra1a (tests/fitters/nist/Misra1a.dat), as a CSV.
std::string MisraCsv() {
  const std::string path = ::testing::TempDir() + "/fit_cli_misra1a.csv";
  std::ofstream out(path);
  out << "y,x\n10.07,77.6\n14.73,114.9\n17.94,141.1\n23.93,190.8\n29.61,239.9\n35.18,289.0\n"
         "40.02,332.8\n44.82,378.4\n50.76,434.8\n55.05,477.3\n61.01,536.8\n66.40,593.1\n"
         "75.47,689.1\n81.78,760.0\n";
  return path;
}

TEST(FitCli, CustomFitMatchesCertifiedValuesAndWritesTheContract) {
  const std::string out = ::testing::TempDir() + "/fit_cli_misra1a.json";
  std::remove(out.c_str());
  const auto r =
      RunMvemcal("fit custom --data " + MisraCsv() +
                     " --expr \"y = b1*(1-exp[-b2*x])\" --start b1=500,b2=1e-4 --out " + out,
                 "fit_ok");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("converged"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  // Certified: b1 = 2.3894212918E+02 (sd 2.7070075241E+00), b2 = 5.5015643181E-04.
  EXPECT_NEAR(j["parameters"][0]["value"].get<double>(), 238.94212918, 1e-6);
  EXPECT_NEAR(j["parameters"][0]["std_error"].get<double>(), 2.7070075241, 1e-7);
  EXPECT_NEAR(j["parameters"][1]["value"].get<double>(), 5.5015643181e-4, 1e-12);
  EXPECT_NEAR(j["statistics"]["rss"].get<double>(), 1.2455138894e-01, 1e-9);
  EXPECT_EQ(j["statistics"]["n"], 14);
  EXPECT_EQ(j["parameters"][0]["ci95"].size(), 2u);
  EXPECT_EQ(j["provenance"]["inputs"][0]["sha256"].get<std::string>().size(), 64u);
  EXPECT_NE(j["provenance"]["command_line"].get<std::string>().find("fit custom"),
            std::string::npos);
  EXPECT_TRUE(j["converged"].get<bool>());
}

// A fit stopped by its iteration limit (Misra1a from the NIST start needs more than 3) is
// written and shown whole, and exits 3: a result, not to be trusted.
TEST(FitCli, UnconvergedFitIsWrittenAndExitsThree) {
  const std::string out = ::testing::TempDir() + "/fit_cli_unconverged.json";
  std::remove(out.c_str());
  const auto r = RunMvemcal("fit custom --data " + MisraCsv() +
                                " --expr \"y = b1*(1-exp[-b2*x])\" --start b1=500,b2=1e-4 "
                                "--max-iterations 3 --out " + out,
                            "fit_unconverged");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("not to be trusted: the custom fit did not converge"), std::string::npos)
      << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  EXPECT_FALSE(j["converged"].get<bool>());
}

TEST(FitCli, BadInputExitsTwoWithPlaceAndWritesNothing) {
  const std::string out = ::testing::TempDir() + "/fit_cli_should_not_exist.json";
  const std::string data = MisraCsv();
  struct Case {
    std::string args;
    std::string message;
  };
  const Case cases[] = {
      {"--expr \"y = b1*(1-exp(-b2*x)\" --start b1=500,b2=1e-4", "--expr:1:21: expected ')'"},
      {"--expr \"y = b1*(1-exp(-b2*z))\" --start b1=500,b2=1e-4", "'z' is neither a parameter"},
      {"--expr \"y = b1*(1-exp(-b2*x))\" --start b1=500", "'b2' is neither a parameter"},
      {"--expr \"y = b1*(1-exp(-b2*x))\" --start b1=500,b2=abc", "not a finite number"},
      {"--expr \"y = b1*(1-exp(-b2*x))\" --start b1=500,b2=1e-4 --fix b3=1",
       "b3 is not a parameter"},
      {"--expr \"y = b1*(1-exp(-b2*x))\" --start b1=500,b2=1e-4 --loss bogus",
       "unknown loss 'bogus'"},
      {"--expr \"b1*(1-exp(-b2*x))\" --start b1=500,b2=1e-4", "expected 'response = model'"},
      // Not finite at the start (these wrote FIT.json with a NaN objective): the first row
      // where it is not, by its line (x = 114.9 on line 3 is the first above 100).
      {"--expr \"y = b1/0\" --start b1=1", "misra1a.csv:2: 'y = b1/0' is not finite on this row"},
      {"--expr \"y = log(b1 - x)\" --start b1=100", "misra1a.csv:3: 'y = log(b1 - x)' is not finite"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    std::remove(out.c_str());
    const auto r =
        RunMvemcal("fit custom --data " + data + " " + c.args + " --out " + out, "fit_bad");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(FileExists(out));
  }
  const auto missing =
      RunMvemcal("fit custom --data /nonexistent.csv --expr \"y = a*x\" --start a=1 --out " + out,
                 "fit_missing");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_FALSE(FileExists(out));
}

// Repeated rows determine fewer combinations than there are parameters. Two rows for two
// parameters leave no residual variance, and three copies of one row are one distinct point
// for two parameters: both bad input (exit 2, nothing written).
TEST(FitCli, RepeatedRowsAreNoFitToTrust) {
  const std::string out = ::testing::TempDir() + "/fit_cli_repeated.json";
  const std::string two = ::testing::TempDir() + "/fit_cli_two_rows.csv";
  const std::string three = ::testing::TempDir() + "/fit_cli_three_rows.csv";
  std::ofstream(two) << "x,y\n1,2\n1,2\n";
  std::ofstream(three) << "x,y\n1,2\n1,2\n1,2\n";
  const std::string model = " --expr \"y = a + b*x\" --start a=1,b=1 --out " + out;
  std::remove(out.c_str());
  const auto r2 = RunMvemcal("fit custom --data " + two + model, "fit_two_rows");
  EXPECT_EQ(r2.exit_code, 2) << r2.err;
  EXPECT_NE(r2.err.find("2 observations for 2 free parameters"), std::string::npos) << r2.err;
  EXPECT_FALSE(FileExists(out));
  const auto r3 = RunMvemcal("fit custom --data " + three + model, "fit_three_rows");
  EXPECT_EQ(r3.exit_code, 2) << r3.err;
  EXPECT_NE(r3.err.find("3 observations, 1 distinct"), std::string::npos) << r3.err;
  EXPECT_FALSE(FileExists(out));
}

TEST(FitCli, ThrottleOnTheBundledSweep) {
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string out = ::testing::TempDir() + "/fit_cli_throttle.json";
  std::remove(out.c_str());
  const auto r =
      RunMvemcal("fit throttle --engine " + dataset + "/engine.json --data " + dataset +
                     "/throttle_sweep.csv --form g.hendricks_cos2*f.isentropic --out " + out,
                 "fit_throttle");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(j["slot"], "throttle");
  EXPECT_EQ(j["form"], "g.hendricks_cos2*f.isentropic");
  EXPECT_EQ(j["parameters"][0]["name"], "M_thr");
  EXPECT_EQ(j["parameters"][0]["unit"], "kg/s");
  EXPECT_TRUE(j["converged"].get<bool>());
  // The foreign-named twin through its column map gives the same fit.
  const std::string out2 = ::testing::TempDir() + "/fit_cli_throttle_liu.json";
  const auto r2 = RunMvemcal(
      "fit throttle --engine " + dataset + "/engine.json --data " + dataset +
          "/throttle_sweep_liu.csv --columns " + dataset +
          "/throttle_sweep_liu.columns.json --form g.hendricks_cos2*f.isentropic --out " + out2,
      "fit_throttle_liu");
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const nlohmann::json j2 = nlohmann::json::parse(ReadFile(out2));
  EXPECT_NEAR(j2["parameters"][0]["value"].get<double>(), j["parameters"][0]["value"].get<double>(),
              1e-6 * j["parameters"][0]["value"].get<double>());
  // Bad usage: an unknown form, a log without air flow.
  std::remove(out.c_str());
  const auto bad =
      RunMvemcal("fit throttle --engine " + dataset + "/engine.json --data " + dataset +
                     "/throttle_sweep.csv --form g.bogus*f.isentropic --out " + out,
                 "fit_throttle_bad");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("unknown throttle_angle form 'g.bogus'"), std::string::npos) << bad.err;
  const auto missing = RunMvemcal("fit throttle --engine " + dataset + "/engine.json --data " +
                                      dataset + "/load_curve.csv --out " + out,
                                  "fit_throttle_missing");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("missing required column 'air_mass_flow' for the throttle fit"),
            std::string::npos)
      << missing.err;
  EXPECT_FALSE(FileExists(out));
}

// One air-flow cell of 0 (a sensor dropout) at Pm/P0 = 0.85 in the bundled sweep: under
// relative weights it drove M_thr from +0.085 to -7.3 kg/s with exit 0. It is exit 2 naming
// the line, nothing is written, and --exclude of that line gives the fit without the point,
// whose M_thr is within 2 % of the whole sweep's.
TEST(FitCli, AFlowDropoutIsNamedNotFitted) {
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string dropout = ::testing::TempDir() + "/fit_cli_dropout.csv";
  {
    std::ifstream in(dataset + "/throttle_sweep.csv");
    std::ofstream out(dropout);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      // Line 283: 4501.88 rpm, 34 deg, 84.733 kPa, 73.75035 g/s.
      if (n == 283) {
        const size_t at = line.find(",73.75035,");
        ASSERT_NE(at, std::string::npos) << line;
        line.replace(at, 10, ",0,");
      }
      out << line << '\n';
    }
  }
  const std::string base = "fit throttle --engine " + dataset + "/engine.json --data ";
  const std::string out = ::testing::TempDir() + "/fit_cli_dropout.json";
  std::remove(out.c_str());
  const auto bad = RunMvemcal(base + dropout + " --out " + out, "dropout");
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("fit_cli_dropout.csv:283: air_mass_flow is 0 g/s at Pm/P0 = 0.848"),
            std::string::npos)
      << bad.err;
  EXPECT_NE(bad.err.find("--exclude " + dropout + ":283"), std::string::npos) << bad.err;
  EXPECT_FALSE(FileExists(out));

  const std::string whole = ::testing::TempDir() + "/fit_cli_whole.json";
  ASSERT_EQ(RunMvemcal(base + dataset + "/throttle_sweep.csv --out " + whole, "whole").exit_code, 0);
  const auto excluded = RunMvemcal(base + dropout + " --exclude " + dropout + ":283 --out " + out,
                                   "dropout_excluded");
  ASSERT_EQ(excluded.exit_code, 0) << excluded.err;
  const double m_whole = nlohmann::json::parse(ReadFile(whole))["parameters"][0]["value"];
  const double m_excluded = nlohmann::json::parse(ReadFile(out))["parameters"][0]["value"];
  EXPECT_GT(m_excluded, 0.0);
  EXPECT_NEAR(m_excluded, m_whole, 0.02 * m_whole);
}

// A remark typed into an extra field of one row: strict, the fit stops there and
// names the --relax that reads past it; relaxed, the fit equals the clean log's, and FIT.json
// says which row was relaxed.
TEST(FitCli, ARelaxedCheckFitsAsTheCleanLogAndIsRecorded) {
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string remark = ::testing::TempDir() + "/fit_cli_remark.csv";
  {
    std::ifstream in(dataset + "/throttle_sweep.csv");
    std::ofstream out(remark);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) out << line << (n == 283 ? ",valve ok" : "") << '\n';
  }
  const std::string base = "fit throttle --engine " + dataset + "/engine.json --data ";
  const std::string out = ::testing::TempDir() + "/fit_cli_remark.json";
  std::remove(out.c_str());
  const auto strict = RunMvemcal(base + remark + " --out " + out, "remark");
  EXPECT_EQ(strict.exit_code, 2) << strict.err;
  EXPECT_NE(strict.err.find("fit_cli_remark.csv:283:"), std::string::npos) << strict.err;
  EXPECT_NE(strict.err.find("--relax extra-fields"), std::string::npos) << strict.err;
  EXPECT_FALSE(FileExists(out));
  EXPECT_EQ(RunMvemcal(base + remark + " --relax extra-feilds --out " + out, "remark_bogus")
                .exit_code,
            2);
  EXPECT_FALSE(FileExists(out));

  const std::string clean = ::testing::TempDir() + "/fit_cli_clean.json";
  ASSERT_EQ(RunMvemcal(base + dataset + "/throttle_sweep.csv --out " + clean, "clean").exit_code, 0);
  const auto relaxed = RunMvemcal(base + remark + " --relax extra-fields --out " + out, "relaxed");
  ASSERT_EQ(relaxed.exit_code, 0) << relaxed.err;
  const nlohmann::json fit = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(fit["parameters"], nlohmann::json::parse(ReadFile(clean))["parameters"]);
  bool recorded = false;
  for (const auto& w : fit["warnings"]) {
    const std::string text = w.get<std::string>();
    recorded = recorded || (text.find("fit_cli_remark.csv: 1 row relaxed by extra-fields") == 0 &&
                            text.find("fit_cli_remark.csv:283:") != std::string::npos);
  }
  EXPECT_TRUE(recorded) << fit["warnings"].dump(1);
}

// --exclude leaves a point out exactly as deleting its row from the log does; a second
// --exclude-flagged fit refits once without what the first fit flagged, and FIT.json lists
// both the user's and the flagged exclusions. An item that names no point exits 2.
TEST(FitCli, ExcludeEqualsDeletingTheRowsAndIsRecorded) {
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string sweep = dataset + "/throttle_sweep.csv";
  const std::string trimmed = ::testing::TempDir() + "/fit_cli_trimmed_sweep.csv";
  {
    std::ifstream in(sweep);
    std::ofstream out(trimmed);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (n != 207) out << line << '\n';  // data row 204, a planted +8 % outlier
    }
  }
  // One given cut: the exclusions are the subject (the choice of the cut is pressure_cut_test's).
  const std::string base = "fit throttle --form g.poly3*f.hendricks --max-pressure-ratio 0.98 --engine " + dataset +
                           "/engine.json --data ";
  const std::string a = ::testing::TempDir() + "/fit_cli_excluded.json";
  const std::string b = ::testing::TempDir() + "/fit_cli_trimmed.json";
  ASSERT_EQ(RunMvemcal(base + sweep + " --exclude throttle_sweep.csv:207 --out " + a, "ex_a")
                .exit_code,
            0);
  ASSERT_EQ(RunMvemcal(base + trimmed + " --out " + b, "ex_b").exit_code, 0);
  const nlohmann::json ja = nlohmann::json::parse(ReadFile(a));
  const nlohmann::json jb = nlohmann::json::parse(ReadFile(b));
  for (size_t p = 0; p < ja["parameters"].size(); ++p) {
    const double va = ja["parameters"][p]["value"].get<double>();
    EXPECT_NEAR(va, jb["parameters"][p]["value"].get<double>(), 1e-7 * std::max(1.0, std::abs(va)));
  }
  EXPECT_EQ(ja["statistics"]["n"], jb["statistics"]["n"]);
  ASSERT_EQ(ja["excluded"].size(), 1u);
  EXPECT_EQ(ja["excluded"][0]["where"], sweep + ":207");
  EXPECT_EQ(ja["excluded"][0]["reason"], "--exclude");

  const std::string c = ::testing::TempDir() + "/fit_cli_flagged.json";
  const auto flagged = RunMvemcal(base + sweep + " --exclude-flagged --out " + c, "ex_c");
  ASSERT_EQ(flagged.exit_code, 0) << flagged.err;
  const nlohmann::json jc = nlohmann::json::parse(ReadFile(c));
  ASSERT_GE(jc["excluded"].size(), 1u);
  EXPECT_EQ(jc["excluded"][0]["where"], sweep + ":207");
  EXPECT_EQ(jc["excluded"][0]["reason"].get<std::string>().rfind("flagged: studentized", 0), 0u);
  EXPECT_EQ(jc["statistics"]["n"].get<int>() + static_cast<int>(jc["excluded"].size()),
            nlohmann::json::parse(ReadFile(b))["statistics"]["n"].get<int>() + 1);

  std::remove(a.c_str());
  for (const char* item : {"999", "throttle_sweep.csv:12-10", "x7"}) {
    const auto bad = RunMvemcal(base + sweep + " --exclude " + item + " --out " + a, "ex_bad");
    EXPECT_EQ(bad.exit_code, 2) << item;
    EXPECT_NE(bad.err.find("--exclude: '" + std::string(item) + "'"), std::string::npos) << bad.err;
    EXPECT_FALSE(FileExists(a));
  }
}

// The steady-state options that `inspect` shows windows with are the ones a fit takes its
// points with: the bundled map holds each point 12 s, and windows of 11.5 s or more are found
// in only some of the holds (after the ramp and the smoothing), so the points `inspect`
// writes and those the ve fit counts fall together, below the default's.
TEST(FitCli, FitsTakeTheSteadyWindowsInspectShows) {
  const std::string d = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string log = d + "/speed_load_map.csv", engine = d + "/engine.json";
  const std::string points = ::testing::TempDir() + "/fit_cli_steady_points.csv";
  const std::string out = ::testing::TempDir() + "/fit_cli_steady_ve.json";
  auto fitted_points = [&](const std::string& flags) {
    const auto fit = RunMvemcal(
        "fit ve --engine " + engine + " --data " + log + " --out " + out + " " + flags, "fit_ve");
    EXPECT_EQ(fit.exit_code, 0) << fit.err;
    return nlohmann::json::parse(ReadFile(out))["statistics"]["n"].get<int>();
  };
  auto inspected_points = [&](const std::string& flags) {
    const auto inspect = RunMvemcal(
        "inspect " + log + " --engine " + engine + " --points-out " + points + " " + flags,
        "inspect_steady");
    EXPECT_EQ(inspect.exit_code, 0) << inspect.err;
    const std::string text = ReadFile(points);
    return static_cast<int>(std::count(text.begin(), text.end(), '\n')) - 1;  // the header
  };
  const int all = fitted_points("");
  const int long_holds = fitted_points("--min-duration 11.5");
  EXPECT_EQ(inspected_points(""), all);
  EXPECT_EQ(inspected_points("--min-duration 11.5"), long_holds);
  EXPECT_GT(long_holds, 0);
  EXPECT_LT(long_holds, all);
  const auto bad = RunMvemcal("fit ve --engine " + engine + " --data " + log + " --out " + out +
                                  " --smoothing -1",
                              "fit_ve_bad_steady");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--smoothing: '-1': expected a finite number in [0, 600]"),
            std::string::npos)
      << bad.err;
}

TEST(FitCli, SlotFitsOnTheBundledEngine) {
  const std::string d = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string out = ::testing::TempDir() + "/fit_cli_slot.json";
  std::remove(out.c_str());
  const auto load = RunMvemcal(
      "fit load --engine " + d + "/engine.json --data " + d + "/load_curve.csv --out " + out,
      "fit_load");
  ASSERT_EQ(load.exit_code, 0) << load.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(j["slot"], "load");
  EXPECT_NEAR(j["parameters"][0]["value"].get<double>(), 0.42, 0.002);  // truth.json p6
  const auto losses = RunMvemcal(
      "fit losses --engine " + d + "/engine.json --data " + d + "/motoring.csv --out " + out,
      "fit_losses");
  EXPECT_EQ(losses.exit_code, 0) << losses.err;
  // The default pumping form has the physics' sign (gas exchange with back pressure).
  EXPECT_NE(losses.out.find("friction.hendricks+pumping.gas_exchange"), std::string::npos);
  std::remove(out.c_str());
  const auto bad = RunMvemcal(
      "fit ve --engine " + d + "/engine.json --data " + d + "/load_curve.csv --out " + out,
      "fit_ve_bad");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("missing required column 'air_mass_flow' for the ve fit"),
            std::string::npos)
      << bad.err;
  EXPECT_FALSE(FileExists(out));
}

TEST(FitCli, FitAllWritesTheParameterSet) {
  const std::string d = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string out = ::testing::TempDir() + "/fit_cli_params.json";
  std::remove(out.c_str());
  const auto r = RunMvemcal("fit all --dataset " + d + " --out " + out, "fit_all");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  // The losses travel with the thermal fit (fitted with eta_i in one problem).
  for (const char* slot : {"throttle", "ve", "thermal", "load", "spark", "manifold", "rotational"}) {
    ASSERT_TRUE(j["slots"].contains(slot)) << slot;
    EXPECT_TRUE(j["slots"][slot]["converged"].get<bool>()) << slot;
  }
  EXPECT_NE(j["slots"]["thermal"]["form"].get<std::string>().find("-pumping."), std::string::npos);
  // fit all and run run one orchestrator: the same forms as the committed report's.
  const nlohmann::json committed = nlohmann::json::parse(
      ReadFile(std::string(MVEMCAL_TEST_DATA_DIR) + "/../reports/reference-engine/parameters.json"));
  for (const auto& [slot, fit] : committed["slots"].items()) {
    EXPECT_EQ(j["slots"][slot]["form"], fit["form"]) << slot;
  }
  EXPECT_EQ(j["engine"]["cylinders"], 4);
  // The manifold volume from the throttle steps, near the truth (4 L, truth.json).
  EXPECT_NEAR(j["slots"]["manifold"]["parameters"][0]["value"].get<double>(), 0.004, 0.0002);
  EXPECT_EQ(RunMvemcal("fit all --dataset /nonexistent --out " + out, "fit_all_bad").exit_code, 2);
}

TEST(FitCli, FrictionAndPumpingFitMotoringLogsOnly) {
  const std::string d = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string out = ::testing::TempDir() + "/fit_cli_friction.json";
  std::remove(out.c_str());
  const auto r = RunMvemcal("fit friction --engine " + d + "/engine.json --data " + d +
                                "/motoring.csv --form friction.hendricks --out " + out,
                            "fit_friction");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(j["form"], "friction.hendricks+pumping.gas_exchange");
  EXPECT_TRUE(j["converged"].get<bool>());
  // A fired log is refused with exit 2 and nothing written.
  const std::string bad = ::testing::TempDir() + "/fit_cli_pumping_bad.json";
  std::remove(bad.c_str());
  const auto fired = RunMvemcal(
      "fit pumping --engine " + d + "/engine.json --data " + d + "/speed_load_map.csv --out " + bad,
      "fit_pumping_fired");
  EXPECT_EQ(fired.exit_code, 2);
  EXPECT_NE(fired.err.find("motoring (fuel cut) logs"), std::string::npos) << fired.err;
  EXPECT_FALSE(FileExists(bad));
}

TEST(FitCli, PressureSlotFitsAnFWithItsG) {
  const std::string d = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string out = ::testing::TempDir() + "/fit_cli_pressure.json";
  std::remove(out.c_str());
  const auto r = RunMvemcal("fit pressure --engine " + d + "/engine.json --data " + d +
                                "/throttle_sweep.csv --form f.hendricks --g g.poly3 --out " + out,
                            "fit_pressure");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(j["slot"], "pressure");
  EXPECT_EQ(j["form"], "g.poly3*f.hendricks");
  bool has_p1 = false;
  for (const auto& p : j["parameters"]) has_p1 = has_p1 || p["name"] == "p1";
  EXPECT_TRUE(has_p1);
  const auto bad = RunMvemcal("fit pressure --engine " + d + "/engine.json --data " + d +
                                  "/throttle_sweep.csv --form g.poly3 --out " + out + ".bad",
                              "fit_pressure_bad");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_FALSE(FileExists(out + ".bad"));
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

const std::string kBundled = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

// `fit ve --expr` and `fit friction --expr` on the bundled logs: the user form is fitted and
// written with its text as the form id; the friction expression written as friction.hendricks
// gives that form's values. Misuse exits 2 and writes nothing.
TEST(FitCli, EngineSlotsTakeUserExpressions) {
  const std::string out = ::testing::TempDir() + "/fit_cli_ve_expr.json";
  std::remove(out.c_str());
  const auto r = RunMvemcal("fit ve --engine " + kBundled + "/engine.json --data " + kBundled +
                                "/speed_load_map.csv --expr \"eta_v = e0 + e1*n + e2*pm\" "
                                "--start e0=0.8 --out " +
                                out,
                            "fit_ve_expr");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(j["form"].get<std::string>(), "expr{eta_v = e0 + e1*n + e2*pm}");
  EXPECT_EQ(j["parameters"].size(), 3u);
  EXPECT_TRUE(j["converged"].get<bool>());

  const std::string a = ::testing::TempDir() + "/fit_cli_friction_expr.json";
  const std::string b = ::testing::TempDir() + "/fit_cli_friction_form.json";
  const std::string data =
      " --engine " + kBundled + "/engine.json --data " + kBundled + "/motoring.csv --out ";
  ASSERT_EQ(RunMvemcal("fit friction --expr "
                       "\"friction_power = n_krpm*(f0 + n_krpm*(f1 + n_krpm*f2))\"" +
                           data + a,
                       "fit_fr_expr")
                .exit_code,
            0);
  ASSERT_EQ(
      RunMvemcal("fit friction --form friction.hendricks" + data + b, "fit_fr_form").exit_code, 0);
  const nlohmann::json ja = nlohmann::json::parse(ReadFile(a));
  const nlohmann::json jb = nlohmann::json::parse(ReadFile(b));
  ASSERT_EQ(ja["parameters"].size(), jb["parameters"].size());
  for (size_t k = 0; k < ja["parameters"].size(); ++k) {
    const double va = ja["parameters"][k]["value"].get<double>();
    const double vb = jb["parameters"][k]["value"].get<double>();
    EXPECT_NEAR(va, vb, 1e-6 * std::abs(vb)) << k;
  }

  const std::string bad = ::testing::TempDir() + "/fit_cli_expr_should_not_exist.json";
  std::remove(bad.c_str());
  const std::string ve = " --engine " + kBundled + "/engine.json --data " + kBundled +
                         "/speed_load_map.csv --out " + bad;
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"fit ve --form ve.hendricks_linear --expr \"eta_v = a*n\"" + ve, "give one"},
      {"fit ve --expr \"eta_i = a*n\"" + ve, "the ve fit takes no thermal form"},
      {"fit ve --expr \"y = a*n\"" + ve, "must assign eta_v"},
      {"fit ve --expr \"eta_v = a*n\" --start b=2" + ve, "--start: b is not a parameter"},
  };
  for (const Case& c : cases) {
    const auto rr = RunMvemcal(c.args, "fit_expr_bad");
    EXPECT_EQ(rr.exit_code, 2) << c.args << "\n" << rr.err;
    EXPECT_NE(rr.err.find(c.message), std::string::npos) << c.args << "\n" << rr.err;
    EXPECT_FALSE(FileExists(bad)) << c.args;
  }
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// `fit fuel_film` on a tip-in log written as a CSV (throttle 10 -> 30 deg at 2 s, air lagging
// by 0.15 s, lambda from Aquino's film with f1 3e6 s, f2 0.0473 1/K at 320 K, f3 60 deg, f4
// -0.05, away from the defaults; Euler at 0.1 ms, logged at 100 Hz, no noise): f3 and f4 come
// back within 1 %, f2 is
// held and said so; a log without lambda exits 2 naming the file.
TEST(FitCli, FuelFilmFromATipInLog) {
  const double afr = 14.67, tau = 3e6 * std::exp(-0.0473 * 320.0);
  auto angle = [](double t) { return t < 2.0 ? 10.0 : t < 2.1 ? 10.0 + 200.0 * (t - 2.0) : 30.0; };
  auto target = [&](double t) { return 0.005 + 0.0008 * (angle(t) - 10.0); };
  double air = target(0.0);
  double film = (10.0 / 60.0 - 0.05) * tau * air / afr;
  std::string csv =
      "time[s],air_mass_flow[kg/s],fuel_mass_flow[kg/s],lambda[-],throttle_angle[deg],"
      "manifold_temperature[K]\n";
  std::string no_lambda = "time[s],air_mass_flow[kg/s],fuel_mass_flow[kg/s]\n";
  const double h = 1e-4;
  for (int i = 0; i <= 80000; ++i) {
    const double t = i * h;
    const double wall = angle(t) / 60.0 - 0.05;
    if (i % 100 == 0) {
      const double fi = air / afr, fc = (1.0 - wall) * fi + film / tau;
      csv += fmt::format("{:.2f},{:.9g},{:.9g},{:.9g},{:.6g},320\n", t, air, fi, air / (fc * afr),
                         angle(t));
      no_lambda += fmt::format("{:.2f},{:.9g},{:.9g}\n", t, air, fi);
    }
    const double dfilm = wall * air / afr - film / tau;
    air += h * (target(t) - air) / 0.15;
    film += h * dfilm;
  }
  const std::string data = ::testing::TempDir() + "/fit_cli_tipin.csv";
  std::ofstream(data) << csv;
  const std::string out = ::testing::TempDir() + "/fit_cli_film.json";
  std::remove(out.c_str());
  const std::string report = ::testing::TempDir() + "/fit_cli_film_report";
  std::filesystem::remove_all(report);
  const auto r = RunMvemcal("fit fuel_film --engine " + kBundled + "/engine.json --data " + data +
                                " --out " + out + " --report " + report,
                            "fit_film");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // --report: lambda measured against the film model's over the log.
  EXPECT_NE(ReadFile(report + "/index.html").find("fuel_film: measured against predicted"),
            std::string::npos);
  EXPECT_NE(r.out.find("f2 held"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(j["slot"].get<std::string>(), "fuel_film");
  double f3 = 0.0, f4 = 0.0;
  for (const auto& p : j["parameters"]) {
    if (p["name"] == "f3") f3 = p["value"].get<double>();
    if (p["name"] == "f4") f4 = p["value"].get<double>();
  }
  EXPECT_NEAR(f3, 60.0, 0.6);
  EXPECT_NEAR(f4, -0.05, 2e-3);

  const std::string bad = ::testing::TempDir() + "/fit_cli_tipin_no_lambda.csv";
  std::ofstream(bad) << no_lambda;
  const std::string bad_out = ::testing::TempDir() + "/fit_cli_film_should_not_exist.json";
  std::remove(bad_out.c_str());
  const auto rb = RunMvemcal(
      "fit fuel_film --engine " + kBundled + "/engine.json --data " + bad + " --out " + bad_out,
      "fit_film_bad");
  EXPECT_EQ(rb.exit_code, 2) << rb.err;
  EXPECT_NE(rb.err.find("fit_cli_tipin_no_lambda.csv"), std::string::npos) << rb.err;
  EXPECT_NE(rb.err.find("lambda"), std::string::npos) << rb.err;
  EXPECT_FALSE(FileExists(bad_out));
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// Occurrences of `what` in `text`.
size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(FitCli, ReportWritesTheFitsDiagnosticsAndBands) {
  // `fit ... --report DIR`: one page with the parameter table, the diagnostics of every fitted
  // point (the throttle's at its chosen cut, not all 336 sweep points) and the bands; the
  // report's FIT.json is the --out one. Pointed at a directory that is not a report, it exits
  // 2 and writes nothing, --out included.
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string base = "--engine " + dataset + "/engine.json --data " + dataset;
  struct Case {
    std::string args, slot, tag;
    size_t figures;  // diagnostics 4 + bands
  };
  for (const Case& c : {Case{"fit throttle " + base + "/throttle_sweep.csv --form g.poly3*f.hendricks",
                             "throttle", "report_throttle", 6},
                        Case{"fit ve " + base + "/speed_load_map.csv --form ve.map", "ve",
                             "report_ve", 6}}) {
    const std::string dir = ::testing::TempDir() + "/fit_cli_" + c.tag;
    const std::string out = dir + ".json";
    std::filesystem::remove_all(dir);
    const auto r = RunMvemcal(c.args + " --out " + out + " --report " + dir, c.tag);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json fit = nlohmann::json::parse(ReadFile(out));
    EXPECT_EQ(nlohmann::json::parse(ReadFile(dir + "/FIT.json"))["parameters"], fit["parameters"]);
    const std::string html = ReadFile(dir + "/index.html");
    EXPECT_EQ(Count(html, "<svg"), c.figures) << c.slot;
    EXPECT_NE(html.find("95 % confidence"), std::string::npos);
    EXPECT_NE(html.find(fit["parameters"][0]["name"].get<std::string>()), std::string::npos);
    const std::string points = ReadFile(dir + "/points_" + c.slot + ".csv");
    EXPECT_EQ(Count(points, "\n"), fit["statistics"]["n"].get<size_t>() + 1) << c.slot;
  }
  // The dynamic fits: measured against the model integrated over the logs, at every sample.
  const std::string params =
      std::string(MVEMCAL_TEST_DATA_DIR) + "/../reports/reference-engine/parameters.json";
  for (const auto& [args, slot] :
       {std::pair<std::string, std::string>{"fit rotational " + base + "/load_steps.csv",
                                            "rotational"},
        {"fit manifold --params " + params + " --data " + dataset + "/throttle_steps.csv",
         "manifold"}}) {
    const std::string dir = ::testing::TempDir() + "/fit_cli_report_" + slot;
    std::filesystem::remove_all(dir);
    const auto r = RunMvemcal(args + " --out " + dir + ".json --report " + dir, "report_" + slot);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string html = ReadFile(dir + "/index.html");
    EXPECT_EQ(Count(html, "<svg"), 3u) << slot;  // measured, residuals, against time
    EXPECT_NE(html.find(slot + ": measured against predicted"), std::string::npos) << slot;
  }
  // fit custom: NIST Misra1a's 14 rows, each in the points table.
  {
    const std::string dir = ::testing::TempDir() + "/fit_cli_report_custom";
    std::filesystem::remove_all(dir);
    const auto r = RunMvemcal("fit custom --data " + MisraCsv() +
                                  " --expr \"y = b1*(1-exp(-b2*x))\" --start b1=500,b2=1e-4 --out " +
                                  dir + ".json --report " + dir,
                              "report_custom");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(Count(ReadFile(dir + "/index.html"), "<svg"), 4u);
    EXPECT_EQ(Count(ReadFile(dir + "/points_custom.csv"), "\n"), 15u);
  }
  const std::string occupied = ::testing::TempDir() + "/fit_cli_report_occupied";
  std::filesystem::create_directories(occupied);
  { std::ofstream(occupied + "/notes.txt") << "mine\n"; }
  const std::string out = ::testing::TempDir() + "/fit_cli_report_occupied.json";
  std::remove(out.c_str());
  const auto bad = RunMvemcal("fit ve " + base + "/speed_load_map.csv --form ve.hendricks_linear --out " +
                                  out + " --report " + occupied,
                              "report_occupied");
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_FALSE(FileExists(out));
  EXPECT_EQ(ReadFile(occupied + "/notes.txt"), "mine\n");
}

}  // namespace
}  // namespace mvemcal
