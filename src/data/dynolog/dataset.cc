#include "data/dynolog/dataset.h"

#include <algorithm>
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

}  // namespace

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
