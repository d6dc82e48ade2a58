#include "model/common/output_path.h"

#include <fmt/format.h>
#include <sys/stat.h>

#include <filesystem>
#include <system_error>

#include "model/common/error.h"
#include "model/common/read_file.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// A path as a comparable whole: symbolic links resolved where the path exists, the missing
// tail kept as written.
fs::path Resolved(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? fs::absolute(path, ec).lexically_normal() : p;
}

}  // namespace

std::string ResolveOutputFile(const std::string& option, const std::string& path) {
  struct stat link {};
  if (::lstat(path.c_str(), &link) != 0) return path;  // a new file (or one the write names)
  std::string target = path;
  if (S_ISLNK(link.st_mode)) {
    std::error_code ec;
    const fs::path resolved = fs::canonical(path, ec);
    if (ec) {
      throw InputError(fmt::format(
          "{}: '{}' is a symbolic link to a file that does not exist: give the file itself", option,
          Printable(path)));
    }
    target = resolved.string();
  }
  struct stat file {};
  if (::stat(target.c_str(), &file) == 0 && !S_ISREG(file.st_mode)) {
    throw InputError(
        fmt::format("{}: '{}' is {}: give a regular file (mvemcal writes over nothing else)",
                    option, Printable(path), FileKindOf(file.st_mode)));
  }
  return target;
}

void CheckOutputFile(const std::string& option, const std::string& path,
                     const std::vector<std::string>& inputs) {
  const std::string target = ResolveOutputFile(option, path);
  struct stat out {};
  if (::stat(target.c_str(), &out) != 0) return;  // a new file is no input
  for (const std::string& input : inputs) {
    struct stat in {};
    if (::stat(input.c_str(), &in) == 0 && in.st_dev == out.st_dev && in.st_ino == out.st_ino) {
      throw InputError(fmt::format(
          "{}: '{}' is also an input ('{}'): writing it would replace what was read; give "
          "another file",
          option, Printable(path), Printable(input)));
    }
  }
}

void CheckOutputDirectory(const std::string& option, const std::string& path,
                          const std::vector<std::string>& inputs) {
  const fs::path dir = Resolved(path);
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (!fs::exists(input, ec)) continue;
    const fs::path inside = Resolved(input).lexically_relative(dir);
    if (!inside.empty() && *inside.begin() != "..") {
      throw InputError(fmt::format(
          "{}: '{}' {} the input '{}', which replacing the directory would remove; give "
          "another directory",
          option, Printable(path), inside == "." ? "is" : "holds", Printable(input)));
    }
  }
}

}  // namespace mvemcal
