#include "data/dynolog/dataset.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "model/common/error.h"
#include "model/common/json_location.h"
#include "model/common/read_file.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

struct LogEntry {
  std::string file;
  std::string columns;
  std::vector<std::string> feeds;
  Relaxations relax;
};

struct Manifest {
  std::string engine = "engine.json";
  std::vector<LogEntry> logs;
  bool from_file = false;
};

// The names a manifest may list under "feeds": every fit slot, the spark map, and the
// measured runs that validation replays.
std::vector<std::string> FeedNames() {
  std::vector<std::string> names;
  for (const SlotDescriptor& d : SlotTable()) {
    if (d.manifest) names.push_back(d.name);
  }
  names.push_back("spark");
  names.push_back("validation");
  return names;
}

// Whether `path` (resolved) lies below directory `base`.
bool Below(const fs::path& path, const fs::path& base) {
  std::error_code ec;
  const fs::path inside =
      fs::weakly_canonical(path, ec).lexically_relative(fs::weakly_canonical(base, ec));
  return !ec && !inside.empty() && *inside.begin() != ".." && inside != ".";
}

// Why `file` (relative to the dataset directory `dir`) may not be read: it leads out of the
// dataset directory and of `root` (a root the user named, or none), by '..', an absolute
// path or a symbolic link; empty when it stays inside.
std::string OutsideRoot(const fs::path& dir, const std::string& root, const std::string& file) {
  const fs::path path = fs::absolute(dir / file);
  if (Below(path, fs::absolute(dir)) || (!root.empty() && Below(path, fs::absolute(root)))) {
    return "";
  }
  return root.empty()
             ? fmt::format("'{}' leads out of the dataset directory '{}': a dataset is its "
                           "directory (give a path inside it, or name a root that holds the "
                           "files with --data-root)",
                           Printable(file), Printable(dir.string()))
             : fmt::format("'{}' leads out of the dataset directory '{}' and of the data root "
                           "'{}'",
                           Printable(file), Printable(dir.string()), Printable(root));
}

// The manifest's text, and its errors at the line and column of a JSON pointer.
struct ManifestText {
  std::string source;
  std::string text;
  fs::path dir;      // the dataset directory
  std::string root;  // where its paths may lead (empty: the directory)

  [[noreturn]] void Fail(const std::string& pointer, const std::string& what) const {
    const auto [line, column] = JsonLocation(text, pointer);
    throw InputError(source, line, column, what);
  }
  // Every key of `object` (at `pointer`) one of `keys`.
  void Known(const nlohmann::json& object, const std::string& pointer,
             const std::vector<std::string>& keys, const char* what) const {
    for (auto it = object.begin(); it != object.end(); ++it) {
      if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) {
        Fail(JsonPointerChild(pointer, it.key()),
             fmt::format("unknown key '{}' in {}: expected one of {}", it.key(), what,
                         fmt::join(keys, ", ")));
      }
    }
  }
  // object[key], a non-empty string.
  std::string String(const nlohmann::json& object, const std::string& pointer, const char* key,
                     const char* example) const {
    const nlohmann::json& v = object.at(key);
    if (!v.is_string() || v.get<std::string>().empty()) {
      Fail(JsonPointerChild(pointer, key),
           fmt::format("\"{}\" must be a non-empty string, e.g. \"{}\"; got {}", key, example,
                       v.dump()));
    }
    return v.get<std::string>();
  }
  // object[key], a non-empty string naming a file inside the root.
  std::string Path(const nlohmann::json& object, const std::string& pointer, const char* key,
                   const char* example) const {
    const std::string file = String(object, pointer, key, example);
    const std::string outside = OutsideRoot(dir, root, file);
    if (!outside.empty()) Fail(JsonPointerChild(pointer, key), fmt::format("\"{}\": {}", key, outside));
    return file;
  }
};

// Without a manifest: every CSV of the directory, in name order (none a link out of it).
Manifest CsvFilesOf(const std::string& dir, const std::string& root) {
  Manifest m;
  for (const auto& f : fs::directory_iterator(dir)) {
    if (f.path().extension() == ".csv") {
      const std::string outside = OutsideRoot(dir, root, f.path().filename().string());
      if (!outside.empty()) throw InputError(f.path().string(), 0, 0, outside);
      m.logs.push_back({f.path().filename().string(), "", {}, {}});
    }
  }
  std::sort(m.logs.begin(), m.logs.end(),
            [](const LogEntry& a, const LogEntry& b) { return a.file < b.file; });
  return m;
}

// A log entry's "relax": an array of check names (ParseRelaxations).
void ReadRelax(const ManifestText& t, const nlohmann::json& relax, const std::string& relax_at,
               Relaxations* out) {
  if (!relax.is_array()) {
    t.Fail(relax_at, fmt::format("\"relax\" must be an array of check names, e.g. "
                                 "[\"duplicate-time\"]; got {}",
                                 relax.dump().substr(0, 80)));
  }
  for (size_t r = 0; r < relax.size(); ++r) {
    try {
      if (!relax[r].is_string()) throw InputError("expected a check name");
      ParseRelaxations(relax[r].get<std::string>(), out);
    } catch (const InputError& error) {
      t.Fail(JsonPointerChild(relax_at, r),
             fmt::format("\"relax\" entry {}: {}", relax[r].dump().substr(0, 80),
                         error.message()));
    }
  }
}

// A log entry's "feeds": an array of slot names (FeedNames).
void ReadFeeds(const ManifestText& t, const nlohmann::json& feeds, const std::string& at,
               const std::vector<std::string>& feed_names, std::vector<std::string>* out) {
  if (!feeds.is_array()) {
    t.Fail(JsonPointerChild(at, "feeds"),
           fmt::format("\"feeds\" must be an array of slot names, e.g. [\"throttle\"]; got {}",
                       feeds.dump().substr(0, 80)));
  }
  for (size_t f = 0; f < feeds.size(); ++f) {
    const std::string name = feeds[f].is_string() ? feeds[f].get<std::string>() : "";
    if (std::find(feed_names.begin(), feed_names.end(), name) == feed_names.end()) {
      t.Fail(JsonPointerChild(JsonPointerChild(at, "feeds"), f),
             fmt::format("unknown slot {} under \"feeds\": expected one of {}",
                         feeds[f].dump().substr(0, 80), fmt::join(feed_names, ", ")));
    }
    out->push_back(name);
  }
}

// Log entry k of the manifest.
LogEntry ReadLogEntry(const ManifestText& t, const nlohmann::json& entry, size_t k,
                      const std::vector<std::string>& feed_names) {
  const std::string at = JsonPointerChild("/logs", k);
  if (!entry.is_object() || !entry.contains("file")) {
    t.Fail(at, fmt::format("log entry {} must be an object with a \"file\", e.g. {{\"file\": "
                           "\"sweep.csv\", \"feeds\": [\"throttle\"]}}; got {}",
                           k + 1, entry.dump().substr(0, 80)));
  }
  t.Known(entry, at, {"file", "columns", "feeds", "relax", "kind", "description"}, "a log entry");
  LogEntry e;
  e.file = t.Path(entry, at, "file", "sweep.csv");
  if (entry.contains("columns")) e.columns = t.Path(entry, at, "columns", "sweep.columns.json");
  if (entry.contains("kind")) t.String(entry, at, "kind", "steady points");
  if (entry.contains("description")) t.String(entry, at, "description", "a throttle sweep");
  if (entry.contains("relax")) {
    ReadRelax(t, entry["relax"], JsonPointerChild(at, "relax"), &e.relax);
  }
  if (entry.contains("feeds")) ReadFeeds(t, entry["feeds"], at, feed_names, &e.feeds);
  return e;
}

// DIR/manifest.json, strictly: every key known and of its type, each error at its line and
// column; or, without one, every CSV of the directory in name order.
Manifest ReadManifest(const std::string& dir, const std::string& data_root) {
  const fs::path path = fs::path(dir) / "manifest.json";
  if (!fs::exists(path)) return CsvFilesOf(dir, data_root);
  Manifest m;
  m.from_file = true;
  ManifestText t;
  t.source = path.string();
  t.dir = dir;
  t.root = data_root;
  t.text = ReadInputFile(t.source, "dataset manifest", kMaxJsonFileBytes);
  const nlohmann::json root = ParseJsonText(t.text, t.source);
  if (!root.is_object() || !root.contains("logs") || !root["logs"].is_array()) {
    t.Fail(root.is_object() && root.contains("logs") ? "/logs" : "",
           "expected an object with a \"logs\" array: {\"engine\": \"engine.json\", \"logs\": "
           "[{\"file\": \"sweep.csv\", \"feeds\": [\"throttle\"]}]}");
  }
  t.Known(root, "", {"engine", "logs", "description"}, "the manifest");
  if (root.contains("engine")) m.engine = t.Path(root, "", "engine", "engine.json");
  if (root.contains("description")) t.String(root, "", "description", "a dyno campaign");
  const std::vector<std::string> feed_names = FeedNames();
  const nlohmann::json& logs = root["logs"];
  for (size_t k = 0; k < logs.size(); ++k) {
    m.logs.push_back(ReadLogEntry(t, logs[k], k, feed_names));
  }
  return m;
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

Dataset LoadDataset(const std::string& dir, const Relaxations& relax, const std::string& root) {
  if (!fs::is_directory(dir)) throw InputError(dir, 0, 0, "not a dataset directory");
  Dataset d;
  d.directory = dir;
  d.name = fs::path(dir).lexically_normal().filename().string();
  if (d.name.empty() || d.name == ".")
    d.name = fs::path(dir).lexically_normal().parent_path().filename().string();
  const Manifest manifest = ReadManifest(dir, root);
  d.from_manifest = manifest.from_file;
  if (d.from_manifest) d.files.push_back((fs::path(dir) / "manifest.json").string());
  const std::string outside = OutsideRoot(dir, root, manifest.engine);  // the default's too
  if (!outside.empty()) throw InputError((fs::path(dir) / manifest.engine).string(), 0, 0, outside);
  d.files.push_back((fs::path(dir) / manifest.engine).string());
  d.engine = LoadEngineSpec(d.files.back());
  for (const LogEntry& e : manifest.logs) {
    ReadOptions read;
    read.engine = &d.engine;
    read.relax = relax | e.relax;
    if (!e.columns.empty()) {
      d.files.push_back((fs::path(dir) / e.columns).string());
      read.column_map = LoadColumnMap(d.files.back());
    }
    d.files.push_back((fs::path(dir) / e.file).string());
    DynoLog log = ReadDynoLog(d.files.back(), read);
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
