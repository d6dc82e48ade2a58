#include "data/dynolog/mat_log.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "data/dynolog/mat5_reader.h"
#include "data/dynolog/mat73_reader.h"
#include "model/common/error.h"
#include "model/common/read_file.h"

namespace mvemcal {

bool IsMatFile(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".mat";
}

DynoLog ReadMatLog(const std::string& path, const ReadOptions& options) {
  OpenInputFile(path, "log file", kMaxLogFileBytes);  // a regular file, a UTF-8 name, the cap
  const dynolog::MatHeader header = dynolog::ReadMatHeader(path);
  if (header.version == 0) {
    throw InputError(path, 0, 0,
                     "not a MATLAB .mat file (level 5 or 7.3) that can be read: expected one "
                     "numeric vector variable per quantity");
  }
  const dynolog::MatColumns collected =
      header.version == 0x0200 ? dynolog::ReadMat73(path) : dynolog::ReadMat5(path, header);
  // A variable that a quantity is mapped to must be usable; others are ignored, as a CSV's
  // extra columns are.
  std::map<std::string, ColumnMapping> map;
  if (options.engine != nullptr) map = options.engine->columns;
  for (const auto& [q, m] : options.column_map) map[q] = m;
  for (const auto& [name, why] : collected.unusable) {
    for (const auto& [q, m] : map) {
      if (m.column == name) {
        throw InputError(path, 0, 0,
                         fmt::format("variable '{}' (mapped to {}) {}: expected a real vector, "
                                     "one value per row",
                                     name, q, why));
      }
    }
  }
  DynoLog log = LogFromColumns(path, collected.columns, options);
  log.metadata = collected.metadata;
  return log;
}

}  // namespace mvemcal
