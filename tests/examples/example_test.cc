// examples/fit_throttle.cc, run as a user would on the bundled engine's throttle sweep: it
// fits, prints the parameter table and the fitted flow at 30 deg and Pm/P0 0.8, held to the
// truth engine's flow there (src/data/synth, the generator of the sweep); and bad input is
// exit 2 with the file and line.

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "common/test_util.h"
#include "data/synth/reference_engine.h"

namespace mvemcal {
namespace {

const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

testing::CommandResult RunExample(const std::string& args, const std::string& tag) {
  return testing::RunProgram(MVEMCAL_EXAMPLE_BINARY, args, tag);
}

TEST(Example, FitsTheBundledSweepAndPredictsTheTruthsFlow) {
  const auto r =
      RunExample(kDataset + "/engine.json " + kDataset + "/throttle_sweep.csv", "bundled");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("fit throttle g.cos3*f.crossley_cook"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("converged"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n  M_thr "), std::string::npos) << r.out;  // the parameter table
  const std::string label = "air flow at 30 deg, Pm/P0 0.8: ";
  const size_t at = r.out.find(label);
  ASSERT_NE(at, std::string::npos) << r.out;
  const double fitted = std::stod(r.out.substr(at + label.size())) * 1e-3;  // kg/s
  // The truth engine that generated the sweep (its own throttle: Moskwa's area with a leak
  // and an angle-dependent C_d through the isentropic orifice), at the same point.
  synth::TruthModel truth;
  truth.engine = synth::ReferenceEngineSpec();
  const double expected = truth.ThrottleFlow(30.0 * 3.14159265358979323846 / 180.0,
                                             0.8 * truth.engine.ambient_pressure);
  std::printf("fitted %.6g g/s, truth %.6g g/s\n", fitted * 1e3, expected * 1e3);
  // Within 2 %, as the whole fitted model is held to the truth (-0.6 % measured).
  EXPECT_NEAR(fitted / expected, 1.0, 0.02) << r.out;
}

TEST(Example, BadInputExitsTwoWithTheFileAndLine) {
  const std::string log = ::testing::TempDir() + "/example_bad.csv";
  std::ofstream(log) << "throttle_angle[deg],manifold_pressure[kPa],air_mass_flow[g/s]\n"
                        "10,40,5\n20,abc,9\n";
  const auto r = RunExample(kDataset + "/engine.json " + log, "bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("example_bad.csv:3"), std::string::npos) << r.err;
  const auto usage = RunExample("", "usage");
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_NE(usage.err.find("usage: fit_throttle"), std::string::npos) << usage.err;
}

}  // namespace
}  // namespace mvemcal
