// `run` on campaigns that lack logs (#13 item 7): it fits and validates what the logs
// support, says at the top what it skipped and why, fails before writing anything when not
// even a model can be fitted, and never leaves a partial or mixed report.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "app/pipeline/pipeline.h"
#include "common/test_util.h"
#include "model/common/error.h"
#include "model/params/parameter_set.h"
#include "sim/mvem.h"
#include "sim/simulator.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;
using mvemcal::testing::ReadFile;

const fs::path kBundled = fs::path(MVEMCAL_TEST_DATA_DIR) / ".." / "datasets" / "reference-engine";

// The bundled campaign with only the logs named in `keep`, in a directory of its own.
fs::path PartialCampaign(const std::string& name, const std::set<std::string>& keep) {
  const fs::path dir = fs::path(::testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(kBundled / "engine.json", dir / "engine.json");
  nlohmann::json manifest = nlohmann::json::parse(ReadFile((kBundled / "manifest.json").string()));
  nlohmann::json logs = nlohmann::json::array();
  for (const nlohmann::json& log : manifest["logs"]) {
    const std::string file = log["file"];
    if (keep.count(file) == 0) continue;
    fs::copy_file(kBundled / file, dir / file);
    logs.push_back(log);
  }
  manifest["logs"] = logs;
  std::ofstream(dir / "manifest.json") << manifest.dump(2);
  return dir;
}

// No staging directory is left beside the report.
void ExpectNoStagingLeft(const fs::path& out) {
  for (const auto& e : fs::directory_iterator(out.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find("." + out.filename().string() + ".partial"),
              std::string::npos)
        << e.path();
  }
}

TEST(PartialCampaign, AMapWithoutLoadMotoringOrStepsIsFittedAndClosedAndSaysWhatItSkipped) {
  const fs::path data = PartialCampaign(
      "partial_map_only", {"throttle_sweep.csv", "speed_load_map.csv", "chapter6_3000rpm.csv"});
  RunOptions o;
  o.dataset = data.string();
  o.out = (fs::path(::testing::TempDir()) / "partial_map_only_report").string();
  o.figures = false;
  fs::remove_all(o.out);
  const RunSummary s = RunPipeline(o);
  const std::string md = ReadFile(o.out + "/summary.md");
  // At the top, in "What to trust": each skip with its reason.
  const size_t choices = md.find("## Chosen forms");
  for (const char* skip : {"skipped: table 6.1", "skipped: the lookup-table model",
                           "skipped: the manifold volume fit", "skipped: the inertia fit"}) {
    const size_t at = md.find(skip);
    EXPECT_NE(at, std::string::npos) << skip;
    EXPECT_LT(at, choices) << skip;
  }
  // Closure on the map: every fired map point, with torque (thermal and its losses fitted).
  const std::string closure = ReadFile(o.out + "/closure.csv");
  EXPECT_NE(closure.find("brake torque"), std::string::npos) << closure;
  EXPECT_NE(closure.find("air mass flow"), std::string::npos) << closure;
  // No table 6.1 row: the scenarios cannot be driven without a load model.
  const std::string table = ReadFile(o.out + "/table_6_1.csv");
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 1) << table;
  EXPECT_EQ(s.forms.count("load"), 0u);
  ExpectNoStagingLeft(o.out);
  // Its model has no load: a scenario that would need one is refused, not run into NaN.
  const Mvem model = Mvem::FromParameterSet(LoadParameterSet(o.out + "/parameters.json"));
  EXPECT_THROW(Simulate(model, DefaultScenarios().front()), InputError);
}

// Nothing but a report is ever replaced: a directory of other files, the working directory
// (or one it lies in) and a symbolic link are refused before anything is written; an old
// report (marked, or of the files every report has) and an empty directory are replaced, and
// a trailing slash names the same directory.
TEST(PartialCampaign, OnlyAReportDirectoryIsReplaced) {
  const fs::path base = fs::path(::testing::TempDir()) / "staged_targets";
  fs::remove_all(base);
  fs::create_directories(base / "project");
  std::ofstream(base / "project" / "notes.txt") << "mine";
  EXPECT_THROW(StagedDirectory((base / "project").string()), InputError);
  EXPECT_EQ(ReadFile((base / "project" / "notes.txt").string()), "mine");
  EXPECT_THROW(StagedDirectory(fs::current_path().string()), InputError);
  EXPECT_THROW(StagedDirectory(fs::current_path().parent_path().string()), InputError);
  EXPECT_THROW(StagedDirectory("."), InputError);
  fs::create_directory_symlink(base / "project", base / "link");
  EXPECT_THROW(StagedDirectory((base / "link").string()), InputError);
  // An old report without the marker, through a trailing slash.
  fs::create_directories(base / "old");
  for (const char* f : {"index.html", "parameters.json", "summary.md", "stale.csv"}) {
    std::ofstream(base / "old" / f) << "old";
  }
  {
    StagedDirectory staged((base / "old").string() + "/");
    std::ofstream(staged.path() / "index.html") << "new";
    std::vector<std::string> written = {(staged.path() / "index.html").string()};
    staged.Commit(&written);
    EXPECT_EQ(written[0], (base / "old").string() + "/index.html");
  }
  EXPECT_EQ(ReadFile((base / "old" / "index.html").string()), "new");
  EXPECT_FALSE(fs::exists(base / "old" / "stale.csv"));  // replaced whole
  EXPECT_TRUE(fs::exists(base / "old" / ".mvemcal-report"));
  {
    StagedDirectory again((base / "old").string());  // now marked
    std::vector<std::string> none;
    again.Commit(&none);
  }
  ExpectNoStagingLeft(base / "old");
}

TEST(PartialCampaign, WithoutAThermalLogItFailsBeforeWritingAndKeepsAnOldReport) {
  const fs::path data = PartialCampaign("partial_no_map", {"throttle_sweep.csv", "load_curve.csv"});
  const fs::path out = fs::path(::testing::TempDir()) / "partial_no_map_report";
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream(out / "index.html") << "the previous report";
  RunOptions o;
  o.dataset = data.string();
  o.out = out.string();
  o.figures = false;
  try {
    RunPipeline(o);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run needs logs feeding ve, thermal"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(ReadFile((out / "index.html").string()), "the previous report");
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
  ExpectNoStagingLeft(out);
}

}  // namespace
}  // namespace mvemcal
