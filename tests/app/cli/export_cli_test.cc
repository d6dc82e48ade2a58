// `mvemcal export dcm` and `export fmu` end to end on the committed parameter set of the
// bundled engine: the DCM reads back (export/dcm.h) with the maps, curves and values a
// calibration tool takes; the FMU is a zip with the description, binary and resources an
// importer opens (export/fmu_test drives it); bad options and inputs exit 2 and write
// nothing.

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/test_util.h"
#include "export/dcm.h"
#include "export/fmu/fmu_archive.h"
#include "model/params/parameter_set.h"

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
                                  "export dcm --params /nonexistent.json --out " + out}) {
    SCOPED_TRACE(args);
    const auto r = RunMvemcal(args, "export_bad");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_FALSE(FileExists(out));
  }
}

// The engine's name and the file's, with line breaks and a forged block in them, stay in the
// DCM's header comments: the file reads back as the blocks the set gives, no more.
TEST(ExportCli, DcmNamesWithLineBreaksStayInTheirComment) {
  const std::string forged = "x\nFESTWERT MVEM_forged\n   WERT 42\nEND\n";
  nlohmann::json set = nlohmann::json::parse(ReadFile(kParams));
  set["engine"]["name"] = "engine " + forged;
  const std::string params = ::testing::TempDir() + "/export_cli_\nFESTWERT MVEM_file\nEND\n.json";
  std::ofstream(params) << set.dump();
  const std::string out = ::testing::TempDir() + "/export_cli_forged.dcm";
  std::remove(out.c_str());
  const auto r = RunMvemcal("export dcm --params '" + params + "' --out " + out, "export_forged");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = ReadFile(out);
  const std::vector<DcmEntry> read = ReadDcm(text, out);
  const std::vector<DcmEntry> computed =
      DcmOfParameterSet(LoadParameterSet(kParams), DcmGrid::kData);
  ASSERT_EQ(read.size(), computed.size());
  for (size_t i = 0; i < read.size(); ++i) EXPECT_EQ(read[i].name, computed[i].name);
  EXPECT_EQ(text.find("\nFESTWERT MVEM_forged"), std::string::npos);
  EXPECT_EQ(text.find("\nFESTWERT MVEM_file"), std::string::npos);
  EXPECT_NE(text.find("engine x\\x0aFESTWERT MVEM_forged"), std::string::npos)
      << text.substr(0, 300);
  std::remove(params.c_str());
}

// A set whose throttle flow is not finite (M_thr = 1e308): exit 2 naming the entry, no file.
TEST(ExportCli, DcmOfValuesThatAreNotFiniteExitsTwo) {
  nlohmann::json set = nlohmann::json::parse(ReadFile(kParams));
  for (nlohmann::json& p : set["slots"]["throttle"]["parameters"]) {
    if (p["name"] == "M_thr") p["value"] = 1e308;
  }
  const std::string params = ::testing::TempDir() + "/export_cli_m_thr.json";
  std::ofstream(params) << set.dump();
  const std::string out = ::testing::TempDir() + "/export_cli_inf.dcm";
  std::remove(out.c_str());
  const auto r = RunMvemcal("export dcm --params " + params + " --out " + out, "export_inf");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("MVEM_throttle_flow_PR030"), std::string::npos) << r.err;
  EXPECT_FALSE(FileExists(out));
}

TEST(ExportCli, FmuOfTheBundledEngine) {
  const std::string out = ::testing::TempDir() + "/export_cli.fmu";
  std::remove(out.c_str());
  const auto r = RunMvemcal("export fmu --params " + kParams + " --out " + out, "export_fmu");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + out + " (reference_engine: "), std::string::npos) << r.out;
  const auto entries = ReadZipEntries(out);
  for (const char* name : {"modelDescription.xml", "binaries/linux64/reference_engine.so",
                           "resources/parameters.json", "resources/mvemcal-fmu.json"}) {
    EXPECT_EQ(entries.count(name), 1u) << name;
  }
  EXPECT_NE(entries.at("modelDescription.xml").find("modelIdentifier=\"reference_engine\""),
            std::string::npos);
}

TEST(ExportCli, FmuRefusesWhatItCannotBuild) {
  const std::string out = ::testing::TempDir() + "/export_cli_bad.fmu";
  std::remove(out.c_str());
  // A set without a load slot: the FMU's speed would balance against nothing.
  nlohmann::json set = nlohmann::json::parse(ReadFile(kParams));
  set["slots"].erase("load");
  const std::string no_load = ::testing::TempDir() + "/export_cli_no_load.json";
  std::ofstream(no_load) << set.dump();
  const std::pair<std::string, std::string> cases[] = {
      {"--params " + kParams + " --name 2stroke", "is not a model identifier"},
      {"--params " + kParams + " --binary /nonexistent.so", "cannot open the FMU binary"},
      {"--params " + no_load, "no load slot"},
      {"--params /nonexistent.json", "/nonexistent.json"}};
  for (const auto& [args, message] : cases) {
    SCOPED_TRACE(args);
    const auto r = RunMvemcal("export fmu " + args + " --out " + out, "export_fmu_bad");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_FALSE(FileExists(out));
  }
}

}  // namespace
}  // namespace mvemcal
