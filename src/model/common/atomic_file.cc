#include "model/common/atomic_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "model/common/error.h"
#include "model/common/output_path.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// The mode a new file gets from open(..., 0666): the process's umask applied, read from
// /proc/self/status (umask(2) cannot read it without changing it, which is not thread-safe);
// 022 where that is unavailable.
mode_t NewFileMode() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("Umask:", 0) == 0) {
      return static_cast<mode_t>(0666 & ~std::stoul(line.substr(6), nullptr, 8));
    }
  }
  return 0644;
}

// The name of a temporary of `target` but its last six characters (mkstemp's).
std::string TemporaryPrefix(const std::string& target) { return target + ".mvemcal-tmp."; }

// The temporaries of `target` ("NAME.mvemcal-tmp.XXXXXX", this user's) whose writer is gone:
// their lock is free. A live writer holds its lock from creation to rename, so only dead ones
// are removed.
void RemoveDeadTemporaries(const fs::path& target) {
  const std::string prefix = TemporaryPrefix(target.filename().string());
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() != prefix.size() + 6 || name.rfind(prefix, 0) != 0) continue;
    const int fd = ::open(e.path().c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (fd < 0) continue;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_uid == ::geteuid() &&
        ::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      ::unlink(e.path().c_str());
    }
    ::close(fd);
  }
}

// A new temporary beside `target`, created, locked and still linked (a concurrent cleanup
// that found it before the lock was taken may have removed it: then another is made).
int LockedTemporary(const std::string& target, std::string* name) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    std::string pattern = TemporaryPrefix(target) + "XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    const int fd = ::mkostemp(buffer.data(), O_CLOEXEC);  // not inherited by gnuplot
    if (fd < 0) return -1;
    struct stat st {};
    if (::flock(fd, LOCK_EX) == 0 && ::fstat(fd, &st) == 0 && st.st_nlink > 0) {
      *name = buffer.data();
      return fd;
    }
    ::close(fd);
  }
  errno = EAGAIN;
  return -1;
}

}  // namespace

void SyncPath(const std::string& path) {
  const int fd = ::open(path.empty() ? "." : path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string target = ResolveOutputFile("cannot write the output file", path);
  // A replaced file keeps its mode; a new one gets the umask's.
  struct stat existing {};
  const mode_t mode =
      ::stat(target.c_str(), &existing) == 0 ? (existing.st_mode & 07777) : NewFileMode();
  RemoveDeadTemporaries(target);
  std::string temporary;
  const int fd = LockedTemporary(target, &temporary);
  if (fd < 0) {
    throw InputError(path, 0, 0,
                     std::string("cannot write the output file: ") + std::strerror(errno));
  }
  auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    ::close(fd);
    throw InputError(path, 0, 0, std::string(what) + ": " + reason);
  };
  ::fchmod(fd, mode);  // mkstemp's 0600 would hide the output from the user's group
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("failed while writing the output file");
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) fail("failed while syncing the output file");
  // Renamed while still locked, so no cleanup can take it for a dead writer's.
  if (std::rename(temporary.c_str(), target.c_str()) != 0) {
    fail("cannot move the output file into place");
  }
  if (::close(fd) != 0) {
    throw InputError(path, 0, 0,
                     std::string("failed while closing the output file: ") + std::strerror(errno));
  }
  SyncPath(fs::path(target).parent_path().string());
}

}  // namespace mvemcal
