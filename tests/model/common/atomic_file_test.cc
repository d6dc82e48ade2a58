// The atomic writer: a file is replaced whole or not at all. Concurrent writers of one path
// each use a temporary of their own (a fixed PATH.tmp let one writer rename away another's
// half-written file), the result is one writer's text entire, and no temporary is left.

#include "model/common/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "common/test_util.h"
#include "model/common/error.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::ReadFile;
using testing::TemporaryLeftBeside;

TEST(AtomicFile, ConcurrentWritersLeaveOneWholeText) {
  const fs::path dir = fs::path(::testing::TempDir()) / "atomic_file_concurrent";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "out.json").string();
  constexpr int kWriters = 6;
  std::vector<std::string> texts;
  for (int w = 0; w < kWriters; ++w) texts.push_back(std::string(1 << 18, static_cast<char>('a' + w)));
  std::vector<std::string> errors(kWriters);
  std::vector<std::thread> threads;
  for (int w = 0; w < kWriters; ++w) {
    threads.emplace_back([&, w] {
      for (int k = 0; k < 20; ++k) {
        try {
          WriteFileAtomically(path, texts[static_cast<size_t>(w)]);
        } catch (const std::exception& e) {
          errors[static_cast<size_t>(w)] = e.what();
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::string& e : errors) EXPECT_TRUE(e.empty()) << e;
  const std::string result = ReadFile(path);
  ASSERT_EQ(result.size(), texts[0].size());
  EXPECT_EQ(result, std::string(result.size(), result[0]));
  EXPECT_FALSE(TemporaryLeftBeside(path));
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  const mode_t mask = ::umask(0);  // the threads are done
  ::umask(mask);
  EXPECT_EQ(st.st_mode & 0777, 0666u & ~mask);
  // A replaced file keeps its mode.
  ASSERT_EQ(::chmod(path.c_str(), 0600), 0);
  WriteFileAtomically(path, "again");
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
}

TEST(AtomicFile, FailuresLeaveTheOldFileAndNoTemporary) {
  const fs::path dir = fs::path(::testing::TempDir()) / "atomic_file_failures";
  fs::remove_all(dir);
  fs::create_directories(dir / "a_directory");
  const std::string over_dir = (dir / "a_directory").string();
  EXPECT_NE(ErrorOf<InputError>([&] { WriteFileAtomically(over_dir, "x"); }).find("is a directory"),
            std::string::npos);
  EXPECT_TRUE(fs::is_directory(over_dir));
  const std::string nowhere = (dir / "missing" / "out.csv").string();
  EXPECT_NE(ErrorOf<InputError>([&] { WriteFileAtomically(nowhere, "x"); }).find(nowhere),
            std::string::npos);
  EXPECT_FALSE(TemporaryLeftBeside(over_dir));
  const std::string path = (dir / "kept.csv").string();
  WriteFileAtomically(path, "old\n");
  WriteFileAtomically(path, "new\n");
  EXPECT_EQ(ReadFile(path), "new\n");
  EXPECT_FALSE(TemporaryLeftBeside(path));
}

}  // namespace
}  // namespace mvemcal
