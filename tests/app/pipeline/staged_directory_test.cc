// StagedDirectory among writers that die or run beside each other: a second writer of the
// same target is refused while the first is alive (a lock, not a PID, so it holds across
// PID namespaces, where two writers may share a PID); once the first is killed (SIGKILL, no
// cleanup), the next writer removes what it left (its staging directory and its lock file)
// and puts back the previous report that a writer killed between the fallback commit's two
// renames left as .NAME.partial-X.old with no report in place.

#include <gtest/gtest.h>
#include <signal.h>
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

// A child process writing `target` through a StagedDirectory, alive (and holding its lock)
// once this returns; -1 if it could not start.
pid_t LiveWriter(const fs::path& target) {
  int ready[2];
  if (::pipe(ready) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(ready[0]);
    StagedDirectory staged(target.string());
    std::ofstream(staged.path() / "index.html") << "the killed writer's\n";
    const char byte = 1;
    if (::write(ready[1], &byte, 1) != 1) ::_exit(1);
    for (;;) ::pause();
  }
  ::close(ready[1]);
  char byte = 0;
  const bool started = ::read(ready[0], &byte, 1) == 1;
  ::close(ready[0]);
  return started ? pid : -1;
}

TEST(StagedDirectory, RefusesASecondWriterAndClearsWhatAKilledOneLeft) {
  const fs::path base = fs::path(::testing::TempDir()) / "staged_directory";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path target = base / "out";
  const pid_t writer = LiveWriter(target);
  ASSERT_GT(writer, 0);
  EXPECT_NE(testing::ErrorOf<InputError>([&] {
              StagedDirectory second(target.string());
            }).find("another mvemcal is writing"),
            std::string::npos);
  ::kill(writer, SIGKILL);
  ::waitpid(writer, nullptr, 0);
  size_t left = 0;  // its staging directory and its lock
  for (const auto& e : fs::directory_iterator(base)) left += e.path().filename() != "out";
  EXPECT_EQ(left, 2u);

  const fs::path orphan = base / ".out.partial-Ab12Cd.old";
  fs::create_directories(orphan);
  std::ofstream(orphan / "index.html") << "the previous report\n";
  std::ofstream(orphan / ".mvemcal-report") << "x\n";
  {
    StagedDirectory staged(target.string());
    EXPECT_EQ(testing::ReadFile((target / "index.html").string()), "the previous report\n");
    std::ofstream(staged.path() / "index.html") << "the new report\n";
    staged.Commit();
  }
  EXPECT_EQ(testing::ReadFile((target / "index.html").string()), "the new report\n");
  for (const auto& e : fs::directory_iterator(base)) {
    EXPECT_EQ(e.path().filename(), "out") << "left behind: " << e.path();
  }
}

}  // namespace
}  // namespace mvemcal
