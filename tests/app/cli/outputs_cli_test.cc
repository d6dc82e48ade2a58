// What a command writes never replaces what it was given or what is not a regular file, end
// to end through the binary: an output that is an input (by any spelling, a link or a hard
// link) is exit 2 before any work and the input is unchanged; a FIFO or a link to a device
// is refused and stays what it was; a link to a file is written through. generate-dataset
// writes a new directory or a generated one only, whole or not at all (a full disk, made
// here by RLIMIT_FSIZE with SIGXFSZ ignored, is exit 2 with nothing left). A dataset is its
// directory: manifest paths out of it are refused at their line unless --data-root names a
// root that holds them.

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/test_util.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;
using mvemcal::testing::ReadFile;
using mvemcal::testing::RunMvemcal;

const std::string kRepo = std::string(MVEMCAL_TEST_DATA_DIR) + "/..";
const std::string kParams = kRepo + "/reports/reference-engine/parameters.json";
const std::string kDataset = kRepo + "/datasets/reference-engine";

// A fresh directory of the test's own.
fs::path Fresh(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("outputs_cli_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(OutputsCli, AnOutputThatIsAnInputIsRefusedBeforeAnyWorkAndTheInputKept) {
  const fs::path dir = Fresh("inputs");
  fs::copy_file(kDataset + "/throttle_sweep.csv", dir / "sweep.csv");
  fs::copy_file(kDataset + "/engine.json", dir / "engine.json");
  fs::copy_file(kParams, dir / "params.json");
  fs::create_hard_link(dir / "sweep.csv", dir / "sweep_hard.csv");
  fs::create_symlink(dir / "params.json", dir / "params_link.json");
  const std::string d = dir.string();
  const std::string sweep = ReadFile(d + "/sweep.csv"), params = ReadFile(d + "/params.json"),
                    engine = ReadFile(d + "/engine.json");
  for (const std::string& args :
       {"inspect " + d + "/sweep.csv --points-out " + d + "/sweep.csv",
        "inspect " + d + "/sweep.csv --points-out " + d + "/sweep_hard.csv",
        "fit throttle --engine " + d + "/engine.json --data " + d + "/sweep.csv --out " + d +
            "/./sweep.csv",
        "fit throttle --engine " + d + "/engine.json --data " + d + "/sweep.csv --out " + d +
            "/engine.json",
        "export dcm --params " + d + "/params.json --out " + d + "/params_link.json",
        "simulate --params " + d + "/params_link.json --out " + d + "/params.json"}) {
    const auto r = RunMvemcal(args, "input_as_output");
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("is also an input"), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(r.out, "") << args;  // refused before any work
  }
  EXPECT_EQ(ReadFile(d + "/sweep.csv"), sweep);
  EXPECT_EQ(ReadFile(d + "/params.json"), params);
  EXPECT_EQ(ReadFile(d + "/engine.json"), engine);
  EXPECT_TRUE(fs::is_symlink(dir / "params_link.json"));
}

// What a dataset reads (its manifest's files) and what inspect writes beside its points
// (NAME.meta.json) are inputs and outputs too.
TEST(OutputsCli, TheFilesADatasetReadsAndTheMetadataBesideThePointsAreChecked) {
  const fs::path d = Fresh("dataset_files");
  for (const char* f : {"engine.json", "throttle_sweep.csv", "manifest.json"}) {
    fs::copy_file(kDataset + "/" + f, d / f);
  }
  std::ofstream(d / "manifest.json")
      << R"({"logs": [{"file": "throttle_sweep.csv", "feeds": ["throttle"]}]})" << "\n";
  const std::string sweep = ReadFile((d / "throttle_sweep.csv").string());
  const auto r = RunMvemcal("fit all --dataset " + d.string() + " --out " +
                                (d / "throttle_sweep.csv").string(),
                            "dataset_file_as_output");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("is also an input"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile((d / "throttle_sweep.csv").string()), sweep);

  const std::string columns = (d / "points.meta.json").string();
  std::ofstream(columns) << "{}\n";
  const auto meta = RunMvemcal("inspect " + (d / "throttle_sweep.csv").string() + " --columns " +
                                   columns + " --points-out " + (d / "points.csv").string(),
                               "meta_as_output");
  EXPECT_EQ(meta.exit_code, 2) << meta.err;
  EXPECT_EQ(ReadFile(columns), "{}\n");
  EXPECT_FALSE(fs::exists(d / "points.csv"));
}

TEST(OutputsCli, AReportDirectoryHoldingAnInputIsRefused) {
  const fs::path report = Fresh("report");
  std::ofstream(report / ".mvemcal-report") << "x\n";
  fs::copy_file(kParams, report / "parameters.json");
  const auto r = RunMvemcal("validate --params " + (report / "parameters.json").string() +
                                " --dataset " + kDataset + " --out " + report.string(),
                            "report_holds_input");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("holds the input"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(report / "parameters.json"));
}

TEST(OutputsCli, SpecialFilesAreRefusedAndStayWhatTheyWere) {
  const fs::path dir = Fresh("special");
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  fs::create_symlink("/dev/null", dir / "null_link");
  fs::create_symlink(dir / "nothing", dir / "dangling");
  for (const char* out : {"fifo", "null_link", "dangling"}) {
    const auto r = RunMvemcal("export dcm --params " + kParams + " --out " + (dir / out).string(),
                              std::string("special_") + out);
    EXPECT_EQ(r.exit_code, 2) << out << "\n" << r.err;
  }
  EXPECT_TRUE(fs::is_fifo(dir / "fifo"));
  EXPECT_TRUE(fs::is_symlink(dir / "null_link"));
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_FALSE(fs::exists(dir / "nothing"));
}

TEST(OutputsCli, ALinkToAFileIsWrittenThrough) {
  const fs::path dir = Fresh("link");
  std::ofstream(dir / "target.dcm") << "old\n";
  fs::create_symlink(dir / "target.dcm", dir / "link.dcm");
  const auto r = RunMvemcal(
      "export dcm --params " + kParams + " --out " + (dir / "link.dcm").string(), "link_through");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir / "link.dcm"));
  EXPECT_NE(ReadFile((dir / "target.dcm").string()).find("FESTWERT"), std::string::npos);
}

TEST(OutputsCli, GenerateDatasetWritesANewOrAGeneratedDirectoryWholeOrNotAtAll) {
  const fs::path dir = Fresh("generate");
  fs::create_directories(dir / "mine");
  std::ofstream(dir / "mine" / "README.md") << "my notes\n";
  const auto refused =
      RunMvemcal("generate-dataset --out " + (dir / "mine").string(), "generate_over_mine");
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_EQ(ReadFile((dir / "mine" / "README.md").string()), "my notes\n");

  const std::string gen = (dir / "gen").string();
  ASSERT_EQ(RunMvemcal("generate-dataset --out " + gen, "generate_new").exit_code, 0);
  const auto again = RunMvemcal("generate-dataset --engine boosted --out " + gen, "generate_again");
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(fs::exists(gen + "/transients.csv"));         // the boosted campaign's
  EXPECT_FALSE(fs::exists(gen + "/chapter6_3000rpm.csv"));  // replaced whole

  // A disk that fills after 8 kB: exit 2, no dataset and no staging left behind.
  const std::string full = (dir / "full").string();
  const auto r = mvemcal::testing::RunProgram(
      "trap '' XFSZ; ulimit -f 16; exec " + std::string(MVEMCAL_BINARY),
      "generate-dataset --out " + full, "generate_full");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "mine" || name == "gen") << "left behind: " << name;
  }
  const auto unwritable = RunMvemcal("generate-dataset --out /proc/mvemcal-dataset", "generate_ro");
  EXPECT_EQ(unwritable.exit_code, 2) << unwritable.err;
}

TEST(OutputsCli, ADatasetIsItsDirectory) {
  const fs::path root = Fresh("dataset");
  const fs::path d = root / "campaign";
  fs::create_directories(d);
  fs::copy_file(kDataset + "/engine.json", d / "engine.json");
  fs::create_directories(root / "shared");
  fs::copy_file(kDataset + "/throttle_sweep.csv", root / "shared" / "outside.csv");
  auto manifest = [&](const std::string& file) {
    std::ofstream(d / "manifest.json") << "{\n  \"logs\": [\n    {\"file\": \"" << file
                                       << "\", \"feeds\": [\"throttle\"]}\n  ]\n}\n";
  };
  fs::create_symlink(root / "shared" / "outside.csv", d / "link.csv");
  const std::string out = (root / "set.json").string();
  for (const std::string& file :
       {std::string("../shared/outside.csv"), (root / "shared" / "outside.csv").string(),
        std::string("link.csv")}) {
    manifest(file);
    const auto r = RunMvemcal("fit all --dataset " + d.string() + " --out " + out, "outside");
    EXPECT_EQ(r.exit_code, 2) << file << "\n" << r.err;
    EXPECT_NE(r.err.find("manifest.json:3:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("leads out of the dataset directory"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  const auto allowed = RunMvemcal(
      "fit all --dataset " + d.string() + " --data-root " + (root / "shared").string() +
          " --out " + out,
      "outside_allowed");
  EXPECT_TRUE(allowed.exit_code == 0 || allowed.exit_code == 3) << allowed.err;
  EXPECT_TRUE(fs::exists(out));
  // Without a manifest, a CSV that links out of the directory is refused too.
  fs::remove(d / "manifest.json");
  const auto listed = RunMvemcal("fit all --dataset " + d.string() + " --out " + out, "listed");
  EXPECT_EQ(listed.exit_code, 2) << listed.err;
  EXPECT_NE(listed.err.find("link.csv"), std::string::npos) << listed.err;
}

}  // namespace
}  // namespace mvemcal
