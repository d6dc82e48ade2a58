// StagedDirectory after killed runs: a dead run's staging is removed, a live one's is kept,
// and the previous report that a run killed between the fallback commit's two renames left
// as .NAME.partial-PID.old (with no report in place) is put back, not removed.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/pipeline/pipeline.h"
#include "common/test_util.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// The PID of a process that has exited (and been reaped).
pid_t DeadPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  ::waitpid(pid, nullptr, 0);
  return pid;
}

TEST(StagedDirectory, ClearsDeadRunsStagingAndRestoresAnOrphanedReport) {
  const fs::path base = fs::path(::testing::TempDir()) / "staged_directory";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path target = base / "out";
  const std::string dead = std::to_string(DeadPid());
  const fs::path orphan = base / (".out.partial-" + dead + ".old");
  fs::create_directories(orphan);
  std::ofstream(orphan / "index.html") << "the previous report\n";
  std::ofstream(orphan / ".mvemcal-report") << "x\n";
  const fs::path abandoned = base / (".out.partial-" + dead);
  fs::create_directories(abandoned);
  const fs::path live = base / (".out.partial-" + std::to_string(::getpid() == 1 ? 2 : 1));
  fs::create_directories(live);  // PID 1 (or 2) is alive
  const fs::path huge = base / ".out.partial-99999999999999999999999";
  fs::create_directories(huge);
  {
    StagedDirectory staged(target.string());
    EXPECT_EQ(testing::ReadFile((target / "index.html").string()), "the previous report\n");
    EXPECT_FALSE(fs::exists(orphan));
    EXPECT_FALSE(fs::exists(abandoned));
    EXPECT_TRUE(fs::exists(live));
    EXPECT_TRUE(fs::exists(huge));  // not a PID: not ours to judge
    std::ofstream(staged.path() / "index.html") << "the new report\n";
    std::vector<std::string> written;
    staged.Commit(&written);
  }
  EXPECT_EQ(testing::ReadFile((target / "index.html").string()), "the new report\n");
  for (const auto& e : fs::directory_iterator(base)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "out" || e.path() == live || e.path() == huge) << name;
  }
}

}  // namespace
}  // namespace mvemcal
