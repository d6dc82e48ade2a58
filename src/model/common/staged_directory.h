#pragma once
// A directory written whole or not at all (the reports of `run`, `compare`, `validate` and
// `fit --report`; the datasets of `generate-dataset`), beside the atomic writer of single
// files (atomic_file.h).

#include <filesystem>
#include <string>
#include <vector>

namespace mvemcal {

// A directory written whole or not at all: files go into a hidden sibling of `target`
// (".NAME.partial-XXXXXX", a name of its own: mkdtemp), which Commit syncs to the disk and
// moves into place (exchanged with the previous directory, which then goes); without Commit
// the destructor removes it. An InputError, before anything is written, for a target that is
// a file, a symbolic link, the working directory or one it lies in, or a non-empty directory
// that is not of the kind written (reports carry a ".mvemcal-report" file, generated datasets
// a ".mvemcal-dataset" file): nothing but a report replaces a report, a dataset a dataset.
//
// The writer holds a lock on the target (flock of ".NAME.lock" beside it, removed at the end)
// from construction to destruction: a second writer of the same target, in this process
// namespace or another one on the same volume, is refused while the first is alive, and the
// staging directories that killed writers left are removed by the next one, since no live
// writer can own them while the lock is held.
class StagedDirectory {
 public:
  enum class Kind { kReport, kDataset };

  explicit StagedDirectory(const std::string& target, Kind kind = Kind::kReport);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }
  // Moves the staged files into place and rewrites `written` (staged paths; may be null) to
  // their final paths.
  void Commit(std::vector<std::string>* written = nullptr);

 private:
  void Release();  // the staging (unless committed) removed, the lock let go

  std::filesystem::path target_, path_, lock_path_;
  std::string shown_;  // the target as given, for the paths reported
  int lock_ = -1;      // the open, locked ".NAME.lock"
  bool committed_ = false;
};

}  // namespace mvemcal
