// The mvemcal binary: --version and --help, `forms --json` lists every registered form with
// its equation number, and bad usage or bad input exits 2 with one line naming the place,
// leaving no output file.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "common/test_util.h"
#include "model/forms/registry.h"
#include "mvemcal/version.h"

namespace mvemcal {
namespace {

using mvemcal::testing::FileExists;
using mvemcal::testing::RunMvemcal;

// The command reference (docs/cli, written by scripts/docs): a page for every command of
// the --help tree, each holding that command's --help as the binary prints it now, and no
// page for a command that is gone.
TEST(Cli, CommandReferenceMatchesHelp) {
  namespace fs = std::filesystem;
  const fs::path docs = fs::path(MVEMCAL_TEST_DATA_DIR) / ".." / "docs" / "cli";
  std::set<std::string> pages;
  std::vector<std::string> todo = {""};  // the commands' words after `mvemcal`
  while (!todo.empty()) {
    const std::string words = todo.back();
    todo.pop_back();
    std::string help = RunMvemcal(words + " --help", "reference").out;
    for (size_t at = help.find(MVEMCAL_BINARY); at != std::string::npos;
         at = help.find(MVEMCAL_BINARY, at)) {
      help.replace(at, std::string(MVEMCAL_BINARY).size(), "mvemcal");
    }
    while (!help.empty() && help.back() == '\n') help.pop_back();  // as the shell's $(...)
    help += '\n';
    std::string name = "mvemcal" + words;
    std::replace(name.begin(), name.end(), ' ', '-');
    pages.insert(name + ".md");
    const std::string page = testing::ReadFile((docs / (name + ".md")).string());
    EXPECT_EQ(page, "# mvemcal" + words + "\n\n```text\n" + help + "```\n")
        << name << ".md differs from `mvemcal" << words << " --help`: run scripts/docs";
    // Its subcommands: the names under "Subcommands:".
    std::istringstream lines(help);
    bool listed = false;
    for (std::string line; std::getline(lines, line);) {
      if (line == "Subcommands:") {
        listed = true;
      } else if (listed && line.size() > 2 && line.rfind("  ", 0) == 0 && line[2] != ' ') {
        todo.push_back(words + " " + line.substr(2, line.find(' ', 2) - 2));
      }
    }
  }
  EXPECT_GE(pages.size(), 20u);
  for (const auto& e : fs::directory_iterator(docs)) {
    const std::string file = e.path().filename().string();
    EXPECT_TRUE(file == "README.md" || pages.count(file) == 1)
        << file << " is the page of no command: run scripts/docs";
  }
}

TEST(Cli, VersionAndHelp) {
  const auto v = RunMvemcal("--version", "version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find(kVersion), std::string::npos) << v.out;
  for (const char* sub : {"", "forms", "engine"}) {
    const auto h = RunMvemcal(std::string(sub) + " --help", std::string("help_") + sub);
    EXPECT_EQ(h.exit_code, 0) << sub;
    EXPECT_NE(h.out.find("Usage"), std::string::npos) << sub << h.out;
  }
}

TEST(Cli, FormsJsonListsEveryFormWithItsEquation) {
  const auto r = RunMvemcal("forms --json --check", "forms_json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  std::set<std::string> listed;
  for (const auto& f : j["forms"]) {
    listed.insert(f["id"].get<std::string>());
    EXPECT_FALSE(f["equation"].get<std::string>().empty());
    EXPECT_TRUE(f["parameters"].is_array());
    EXPECT_TRUE(f["plausibility"].is_array());
  }
  for (const FormInfo& f : FormRegistry()) EXPECT_EQ(listed.count(f.id), 1u) << f.id;
  // The seed's cos^3 coefficients are flagged in the listing too.
  for (const auto& f : j["forms"]) {
    if (f["id"] == "g.cos3") {
      EXPECT_FALSE(f["plausibility"].empty());
    }
  }
}

TEST(Cli, FormsBySlotAndGroup) {
  const auto r = RunMvemcal("forms --slot pressure --json", "forms_slot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["forms"].size(), 4u);
  for (const auto& f : j["forms"]) EXPECT_EQ(f["slot"], "pressure");
  const auto g = RunMvemcal("forms --slot throttle", "forms_group");
  EXPECT_EQ(g.exit_code, 0);
  EXPECT_NE(g.out.find("g.cos3"), std::string::npos);
  EXPECT_NE(g.out.find("area.moskwa"), std::string::npos);
}

TEST(Cli, BadUsageExitsTwo) {
  const auto r = RunMvemcal("forms --slot bogus", "bad_slot");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown slot 'bogus'"), std::string::npos) << r.err;
  EXPECT_EQ(RunMvemcal("frobnicate", "bad_sub").exit_code, 2);
  EXPECT_EQ(RunMvemcal("", "no_sub").exit_code, 2);
}

// The subcommands `mvemcal [fit] --help` lists, as the user sees them.
std::vector<std::string> Subcommands(const std::string& help) {
  std::vector<std::string> names;
  const size_t at = help.find("Subcommands:");
  std::istringstream lines(at == std::string::npos ? "" : help.substr(at));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    if (words >> name) names.push_back(name);
  }
  return names;
}

// Every subcommand, as --help lists them (so a new one is covered when it is added), given
// an option it does not have, a value an option refuses, and an output path it cannot
// write: exit 2 with one line naming the option, nothing on stdout, before any work.
TEST(Cli, EverySubcommandRefusesBadOptionsWithExitTwo) {
  std::vector<std::string> commands;
  for (const std::string& name : Subcommands(RunMvemcal("--help", "help_top").out)) {
    if (name == "fit") {
      for (const std::string& f : Subcommands(RunMvemcal("fit --help", "help_fit").out)) {
        commands.push_back("fit " + f);
      }
    } else {
      commands.push_back(name);
    }
  }
  ASSERT_GE(commands.size(), 20u);
  const std::string file = ::testing::TempDir() + "/cli_bad_option_file";
  std::ofstream(file) << "x\n";
  for (const std::string& c : commands) {
    SCOPED_TRACE(c);
    const auto r = RunMvemcal(c + " --no-such-option 1", "bad_option");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--no-such-option"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  // Values refused at parse time, and outputs that cannot be written, before any work.
  for (const std::string& c :
       {std::string("run --cv abc"), std::string("simulate --params x.json --tolerance x --out o.csv"),
        std::string("compare throttle --engine e.json --data d.csv --out ") + file,
        std::string("simulate --params x.json --out ") + ::testing::TempDir(),
        std::string("fit custom --data d.csv --expr \"y=a*x\" --start a=1 --out ") + file +
            "/fit.json",
        std::string("run --out ") + file + "/report",
        std::string("generate-dataset --out ") + file,
        std::string("inspect d.csv --points-out ") + file + "/points.csv"}) {
    SCOPED_TRACE(c);
    const auto r = RunMvemcal(c, "bad_value");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

TEST(Cli, BadEngineFileExitsTwoWithPlaceAndWritesNothing) {
  const std::string dir = ::testing::TempDir();
  const std::string bad = dir + "/cli_bad_engine.json";
  const std::string out = dir + "/cli_should_not_exist.json";
  std::remove(out.c_str());
  {
    std::ofstream f(bad);
    f << "{\n  \"cylinders\": 4,\n  \"bore\": \"-85 mm\",\n  \"stroke\": \"100 mm\",\n"
         "  \"compression_ratio\": 9.8, \"manifold_volume\": \"4 L\",\n"
         "  \"throttle\": {\"bore\": \"64 mm\", \"pin_diameter\": \"8 mm\",\n"
         "    \"closed_angle\": \"7 deg\", \"open_angle\": \"90 deg\"}\n}\n";
  }
  const auto r = RunMvemcal("engine " + bad + " --save " + out, "bad_engine");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad + ":3:3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("key 'bore'"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(FileExists(out));
}

TEST(Cli, EngineValidatesAndSaves) {
  const std::string out = ::testing::TempDir() + "/cli_engine_saved.json";
  const auto r = RunMvemcal(std::string("engine ") + MVEMCAL_TEST_DATA_DIR +
                                "/model/engine/data/design_example.json --save " + out,
                            "engine_ok");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("displacement 2.27 L"), std::string::npos) << r.out;
  EXPECT_TRUE(FileExists(out));
  std::remove(out.c_str());
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// The progress bar of `run` on a terminal (a pseudo-terminal from util-linux's script): the
// stage and its fraction on stderr, none under --quiet, and none when stderr is a file (every
// other test here).
TEST(Cli, RunDrawsProgressOnATerminalUnlessQuiet) {
  if (std::system("command -v script >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "util-linux's script is not installed: no pseudo-terminal to draw on";
  }
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  auto on_terminal = [&](const std::string& flags, const std::string& tag) {
    const std::string out = ::testing::TempDir() + "/progress_" + tag;
    const std::string log = ::testing::TempDir() + "/progress_" + tag + ".log";
    const std::string command = "script -qec \"" + std::string(MVEMCAL_BINARY) + " run " +
                                dataset + " --no-figures --out " + out + flags + "\" /dev/null >" +
                                log + " 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return mvemcal::testing::ReadFile(log);
  };
  const std::string drawn = on_terminal("", "drawn");
  EXPECT_NE(drawn.find("run ["), std::string::npos) << drawn;
  EXPECT_NE(drawn.find("%"), std::string::npos) << drawn;
  const std::string quiet = on_terminal(" --quiet", "quiet");
  EXPECT_EQ(quiet.find("run ["), std::string::npos) << quiet;
  EXPECT_NE(quiet.find("wrote"), std::string::npos) << quiet;  // the summary still is
  EXPECT_EQ(mvemcal::testing::RunMvemcal("run " + dataset + " --no-figures --out " + ::testing::TempDir() +
                           "/progress_file",
                       "progress_file")
                .err.find("run ["),
            std::string::npos);
}

TEST(Cli, RunWithoutOutWritesIntoTheCurrentDirectoryNotTheCommittedReports) {
  // From a fresh directory, `run` with no arguments (the bundled engine) writes
  // mvemcal-reports/reference-engine there, and never reports/.
  const std::string dir = ::testing::TempDir() + "/run_default_out";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string command = "cd " + dir + " && " + std::string(MVEMCAL_BINARY) +
                              " run --no-figures --quiet > run.log 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << mvemcal::testing::ReadFile(dir + "/run.log");
  EXPECT_TRUE(FileExists(dir + "/mvemcal-reports/reference-engine/index.html"));
  EXPECT_TRUE(FileExists(dir + "/mvemcal-reports/reference-engine/parameters.json"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/reports"));
  EXPECT_NE(mvemcal::testing::ReadFile(dir + "/run.log").find("mvemcal-reports/reference-engine"),
            std::string::npos);
}

TEST(Cli, RunRefusesBadFoldCountsUpFrontAndWritesNothing) {
  const std::string dataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  const std::string out = ::testing::TempDir() + "/run_bad_cv";
  std::filesystem::remove_all(out);
  for (const auto& [cv, message] :
       {std::pair<std::string, std::string>{"1", "--cv: '1': expected a finite number in [2, 1000]"},
        {"1000", "--cv 1000: more folds than the 163 points of the throttle comparison"}}) {
    const auto r = RunMvemcal("run " + dataset + " --cv " + cv + " --no-figures --out " + out,
                              "run_bad_cv");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out));
  }
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// Every file of a report directory: relative path -> size.
std::map<std::string, uintmax_t> FilesOf(const fs::path& dir) {
  std::map<std::string, uintmax_t> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = e.file_size();
  }
  return files;
}

// gnuplot processes rendering under `under` (cwd inside it), from /proc.
int GnuplotsUnder(const fs::path& under) {
  int count = 0;
  std::error_code ec;
  for (const auto& p : fs::directory_iterator("/proc", ec)) {
    const std::string cmd = testing::ReadFile((p.path() / "cmdline").string());
    if (cmd.rfind(std::string("gnuplot\0figures.gp", 18), 0) != 0) continue;
    const fs::path cwd = fs::read_symlink(p.path() / "cwd", ec);
    if (!ec && cwd.string().rfind(under.string(), 0) == 0) ++count;
  }
  return count;
}

// A run killed at a random point (SIGINT or SIGKILL, 10 trials at 0.05-3.5 s, std::mt19937
// seed 20261220) over a complete report leaves a complete report: the same
// files, none empty, the page whole; no gnuplot of it still running; and the next run
// clears what killed runs left staged.
TEST(Cli, AKilledRunLeavesACompleteReport) {
  const fs::path base = fs::path(::testing::TempDir()) / "cli_kill";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path dir = base / "report";
  const std::string run = "run --quiet --out " + dir.string();
  const auto first = RunMvemcal(run, "kill_first");
  ASSERT_TRUE(first.exit_code == 0 || first.exit_code == 3) << first.err;
  const std::map<std::string, uintmax_t> reference = FilesOf(dir);
  ASSERT_GT(reference.size(), 20u);
  std::mt19937 rng(20261220);
  // Over a run's length on a 2-core machine (about 3 s); a run that finishes before its
  // signal has written the new report, which is checked the same way.
  std::uniform_real_distribution<double> when(0.05, 3.5);
  int killed = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const int sig = trial % 2 == 0 ? SIGKILL : SIGINT;
    const double delay = when(rng);
    SCOPED_TRACE(::testing::Message() << "trial " << trial << ", signal " << sig << " after "
                                      << delay << " s");
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ::signal(SIGINT, SIG_DFL);  // a background ctest may have it ignored
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, STDOUT_FILENO);
      ::dup2(null, STDERR_FILENO);
      ::execl(MVEMCAL_BINARY, MVEMCAL_BINARY, "run", "--quiet", "--out", dir.c_str(),
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    ::kill(pid, sig);
    int status = 0;
    ::waitpid(pid, &status, 0);
    // Killed by the signal, or the run had finished first (then its report is the new one,
    // checked the same way); nothing else, whatever the machine's speed.
    EXPECT_TRUE(WIFSIGNALED(status) ||
                (WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 3)))
        << status;
    killed += WIFSIGNALED(status) ? 1 : 0;
    // gnuplot dies with its run (PR_SET_PDEATHSIG), asynchronously: wait for it to go, up to
    // 10 s, before the check below.
    for (int i = 0; i < 100 && GnuplotsUnder(base) != 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const std::map<std::string, uintmax_t> now = FilesOf(dir);
    ASSERT_EQ(now.size(), reference.size());
    for (const auto& [name, size] : reference) {
      ASSERT_EQ(now.count(name), 1u) << name;
      EXPECT_GT(now.at(name), 0u) << name;
    }
    const std::string page = testing::ReadFile((dir / "index.html").string());
    EXPECT_NE(page.find("</html>"), std::string::npos);
    EXPECT_EQ(GnuplotsUnder(base), 0);
  }
  EXPECT_GT(killed, 0) << "no run was killed before it ended: the test tried nothing";
  const auto last = RunMvemcal(run, "kill_last");
  ASSERT_TRUE(last.exit_code == 0 || last.exit_code == 3) << last.err;
  for (const auto& e : fs::directory_iterator(base)) {
    EXPECT_EQ(e.path().filename(), "report") << "left behind: " << e.path();
  }
}

}  // namespace
}  // namespace mvemcal
