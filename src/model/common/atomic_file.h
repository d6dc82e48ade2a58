#pragma once
// Writes a whole file or nothing: the text goes to a temporary file of a name of its own
// beside PATH (mkstemp: two writers never share one), is synced to the disk, and a rename
// puts it in place; the directory is synced after the rename. An error, a crash or a power
// cut therefore leaves either the old file or the new one, never a part of it.

#include <fcntl.h>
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

namespace mvemcal {

// fsync of a directory, so a rename in it survives a power cut (best effort: some file
// systems refuse to open directories for this, which loses nothing else).
inline void SyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// The mode a new file gets from open(..., 0666): the process's umask applied, read from
// /proc/self/status (umask(2) cannot read it without changing it, which is not thread-safe);
// 022 where that is unavailable.
inline mode_t NewFileMode() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("Umask:", 0) == 0) {
      return static_cast<mode_t>(0666 & ~std::stoul(line.substr(6), nullptr, 8));
    }
  }
  return 0644;
}

inline void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  std::error_code ec;
  if (std::filesystem::is_directory(target, ec)) {
    throw InputError(path, 0, 0, "is a directory: cannot write the output file over it");
  }
  // A replaced file keeps its mode; a new one gets the umask's.
  struct stat existing {};
  const mode_t mode = ::stat(path.c_str(), &existing) == 0 ? (existing.st_mode & 07777)
                                                           : NewFileMode();
  std::string pattern = path + ".tmp.XXXXXX";
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = ::mkostemp(name.data(), O_CLOEXEC);  // not inherited by gnuplot
  if (fd < 0) {
    throw InputError(path, 0, 0,
                     std::string("cannot write the output file: ") + std::strerror(errno));
  }
  const std::string temporary(name.data());
  auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    std::remove(temporary.c_str());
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
  if (::close(fd) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    throw InputError(path, 0, 0, "failed while closing the output file: " + reason);
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    throw InputError(path, 0, 0, "cannot move the output file into place: " + reason);
  }
  SyncDirectory(target.parent_path().string());
}

}  // namespace mvemcal
