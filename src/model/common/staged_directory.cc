#include "model/common/staged_directory.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "model/common/atomic_file.h"
#include "model/common/error.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

struct KindText {
  const char* marker;  // the file every directory of the kind carries
  const char* noun;
};

KindText TextOf(StagedDirectory::Kind kind) {
  if (kind == StagedDirectory::Kind::kDataset) return {".mvemcal-dataset", "generated dataset"};
  return {".mvemcal-report", "mvemcal report"};
}

bool IsOfKind(const fs::path& dir, StagedDirectory::Kind kind) {
  std::error_code ec;
  if (fs::exists(dir / TextOf(kind).marker, ec)) return true;
  if (kind == StagedDirectory::Kind::kDataset) {  // datasets generated before the marker
    std::ifstream readme(dir / "README.md");
    const std::string text((std::istreambuf_iterator<char>(readme)), {});
    return fs::exists(dir / "truth.json", ec) &&
           text.find("mvemcal generate-dataset") != std::string::npos;
  }
  return fs::exists(dir / "index.html", ec) && fs::exists(dir / "parameters.json", ec) &&
         fs::exists(dir / "summary.md", ec);  // reports written before the marker
}

// What writers killed before their commit left beside target (their staging directories,
// and .old ones), removed while the target's lock is held, so that no live writer owns any.
// A .old with no directory in place is the previous one of a writer killed between the two
// renames of the fallback commit: it is put back, not removed.
void RemoveAbandonedStaging(const fs::path& target) {
  const std::string prefix = "." + target.filename().string() + ".partial-";
  std::error_code ec;
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(target.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    // mkdtemp's six characters, and ".old" after them: not a staging of another target
    // whose name begins like this one's (".NAME.partial-X.partial-XXXXXX").
    const size_t rest = name.size() - std::min(name.size(), prefix.size());
    if (name.rfind(prefix, 0) == 0 &&
        (rest == 6 || (rest == 10 && name.substr(name.size() - 4) == ".old"))) {
      found.push_back(e.path());
    }
  }
  for (const fs::path& p : found) {
    const bool old = p.extension() == ".old";
    if (old && !fs::exists(target, ec)) {
      fs::rename(p, target, ec);
    } else {
      fs::remove_all(p, ec);
    }
  }
}

// The lock of `lock` taken (a file created if missing), or -1 with errno (EWOULDBLOCK: held
// by another writer). The holder removes the file before it lets go, so a lock taken on a
// file that is no longer the one at `lock` is given up and taken again on the new one.
int TakeLock(const fs::path& lock) {
  for (;;) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) return -1;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      ::close(fd);
      errno = error;
      return -1;
    }
    struct stat held {
    }, now{};
    if (::fstat(fd, &held) == 0 && ::stat(lock.c_str(), &now) == 0 && held.st_ino == now.st_ino &&
        held.st_dev == now.st_dev) {
      return fd;
    }
    ::close(fd);
  }
}

// Every file and directory below `dir`, and `dir`, synced to the disk.
void SyncTree(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec) || e.is_directory(ec)) SyncPath(e.path().string());
  }
  SyncPath(dir.string());
}

}  // namespace

StagedDirectory::StagedDirectory(const std::string& target, Kind kind) {
  const KindText text = TextOf(kind);
  if (target.empty()) throw InputError("--out: give a directory");
  std::error_code ec;
  fs::path t = fs::absolute(target, ec).lexically_normal();
  if (ec) throw InputError(fmt::format("--out: '{}': {}", Printable(target), ec.message()));
  if (t.filename().empty()) t = t.parent_path();  // a trailing slash
  shown_ = target;
  while (shown_.size() > 1 && shown_.back() == '/') shown_.pop_back();
  const std::string name = Printable(target);
  if (fs::is_symlink(t, ec)) {
    throw InputError(
        fmt::format("--out: '{}' is a symbolic link: give the directory it points to", name));
  }
  if (fs::exists(t, ec) && !fs::is_directory(t, ec)) {
    throw InputError(fmt::format("--out: '{}' is a file, not a directory", name));
  }
  // Replacing the working directory or one it lies in would remove it.
  const fs::path cwd = fs::current_path(ec).lexically_normal();
  const fs::path inside = cwd.lexically_relative(t);
  if (!t.has_relative_path() || (!inside.empty() && *inside.begin() != "..")) {
    throw InputError(
        fmt::format("--out: '{}' holds the working directory: give a directory of its own", name));
  }
  if (fs::exists(t, ec) && !fs::is_empty(t, ec) && !IsOfKind(t, kind)) {
    throw InputError(fmt::format(
        "--out: '{}' exists and is not an {} (it has no {}): give a new or empty directory; "
        "a {} is replaced whole",
        name, text.noun, text.marker, text.noun));
  }
  target_ = t;
  lock_path_ = t.parent_path() / ("." + t.filename().string() + ".lock");
  try {
    fs::create_directories(t.parent_path());
    lock_ = TakeLock(lock_path_);
    if (lock_ < 0 && errno == EWOULDBLOCK) {
      throw InputError(fmt::format(
          "--out: another mvemcal is writing '{}' (it holds {}): wait for it to end, or give "
          "another directory",
          name, Printable(lock_path_.filename().string())));
    }
    if (lock_ < 0) {
      throw fs::filesystem_error("lock", std::error_code(errno, std::generic_category()));
    }
    RemoveAbandonedStaging(t);
    std::string pattern =
        (t.parent_path() / ("." + t.filename().string() + ".partial-XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw fs::filesystem_error("mkdtemp", std::error_code(errno, std::generic_category()));
    }
    path_ = pattern;
    ::chmod(path_.c_str(), 0755);  // mkdtemp's 0700 would hide it from the group
    WriteFileAtomically(
        (path_ / text.marker).string(),
        fmt::format("written by mvemcal; a {} replaced whole by the next one\n", text.noun));
  } catch (const fs::filesystem_error& e) {
    Release();
    throw InputError(fmt::format("--out: cannot create '{}': {}", name, e.code().message()));
  } catch (...) {
    Release();
    throw;
  }
}

StagedDirectory::~StagedDirectory() { Release(); }

void StagedDirectory::Release() {
  std::error_code ec;
  if (!committed_ && !path_.empty()) fs::remove_all(path_, ec);
  if (lock_ >= 0) {
    ::unlink(lock_path_.c_str());  // while held: see TakeLock
    ::close(lock_);
    lock_ = -1;
  }
}

void StagedDirectory::Commit(std::vector<std::string>* written) {
  std::error_code ec;
  SyncTree(path_);
  if (fs::exists(target_)) {
    // One atomic exchange of the new directory and the old (renameat2, Linux 3.15): at no
    // instant is there none, or half of one. The old one, now at the staged path, goes.
    if (::renameat2(AT_FDCWD, path_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(path_, ec);
    } else {  // a file system without the exchange: two renames, the old kept until the end
      const fs::path old = path_.string() + ".old";
      fs::remove_all(old, ec);
      fs::rename(target_, old);
      try {
        fs::rename(path_, target_);
      } catch (...) {
        fs::rename(old, target_, ec);  // the previous directory back in place
        throw;
      }
      fs::remove_all(old, ec);
    }
  } else {
    fs::rename(path_, target_);
  }
  SyncPath(target_.parent_path().string());
  committed_ = true;
  if (written == nullptr) return;
  const std::string from = path_.string();
  for (std::string& w : *written) {
    if (w.rfind(from, 0) == 0) w = shown_ + w.substr(from.size());
  }
}

}  // namespace mvemcal
