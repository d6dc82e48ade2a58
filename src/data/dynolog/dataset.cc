#include "data/dynolog/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "model/common/error.h"
#include "data/dynolog/log_uses.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

struct LogEntry {
  std::string file;
  std::string columns;
  std::vector<std::string> feeds;
};

std::vector<LogEntry> Manifest(const std::string& dir, bool* from_manifest) {
  std::vector<LogEntry> logs;
  const fs::path manifest = fs::path(dir) / "manifest.json";
  *from_manifest = fs::exists(manifest);
  if (*from_manifest) {
    std::ifstream in(manifest);
    std::stringstream text;
    text << in.rdbuf();
    const nlohmann::json j = ParseJsonText(text.str(), manifest.string());
    if (!j.contains("logs") || !j["logs"].is_array()) {
      throw InputError(manifest.string(), 0, 0, "expected a \"logs\" array");
    }
    for (const auto& entry : j["logs"]) {
      LogEntry e;
      e.file = entry.value("file", "");
      e.columns = entry.value("columns", "");
      if (entry.contains("feeds")) e.feeds = entry["feeds"].get<std::vector<std::string>>();
      if (e.file.empty()) throw InputError(manifest.string(), 0, 0, "a log entry without \"file\"");
      logs.push_back(e);
    }
    return logs;
  }
  for (const auto& f : fs::directory_iterator(dir)) {
    if (f.path().extension() == ".csv") logs.push_back({f.path().filename().string(), "", {}});
  }
  std::sort(logs.begin(), logs.end(),
            [](const LogEntry& a, const LogEntry& b) { return a.file < b.file; });
  return logs;
}

// The quantities a log read from its file, the throttle as its angle (also where the file
// gives a position), not the ones defaulted from engine.json.
std::vector<std::string> ReadQuantities(const DynoLog& log) {
  std::vector<std::string> out;
  for (const LogColumn& c : log.columns) {
    if ((c.field != 0 || c.derived) && c.quantity != "throttle_position") {
      out.push_back(c.quantity);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The same measurements: the same quantities read from both files, as many rows, at least
// one measured response among them (not only the set points time, speed and angle), and
// every value within 1e-6 relative.
bool SameMeasurements(const DynoLog& a, const DynoLog& b) {
  if (a.rows() != b.rows()) return false;
  const std::vector<std::string> qa = ReadQuantities(a);
  if (qa != ReadQuantities(b)) return false;
  const bool measured = std::any_of(qa.begin(), qa.end(), [](const std::string& q) {
    return q != "time" && q != "engine_speed" && q != "throttle_angle" && q != "speed_setpoint";
  });
  if (!measured) return false;
  for (const std::string& q : qa) {
    const Column& x = a.at(q);
    const Column& y = b.at(q);
    for (size_t i = 0; i < x.size(); ++i) {
      if (std::abs(x[i] - y[i]) > 1e-6 * std::max(std::abs(x[i]), std::abs(y[i])) + 1e-12) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace

std::vector<DynoLog> Dataset::DistinctLogsFor(const std::string& slot,
                                              std::vector<std::string>* notes) const {
  std::vector<DynoLog> out;
  for (const DynoLog& log : LogsFor(slot)) {
    const auto twin = std::find_if(out.begin(), out.end(),
                                   [&](const DynoLog& o) { return SameMeasurements(o, log); });
    if (twin == out.end()) {
      out.push_back(log);
    } else if (notes != nullptr) {
      notes->push_back(fmt::format(
          "{}: {}: its {} rows repeat {} (the same measurements under other names or units); "
          "read once",
          slot, fs::path(log.path).filename().string(), log.rows(),
          fs::path(twin->path).filename().string()));
    }
  }
  return out;
}

std::vector<DynoLog> Dataset::LogsFor(const std::string& slot) const {
  std::vector<DynoLog> out;
  const auto it = by_slot.find(slot);
  if (it == by_slot.end()) return out;
  for (size_t i : it->second) out.push_back(logs[i]);
  return out;
}

Dataset LoadDataset(const std::string& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir, 0, 0, "not a dataset directory");
  Dataset d;
  d.directory = dir;
  d.name = fs::path(dir).lexically_normal().filename().string();
  if (d.name.empty() || d.name == ".")
    d.name = fs::path(dir).lexically_normal().parent_path().filename().string();
  d.engine = LoadEngineSpec((fs::path(dir) / "engine.json").string());
  for (const LogEntry& e : Manifest(dir, &d.from_manifest)) {
    ReadOptions read;
    read.engine = &d.engine;
    if (!e.columns.empty()) read.column_map = LoadColumnMap((fs::path(dir) / e.columns).string());
    DynoLog log = ReadDynoLog((fs::path(dir) / e.file).string(), read);
    std::vector<std::string> feeds = e.feeds;
    if (feeds.empty()) {
      for (const LogUse& u : LogUses(log)) {
        if (u.feeds) feeds.push_back(u.slot);
      }
    }
    for (const std::string& slot : feeds) d.by_slot[slot].push_back(d.logs.size());
    d.logs.push_back(std::move(log));
  }
  return d;
}

}  // namespace mvemcal
