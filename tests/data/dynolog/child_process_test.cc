// The child process that reads MATLAB 7.3 files: its result comes back, and its crash,
// hang, exception or stderr never reaches the parent; the columns' byte form round-trips
// and every truncation of it is refused.

#include "data/dynolog/child_process.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <stdexcept>
#include <string>

#include "data/dynolog/mat_columns.h"

namespace mvemcal::dynolog {
namespace {

std::string RunChild(const std::function<std::string()>& work, const ChildLimits& limits,
                     bool* ok) {
  std::string output, why;
  ::testing::internal::CaptureStderr();
  *ok = RunInChild(work, limits, &output, &why);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  return *ok ? output : why;
}

TEST(ChildProcess, ReturnsTheOutputAndKeepsStderrAway) {
  bool ok = false;
  const std::string big(1 << 20, 'x');  // more than a pipe holds
  EXPECT_EQ(RunChild(
                [&] {
                  std::fprintf(stderr, "HDF5-DIAG: error\n");
                  return big;
                },
                {}, &ok),
            big);
  EXPECT_TRUE(ok);
}

TEST(ChildProcess, ACrashAnExceptionOrAHangIsAReason) {
  bool ok = true;
  EXPECT_EQ(RunChild(
                []() -> std::string {
                  std::raise(SIGSEGV);
                  return "";
                },
                {}, &ok),
            "crashed (signal 11)");
  EXPECT_FALSE(ok);
  EXPECT_EQ(RunChild([]() -> std::string { throw std::runtime_error("x"); }, {}, &ok),
            "ended with status 70");
  ChildLimits brief;
  brief.wall_seconds = 1;
  EXPECT_EQ(RunChild(
                [] {
                  ::sleep(30);
                  return std::string();
                },
                brief, &ok),
            "ran out of time");
  brief.wall_seconds = 30;
  brief.cpu_seconds = 1;
  EXPECT_EQ(RunChild(
                [] {
                  for (volatile unsigned i = 0;; i = i + 1) {  // unsigned: no overflow
                  }
                  return std::string();
                },
                brief, &ok),
            "ran out of time");
  // A child that ignores SIGXCPU is killed by the hard limit (SIGKILL) a second later: out of
  // time too, not "crashed (signal 9)".
  EXPECT_EQ(RunChild(
                [] {
                  std::signal(SIGXCPU, SIG_IGN);
                  for (volatile unsigned i = 0;; i = i + 1) {
                  }
                  return std::string();
                },
                brief, &ok),
            "ran out of time");
  brief.max_output = 100;
  EXPECT_EQ(RunChild([] { return std::string(1000, 'x'); }, brief, &ok),
            "wrote more than its output limit");
}

size_t OpenFds() {
  const auto fds = std::filesystem::directory_iterator("/proc/self/fd");
  return static_cast<size_t>(std::distance(begin(fds), end(fds)));
}

// The parent's reading throws (as growing the output may, with bad_alloc) while the child is
// blocked writing the rest of 1 MiB to the pipe: the child is killed and reaped and the
// pipe's end closed, not left behind.
TEST(ChildProcess, AThrowWhileReadingLeavesNoChildAndNoDescriptor) {
  const size_t before = OpenFds();
  pid_t pid = 0;
  std::string output, why;
  const auto work = [] { return std::to_string(::getpid()) + " " + std::string(1 << 20, 'x'); };
  const auto reading = [&](std::string_view piece) {
    pid = static_cast<pid_t>(std::stol(std::string(piece.substr(0, 12))));
    throw std::runtime_error("injected");
  };
  EXPECT_THROW(RunInChild(work, {}, &output, &why, reading), std::runtime_error);
  ASSERT_GT(pid, 0);
  int status = 0;
  errno = 0;
  const pid_t waited = ::waitpid(pid, &status, WNOHANG);
  EXPECT_EQ(waited, -1) << "the child is still there";
  EXPECT_EQ(errno, ECHILD);  // reaped: no child of that id
  if (waited == 0) {  // left behind by the old code: kill it, not to leave a process
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  EXPECT_FALSE(std::filesystem::exists("/proc/" + std::to_string(pid)));
  EXPECT_EQ(OpenFds(), before);
}

TEST(MatColumns, RoundTripsAndRefusesEveryTruncation) {
  MatColumns c;
  c.columns = {{"EngSpd", {1000, 2000.5}}, {"Data.MAP", {}}};
  c.unusable = {{"M", "is a 2x3 matrix, not a vector"}};
  c.metadata = {"comment: cell 4"};
  const std::string bytes = Serialize(c);
  MatColumns back;
  ASSERT_TRUE(Parse(bytes, &back));
  EXPECT_EQ(back.columns[0].values, c.columns[0].values);
  EXPECT_EQ(back.columns[1].name, "Data.MAP");
  EXPECT_EQ(back.unusable, c.unusable);
  EXPECT_EQ(back.metadata, c.metadata);
  for (size_t n = 0; n < bytes.size(); ++n) {
    MatColumns cut;
    EXPECT_FALSE(Parse(bytes.substr(0, n), &cut)) << n;
  }
  EXPECT_FALSE(Parse(bytes + "x", &back));
  std::string huge = bytes;
  huge[8] = '\xff';  // a column count no stream holds
  EXPECT_FALSE(Parse(huge, &back));
}

}  // namespace
}  // namespace mvemcal::dynolog
