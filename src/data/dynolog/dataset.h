#pragma once
// A dataset directory: engine.json, its dyno logs and which slot each log feeds, from
// DIR/manifest.json when present ({"engine", "logs": [{"file", "feeds": [...], "columns",
// "relax": ["duplicate-time", ...]}]},
// strictly: unknown keys, wrong types and unknown slots are errors at their line) or else
// from the columns each log has (LogUses). The one place that reads a campaign for `fit
// all`, `validate` and `run`.

#include <map>
#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "model/engine/engine_spec.h"

namespace mvemcal {

struct Dataset {
  std::string directory;
  std::string name;  // the directory's name
  EngineSpec engine;
  std::vector<DynoLog> logs;                           // in manifest (or file name) order
  std::map<std::string, std::vector<size_t>> by_slot;  // slot -> indices into logs
  bool from_manifest = false;
  // Every file read: the manifest (if any), engine.json, column maps and logs. No output may
  // be one of them (CheckOutputFile, CheckOutputDirectory).
  std::vector<std::string> files;

  // The logs that feed a slot (empty when none).
  std::vector<DynoLog> LogsFor(const std::string& slot) const;
  // The same, each set of measurements once: a log that repeats an earlier one (as many
  // rows, and every quantity both read from their files equal within 1e-6 relative: a log
  // listed twice, or the same points under other names and units) is left out, and `notes`
  // (if given) says which it repeats. Independent measurements never agree to 1e-6 in every
  // column; counting a twin would count each point twice (standard errors too small by
  // sqrt(2), a held-out point's twin in every training fold).
  std::vector<DynoLog> DistinctLogsFor(const std::string& slot,
                                       std::vector<std::string>* notes = nullptr) const;
};

// Every log is read with `relax` and its manifest entry's "relax" (the row checks relaxed
// for that file; what they let through is in each log's DynoLog::relaxed).
//
// A dataset is its directory: every file it names (the manifest's "file", "columns" and
// "engine", and without a manifest the CSVs listed) must resolve inside `directory`, after
// '..' and symbolic links, or inside `root` when one is given (the CLI's --data-root, for
// campaigns that share files). InputError otherwise, at the manifest's line and column:
// nothing outside is read.
Dataset LoadDataset(const std::string& directory, const Relaxations& relax = {},
                    const std::string& root = "");

}  // namespace mvemcal
