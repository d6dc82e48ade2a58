#pragma once
// A directory written whole or not at all (the reports of `run`, `compare`, `validate` and
// `fit --report`), beside the atomic writer of single files (atomic_file.h).

#include <filesystem>
#include <string>
#include <vector>

namespace mvemcal {

// A report directory written whole or not at all: files go into a hidden sibling of
// `target` (".NAME.partial-PID"), which Commit moves into place (the previous report is
// moved aside first and removed after, or put back if the move fails); without Commit the
// destructor removes it. An InputError, before anything is written, for a target that is a
// file, a symbolic link, the working directory or one it lies in, or a non-empty directory
// that is not a report (reports carry a ".mvemcal-report" file): nothing but a report is
// ever replaced.
class StagedDirectory {
 public:
  explicit StagedDirectory(const std::string& target);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }
  // Moves the staged files into place and rewrites `written` (staged paths) to their final
  // paths.
  void Commit(std::vector<std::string>* written);

 private:
  std::filesystem::path target_, path_;
  std::string shown_;  // the target as given, for the paths reported
  bool committed_ = false;
};

}  // namespace mvemcal
