#include "model/common/staged_directory.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "model/common/error.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

// Every report carries this file, so a later run knows the directory it replaces is one.
constexpr const char* kReportMarker = ".mvemcal-report";

bool IsReport(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / kReportMarker, ec)) return true;
  // Reports written before the marker.
  return fs::exists(dir / "index.html", ec) && fs::exists(dir / "parameters.json", ec) &&
         fs::exists(dir / "summary.md", ec);
}

// What runs killed before their commit left beside target: their staging directories
// (.NAME.partial-PID, and .old), whose process is gone. A live run's are left alone. A .old
// with no report in place is the previous report of a run killed between the two renames of
// the fallback commit: it is put back, not removed.
void RemoveAbandonedStaging(const fs::path& target) {
  const std::string prefix = "." + target.filename().string() + ".partial-";
  std::error_code ec;
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(target.parent_path(), ec)) found.push_back(e.path());
  for (const fs::path& p : found) {
    const std::string name = p.filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    long pid = 0;
    const auto [end, err] = std::from_chars(rest.data(), rest.data() + rest.size(), pid);
    const std::string suffix(end, rest.data() + rest.size());
    if (err != std::errc() || pid <= 0 || (!suffix.empty() && suffix != ".old")) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive
    if (suffix == ".old" && !fs::exists(target, ec)) {
      fs::rename(p, target, ec);
    } else {
      fs::remove_all(p, ec);
    }
  }
}

}  // namespace

StagedDirectory::StagedDirectory(const std::string& target) {
  if (target.empty()) throw InputError("--out: give a directory");
  std::error_code ec;
  fs::path t = fs::absolute(target, ec).lexically_normal();
  if (ec) throw InputError(fmt::format("--out: '{}': {}", target, ec.message()));
  if (t.filename().empty()) t = t.parent_path();  // a trailing slash
  shown_ = target;
  while (shown_.size() > 1 && shown_.back() == '/') shown_.pop_back();
  if (fs::is_symlink(t, ec)) {
    throw InputError(
        fmt::format("--out: '{}' is a symbolic link: give the directory it points to", target));
  }
  if (fs::exists(t, ec) && !fs::is_directory(t, ec)) {
    throw InputError(fmt::format("--out: '{}' is a file, not a directory", target));
  }
  // Replacing the working directory or one it lies in would remove it.
  const fs::path cwd = fs::current_path(ec).lexically_normal();
  const fs::path inside = cwd.lexically_relative(t);
  if (!t.has_relative_path() || (!inside.empty() && *inside.begin() != "..")) {
    throw InputError(fmt::format(
        "--out: '{}' holds the working directory: give a report directory of its own", target));
  }
  if (fs::exists(t, ec) && !fs::is_empty(t, ec) && !IsReport(t)) {
    throw InputError(fmt::format(
        "--out: '{}' exists and is not an mvemcal report (it has no {}): give a new or empty "
        "directory; a report directory is replaced whole",
        target, kReportMarker));
  }
  target_ = t;
  path_ = t.parent_path() / fmt::format(".{}.partial-{}", t.filename().string(), ::getpid());
  try {
    fs::create_directories(t.parent_path());
    RemoveAbandonedStaging(t);
    fs::remove_all(path_);
    fs::create_directories(path_);
  } catch (const fs::filesystem_error& e) {
    throw InputError(fmt::format("--out: cannot create '{}': {}", target, e.code().message()));
  }
  std::ofstream(path_ / kReportMarker) << "written by mvemcal; replaced whole by the next run\n";
}

StagedDirectory::~StagedDirectory() {
  std::error_code ec;
  if (!committed_) fs::remove_all(path_, ec);
}

void StagedDirectory::Commit(std::vector<std::string>* written) {
  std::error_code ec;
  if (fs::exists(target_)) {
    // One atomic exchange of the new report and the old (renameat2, Linux 3.15): at no
    // instant is there no report, or half of one. The old one, now at the staged path, goes.
    if (::renameat2(AT_FDCWD, path_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(path_, ec);
    } else {  // a file system without the exchange: two renames, the old kept until the end
      const fs::path old = path_.string() + ".old";
      fs::remove_all(old, ec);
      fs::rename(target_, old);
      try {
        fs::rename(path_, target_);
      } catch (...) {
        fs::rename(old, target_, ec);  // the previous report back in place
        throw;
      }
      fs::remove_all(old, ec);
    }
  } else {
    fs::rename(path_, target_);
  }
  committed_ = true;
  const std::string from = path_.string();
  for (std::string& w : *written) {
    if (w.rfind(from, 0) == 0) w = shown_ + w.substr(from.size());
  }
}

}  // namespace mvemcal
