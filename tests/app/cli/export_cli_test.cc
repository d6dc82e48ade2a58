// `mvemcal export dcm` end to end on the committed parameter set of the bundled engine: the
// file it writes is a DCM that reads back (export/dcm.h) with the maps, curves and values a
// calibration tool takes; bad options and inputs exit 2 and write nothing.

#include <gtest/gtest.h>

#include <cstdio>
#include <set>
#include <string>

#include "common/test_util.h"
#include "export/dcm.h"

namespace mvemcal {
namespace {

using mvemcal::testing::FileExists;
using mvemcal::testing::ReadFile;
using mvemcal::testing::RunMvemcal;

const std::string kParams =
    std::string(MVEMCAL_TEST_DATA_DIR) + "/../reports/reference-engine/parameters.json";

TEST(ExportCli, DcmOfTheBundledEngine) {
  const std::string out = ::testing::TempDir() + "/export_cli.dcm";
  std::remove(out.c_str());
  const auto r = RunMvemcal("export dcm --params " + kParams + " --out " + out, "export_dcm");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = ReadFile(out);
  EXPECT_EQ(text.rfind("* mvemcal ", 0), 0u) << text.substr(0, 80);
  std::set<std::string> names;
  for (const DcmEntry& e : ReadDcm(text, out)) names.insert(e.name);
  for (const char* name : {"MVEM_eta_v", "MVEM_eta_i", "MVEM_spark_advance",
                           "MVEM_throttle_flow_PR050", "MVEM_throttle_g", "MVEM_throttle_M_thr",
                           "MVEM_manifold_manifold_volume", "MVEM_rotational_inertia"}) {
    EXPECT_EQ(names.count(name), 1u) << name;
  }
}

TEST(ExportCli, BadUsageExitsTwoAndWritesNothing) {
  const std::string out = ::testing::TempDir() + "/export_cli_bad.dcm";
  std::remove(out.c_str());
  for (const std::string& args : {std::string("export"), "export dcm --out " + out,
                                  "export dcm --params " + kParams + " --grid bogus --out " + out,
                                  "export dcm --params /nonexistent.json --out " + out,
                                  "export fmu --params " + kParams + " --out " + out}) {
    SCOPED_TRACE(args);
    const auto r = RunMvemcal(args, "export_bad");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_FALSE(FileExists(out));
  }
}

}  // namespace
}  // namespace mvemcal
