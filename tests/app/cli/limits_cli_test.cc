// Limits wherever a size is given: numeric options checked as the command line is parsed,
// input files that are not regular or above their cap, names that are not UTF-8, time steps
// below a logger's, fits on fewer distinct points than they need. Each is exit 2, naming the
// option or the file, before any work.

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "common/test_util.h"

namespace mvemcal {
namespace {

using mvemcal::testing::CommandResult;
using mvemcal::testing::FileExists;
using mvemcal::testing::ReadFile;
using mvemcal::testing::RunMvemcal;
using mvemcal::testing::RunProgram;

const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/limits_cli_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// `mvemcal ARGS` under timeout(1), so that a command that would block (a FIFO) or read for
// ever (/dev/zero) fails the test in seconds instead of hanging it (exit 124).
CommandResult RunBounded(const std::string& args, const std::string& tag) {
  return RunProgram("timeout", std::string("30 ") + MVEMCAL_BINARY + " " + args, tag);
}

void ExpectRefused(const CommandResult& r, const std::string& message, const std::string& args) {
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << args << "\n" << r.err;
}

const char kSixPoints[] = "y,x\n1.1,1\n1.9,2\n2.4,3\n2.8,4\n3.0,5\n3.2,6\n";

TEST(LimitsCli, MultistartCountIsCheckedAtParse) {
  const std::string dir = Dir("multistart");
  const std::string data = WriteText(dir + "/six.csv", kSixPoints);
  const std::string base = "fit custom --data " + data +
                           " --expr \"y = b1*(1-exp(-b2*x))\" --start b1=1,b2=1 "
                           "--bound b1=0:10,b2=0:5 --out " +
                           dir + "/fit.json --multistart ";
  // -1 was taken (as no search); 20000000 made 200 * N overflow int into no limit.
  for (const std::string n : {"-1", "1001", "20000000", "1e9", "nan"}) {
    ExpectRefused(RunMvemcal(base + n, "multistart"), "--multistart", n);
    EXPECT_FALSE(FileExists(dir + "/fit.json")) << n;
  }
  const CommandResult r = RunMvemcal(base + "1001", "multistart_max");
  EXPECT_NE(r.err.find("in [0, 1000]"), std::string::npos) << r.err;
  const CommandResult ok = RunMvemcal(base + "3", "multistart_ok");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ReadFile(dir + "/fit.json").find("global search: 3 BOBYQA searches"),
            std::string::npos);
}

TEST(LimitsCli, PressureRatioCutIsAFiniteNumberInZeroToOne) {
  const std::string out = Dir("pressure_ratio") + "/out";
  const std::string data = " --engine " + kDataset + "/engine.json --data " + kDataset +
                           "/throttle_sweep.csv --out " + out;
  for (const std::string cut : {"nan", "-1", "0", "1.5", "inf"}) {
    const std::string args = "compare throttle --max-pressure-ratio " + cut + data;
    ExpectRefused(RunMvemcal(args, "pr_compare"), "--max-pressure-ratio", args);
    EXPECT_FALSE(FileExists(out)) << args;
    const std::string fit = "fit throttle --max-pressure-ratio " + cut + data + ".json";
    ExpectRefused(RunMvemcal(fit, "pr_fit"), "--max-pressure-ratio", fit);
  }
}

TEST(LimitsCli, NumericOptionsAreFiniteAndInRange) {
  const std::string out = Dir("numeric") + "/out";
  const std::string data = " --engine " + kDataset + "/engine.json --data " + kDataset +
                           "/speed_load_map.csv --out " + out;
  struct Case {
    std::string args, option;
  };
  const Case cases[] = {
      {"compare ve --cv 0" + data, "--cv"},
      {"compare ve --min-duration 0" + data, "--min-duration"},
      {"compare ve --smoothing -1" + data, "--smoothing"},
      {"compare ve --speed-tol nan" + data, "--speed-tol"},
      {"compare ve --pressure-tol inf" + data, "--pressure-tol"},
      {"compare ve --throttle-tol 0" + data, "--throttle-tol"},
      {"compare ve --flow-tol -3" + data, "--flow-tol"},
      {"fit ve --loss-scale 0" + data + ".json", "--loss-scale"},
      {"simulate --params x.json --tolerance nan --out " + out + ".csv", "--tolerance"},
  };
  for (const Case& c : cases) {
    const CommandResult r = RunMvemcal(c.args, "numeric");
    ExpectRefused(r, c.option + ": ", c.args);
    EXPECT_NE(r.err.find("expected a finite number"), std::string::npos) << c.args;
  }
}

TEST(LimitsCli, JsonInputThatIsNoRegularFileIsRefusedQuickly) {
  const std::string dir = Dir("not_regular");
  const std::string fifo = dir + "/engine.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string tail = " --data " + kDataset + "/throttle_sweep.csv --out " + dir + "/f.json";
  const CommandResult zero = RunBounded("fit throttle --engine /dev/zero" + tail, "dev_zero");
  ExpectRefused(zero, "/dev/zero: the engine file is a character device", "/dev/zero");
  const CommandResult pipe = RunBounded("fit throttle --engine " + fifo + tail, "fifo");
  ExpectRefused(pipe, fifo + ": the engine file is a FIFO", "FIFO");
  const CommandResult params =
      RunBounded("simulate --params /dev/zero --out " + dir + "/t.csv", "params_zero");
  ExpectRefused(params, "/dev/zero: the parameter set is a character device", "--params");
  const CommandResult log =
      RunBounded("inspect " + fifo + " --engine " + kDataset + "/engine.json", "log_fifo");
  ExpectRefused(log, fifo + ": the log file is a FIFO", "inspect FIFO");
  EXPECT_FALSE(FileExists(dir + "/f.json"));
}

TEST(LimitsCli, FilesAboveTheirCapAreRefused) {
  const std::string dir = Dir("oversized");
  // Sparse files: their size is set, no byte is written.
  const std::string engine = dir + "/engine.json";
  std::ofstream(engine).close();
  std::filesystem::resize_file(engine, (std::uintmax_t{64} << 20) + 1);
  const std::string log = dir + "/sweep.csv";
  std::ofstream(log).close();
  std::filesystem::resize_file(log, (std::uintmax_t{2} << 30) + 1);
  const CommandResult big_json =
      RunBounded("fit throttle --engine " + engine + " --data " + kDataset +
                     "/throttle_sweep.csv --out " + dir + "/f.json",
                 "big_json");
  ExpectRefused(big_json, engine + ": the engine file is 64 MiB, above the limit of 64 MiB",
                "engine");
  const CommandResult big_log =
      RunBounded("fit throttle --engine " + kDataset + "/engine.json --data " + log + " --out " +
                     dir + "/f.json",
                 "big_log");
  ExpectRefused(big_log, log + ": the log file is 2048 MiB, above the limit of 2048 MiB", "log");
  EXPECT_FALSE(FileExists(dir + "/f.json"));
}

// nlohmann::json throws on dumping a name that is not UTF-8: `fit throttle` fitted, then
// exited 1 without its FIT.json. Now such a name is refused as the line is parsed.
TEST(LimitsCli, NamesThatAreNotUtf8AreRefusedBeforeAnyWork) {
  const std::string dir = Dir("not_utf8");
  const std::string latin1 = dir + "/sweep_\xe9t\xe9.csv";  // "sweep_ete.csv" in Latin-1
  std::filesystem::copy_file(kDataset + "/throttle_sweep.csv", latin1);
  const std::string engine = " --engine " + kDataset + "/engine.json";
  const CommandResult out = RunMvemcal("fit throttle" + engine + " --data " + kDataset +
                                           "/throttle_sweep.csv --out '" + dir + "/fit_\xe9.json'",
                                       "utf8_out");
  ExpectRefused(out, "--out: '" + dir + "/fit_\\xe9.json' is not UTF-8", "--out");
  EXPECT_EQ(out.out, "");  // no fit was run
  const CommandResult data = RunMvemcal(
      "fit throttle" + engine + " --data '" + latin1 + "' --out " + dir + "/fit.json", "utf8_data");
  ExpectRefused(data, "sweep_\\xe9t\\xe9.csv' is not UTF-8", "--data");
  EXPECT_FALSE(FileExists(dir + "/fit.json"));
  const CommandResult positional = RunMvemcal("inspect '" + latin1 + "'", "utf8_inspect");
  ExpectRefused(positional, "\\xe9t\\xe9.csv' is not UTF-8", "inspect");
}

TEST(LimitsCli, TimeStepsBelowALoggersAreRefusedWithTheirLine) {
  const std::string dir = Dir("time_step");
  const std::pair<std::string, std::string> steps[] = {{"1e-9", "1e-09"}, {"1e-12", "1e-12"}};
  for (const auto& [step, shown] : steps) {
    const std::string log =
        WriteText(dir + "/fast.csv", "time[s],engine_speed[rpm]\n0,2000\n" + step + ",2000\n");
    const CommandResult r = RunMvemcal("inspect " + log, "time_step");
    ExpectRefused(r, log + ":3:1: time step " + shown + " s after the previous row's (line 2)",
                  step);
    EXPECT_NE(r.err.find("shortest a log may have, 1e-06 s"), std::string::npos) << r.err;
  }
  // 10 kHz, an indicating system's rate, is a log.
  const std::string log =
      WriteText(dir + "/indicating.csv", "time[s],engine_speed[rpm]\n0,2000\n1e-4,2000\n");
  const CommandResult r = RunMvemcal("inspect " + log, "time_step_ok");
  EXPECT_EQ(r.err.find("time step"), std::string::npos) << r.err;
  // 1 MHz, the shortest step, at 10 s: 10.000001 - 10 is 9.99999997e-7 in double.
  const std::string mhz = WriteText(dir + "/mhz.csv",
                                    "time[s],engine_speed[rpm]\n10,2000\n10.000001,2000\n");
  const CommandResult r_mhz = RunMvemcal("inspect " + mhz, "time_step_mhz");
  EXPECT_EQ(r_mhz.err.find("time step"), std::string::npos) << r_mhz.err;
}

TEST(LimitsCli, FitCountsDistinctPoints) {
  const std::string dir = Dir("distinct");
  const std::string fit = " --expr \"y = a*x\" --start a=1 --out " + dir + "/fit.json";
  // Two identical rows: one point for one parameter, no residual variance (it reported a
  // standard error of 3e-15).
  const std::string twice = WriteText(dir + "/twice.csv", "y,x\n1.5,1\n1.5,1\n");
  const CommandResult r = RunMvemcal("fit custom --data " + twice + fit, "distinct_twice");
  ExpectRefused(r, "2 observations, 1 distinct", "two identical rows");
  EXPECT_NE(r.err.find("more distinct points than free parameters"), std::string::npos) << r.err;
  EXPECT_FALSE(FileExists(dir + "/fit.json"));
  // k + 1 = 2 distinct points (one repeated): fitted, the repeat said.
  const std::string two = WriteText(dir + "/two.csv", "y,x\n1.5,1\n1.5,1\n1.9,2\n");
  const CommandResult ok = RunMvemcal("fit custom --data " + two + fit, "distinct_two");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/fit.json"));
  const double se = j["parameters"][0]["std_error"].get<double>();
  EXPECT_TRUE(std::isfinite(se) && se > 1e-6) << se;
  EXPECT_NE(j["warnings"].dump().find(
                "1 of the 3 observations repeat another with the same values (2 distinct points)"),
            std::string::npos)
      << j["warnings"].dump();
}

}  // namespace
}  // namespace mvemcal
