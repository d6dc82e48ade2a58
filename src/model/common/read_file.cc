#include "model/common/read_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "model/common/error.h"

namespace mvemcal {
namespace {

std::string Mebibytes(std::uint64_t bytes) {
  return fmt::format("{:.4g} MiB", static_cast<double>(bytes) / (1 << 20));
}

}  // namespace

const char* FileKindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

UniqueFile OpenInputFile(const std::string& path, const char* what, std::uint64_t max_bytes) {
  if (!IsUtf8(path)) {
    throw InputError(path, 0, 0,
                     fmt::format("the name of the {} is not UTF-8: rename it (results record "
                                 "their inputs' names as JSON text)",
                                 what));
  }
  // Non-blocking, so that opening a FIFO with no writer returns and fstat can refuse it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw InputError(path, 0, 0, fmt::format("cannot open the {}: {}", what, std::strerror(errno)));
  }
  struct stat st {};
  std::string why;
  if (::fstat(fd, &st) != 0) {
    why = fmt::format("cannot read the {}: {}", what, std::strerror(errno));
  } else if (!S_ISREG(st.st_mode)) {
    why = fmt::format("the {} is {}: expected a regular file of at most {}", what,
                      FileKindOf(st.st_mode), Mebibytes(max_bytes));
  } else if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    why = fmt::format("the {} is {}, above the limit of {} for it", what,
                      Mebibytes(static_cast<std::uint64_t>(st.st_size)), Mebibytes(max_bytes));
  }
  std::FILE* file = why.empty() ? ::fdopen(fd, "rb") : nullptr;
  if (file == nullptr) {
    if (why.empty()) why = fmt::format("cannot read the {}: {}", what, std::strerror(errno));
    ::close(fd);
    throw InputError(path, 0, 0, why);
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return UniqueFile(file);
}

std::string ReadInputFile(const std::string& path, const char* what, std::uint64_t max_bytes) {
  const UniqueFile file = OpenInputFile(path, what, max_bytes);
  std::string text;
  char buffer[1 << 16];
  size_t got = 0;
  while ((got = std::fread(buffer, 1, sizeof(buffer), file.get())) > 0) {
    if (text.size() + got > max_bytes) {
      throw InputError(path, 0, 0,
                       fmt::format("the {} grew above the limit of {} for it while it was read",
                                   what, Mebibytes(max_bytes)));
    }
    text.append(buffer, got);
  }
  if (std::ferror(file.get())) {
    throw InputError(path, 0, 0, fmt::format("cannot read the {}: {}", what, std::strerror(errno)));
  }
  return text;
}

}  // namespace mvemcal
