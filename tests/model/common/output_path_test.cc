// Output paths against inputs, over every pair of a set of paths built so that which ones
// name the same file, and which are not regular files, is known by construction: a file, its
// hard link, a symbolic link to it, a link to that link, other spellings of its path; a
// second file; a FIFO, a character device, a directory, a link to a directory, a dangling
// link and a new name. An output is refused exactly when it is not a regular file (or a link
// to one) that may be created or replaced, or when it is the same file as an input; a
// directory output exactly when an input lies in it. The writer writes through a link and
// never replaces what is not a regular file.

#include "model/common/output_path.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/test_util.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

struct Named {
  std::string path;
  int file;       // which file it names: 1 (a), 2 (b), 0 for none of them
  bool writable;  // a regular file or a new name: an output may go there
};

class OutputPathTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / "output_path_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "d");
    std::ofstream(dir_ / "a") << "a\n";
    std::ofstream(dir_ / "b") << "b\n";
    std::ofstream(dir_ / "d" / "x") << "x\n";
    fs::create_hard_link(dir_ / "a", dir_ / "a_hard");
    fs::create_symlink(dir_ / "a", dir_ / "a_link");
    fs::create_symlink("a_link", dir_ / "a_link_link");  // relative, through the other link
    fs::create_symlink(dir_ / "missing", dir_ / "dangling");
    fs::create_directory_symlink(dir_ / "d", dir_ / "d_link");
    ASSERT_EQ(::mkfifo((dir_ / "fifo").c_str(), 0600), 0);
    const std::string p = dir_.string();
    paths_ = {{p + "/a", 1, true},           {p + "/a_hard", 1, true},   {p + "/a_link", 1, true},
              {p + "/a_link_link", 1, true}, {p + "/./a", 1, true},      {p + "/d/../a", 1, true},
              {p + "/d_link/../a", 1, true}, {p + "/b", 2, true},        {p + "/new.json", 0, true},
              {p + "/fifo", 0, false},       {"/dev/null", 0, false},    {p + "/d", 0, false},
              {p + "/d_link", 0, false},     {p + "/dangling", 0, false}};
  }
  fs::path dir_;
  std::vector<Named> paths_;
};

TEST_F(OutputPathTest, AnOutputFileIsRefusedExactlyWhenItIsAnInputOrNotARegularFile) {
  for (const Named& out : paths_) {
    for (const Named& in : paths_) {
      if (in.path == "/dev/null" || in.file == 0) continue;  // inputs: the files a and b
      const bool refused = !out.writable || (out.file != 0 && out.file == in.file);
      bool threw = false;
      try {
        CheckOutputFile("--out", out.path, {in.path});
      } catch (const InputError& e) {
        threw = true;
        EXPECT_NE(std::string(e.what()).find("--out"), std::string::npos) << e.what();
      }
      EXPECT_EQ(threw, refused) << "out " << out.path << ", in " << in.path;
    }
  }
}

TEST_F(OutputPathTest, AnOutputDirectoryIsRefusedExactlyWhenAnInputLiesInIt) {
  const std::string p = dir_.string();
  struct Case {
    std::string out, in;
    bool refused;
  };
  for (const Case& c : std::vector<Case>{{p + "/d", p + "/d/x", true},
                                         {p + "/d_link", p + "/d/x", true},
                                         {p + "/d", p + "/d_link/x", true},
                                         {p + "/d", p + "/d", true},
                                         {p, p + "/d/x", true},
                                         {p + "/d", p + "/a", false},
                                         {p + "/d/new", p + "/d/x", false},
                                         {p + "/dd", p + "/d/x", false}}) {
    bool threw = false;
    try {
      CheckOutputDirectory("--out", c.out, {c.in});
    } catch (const InputError&) {
      threw = true;
    }
    EXPECT_EQ(threw, c.refused) << "out " << c.out << ", in " << c.in;
  }
}

TEST_F(OutputPathTest, TheWriterWritesThroughALinkAndReplacesNothingElse) {
  WriteFileAtomically((dir_ / "a_link_link").string(), "new\n");
  EXPECT_TRUE(fs::is_symlink(dir_ / "a_link_link"));
  EXPECT_TRUE(fs::is_symlink(dir_ / "a_link"));
  EXPECT_EQ(testing::ReadFile((dir_ / "a").string()), "new\n");
  // A hard link is another name of the old file, which the rename leaves as it was.
  EXPECT_EQ(testing::ReadFile((dir_ / "a_hard").string()), "a\n");
  for (const std::string& special : {(dir_ / "fifo").string(), std::string("/dev/null"),
                                     (dir_ / "dangling").string(), (dir_ / "d").string()}) {
    EXPECT_THROW(WriteFileAtomically(special, "x"), InputError) << special;
  }
  EXPECT_TRUE(fs::is_fifo(dir_ / "fifo"));
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

TEST_F(OutputPathTest, AKilledWritersTemporaryIsRemovedByTheNextWriteALiveOnesIsNot) {
  // A temporary as a writer killed before its rename leaves it (its lock went with it); a
  // live writer's (locked, here by this process through another descriptor) is left alone,
  // and so is a file of a name like it that is not a temporary.
  const fs::path dead = dir_ / "b.mvemcal-tmp.AbC123";
  const fs::path live = dir_ / "b.mvemcal-tmp.XyZ789";
  const fs::path mine = dir_ / "b.tmp.backup";
  for (const fs::path& p : {dead, live, mine}) std::ofstream(p) << "partial";
  const int held = ::open(live.c_str(), O_RDONLY);
  ASSERT_GE(held, 0);
  ASSERT_EQ(::flock(held, LOCK_EX), 0);
  WriteFileAtomically((dir_ / "b").string(), "b2\n");
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(mine));
  ::close(held);
  EXPECT_EQ(testing::ReadFile((dir_ / "b").string()), "b2\n");
  WriteFileAtomically((dir_ / "b").string(), "b3\n");  // its writer gone now
  EXPECT_FALSE(testing::TemporaryLeftBeside((dir_ / "b").string()));
}

}  // namespace
}  // namespace mvemcal
