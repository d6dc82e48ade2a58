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

inline void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  if (std::filesystem::is_directory(target)) {
    throw InputError(path, 0, 0, "is a directory: cannot write the output file over it");
  }
  std::string pattern = path + ".tmp.XXXXXX";
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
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
  ::fchmod(fd, 0644);  // mkstemp's 0600 would hide the output from the user's group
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
