#include "app/cli/exclusions.h"

#include <fmt/format.h>

#include <filesystem>
#include <map>

#include "model/common/error.h"

namespace mvemcal {
namespace {

struct Item {
  std::string file;  // empty: the only --data file
  long first = 0, last = 0;
};

long ParseLine(const std::string& text, const std::string& item) {
  size_t used = 0;
  long line = 0;
  try {
    line = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || used == 0 || line < 1) {
    throw InputError(fmt::format(
        "--exclude: '{}': expected LINE, FIRST-LAST, FILE:LINE or FILE:FIRST-LAST", item));
  }
  return line;
}

Item ParseItem(const std::string& text, const std::vector<std::string>& data) {
  Item item;
  std::string lines = text;
  if (const size_t colon = text.rfind(':'); colon != std::string::npos) {
    item.file = text.substr(0, colon);
    lines = text.substr(colon + 1);
  } else if (data.size() != 1) {
    throw InputError(fmt::format("--exclude: '{}': name the file (FILE:LINE), {} logs are given",
                                 text, data.size()));
  }
  const size_t dash = lines.find('-');
  item.first = ParseLine(lines.substr(0, dash), text);
  item.last = dash == std::string::npos ? item.first : ParseLine(lines.substr(dash + 1), text);
  if (item.last < item.first) {
    throw InputError(fmt::format("--exclude: '{}': the range runs backwards", text));
  }
  return item;
}

// Whether "FILE:LINE" `where` lies in the item.
bool Names(const Item& item, const std::string& where) {
  const size_t colon = where.rfind(':');
  if (colon == std::string::npos) return false;
  const std::string file = where.substr(0, colon);
  const long line = std::stol(where.substr(colon + 1));
  const bool file_matches = item.file.empty() || item.file == file ||
                            item.file == std::filesystem::path(file).filename().string();
  return file_matches && line >= item.first && line <= item.last;
}

std::vector<size_t> Kept(const std::vector<bool>& out) {
  std::vector<size_t> kept;
  for (size_t i = 0; i < out.size(); ++i) {
    if (!out[i]) kept.push_back(i);
  }
  return kept;
}

}  // namespace

void AddExcludeOptions(CLI::App* cmd, ExcludeOptions* options) {
  cmd->add_option("--exclude", options->items,
                  "Points to leave out, by the line the warnings name: LINE, FIRST-LAST, "
                  "FILE:LINE or FILE:FIRST-LAST, comma separated")
      ->delimiter(',');
  cmd->add_flag("--exclude-flagged", options->flagged,
                "Refit once without the points the fit flags as outliers (both recorded)");
}

FitResult FitWithExclusions(const std::vector<std::string>& where, const ExcludeOptions& options,
                            const std::vector<std::string>& data,
                            const std::function<FitResult(const std::vector<size_t>&)>& fit) {
  std::vector<bool> out(where.size(), false);
  std::vector<ExcludedPoint> excluded;
  for (const std::string& text : options.items) {
    const Item item = ParseItem(text, data);
    bool any = false;
    for (size_t i = 0; i < where.size(); ++i) {
      if (!Names(item, where[i])) continue;
      any = true;
      if (!out[i]) excluded.push_back({where[i], "--exclude"});
      out[i] = true;
    }
    if (!any) {
      throw InputError(fmt::format(
          "--exclude: '{}' names no point of the fit (points sit at the lines the warnings "
          "and FIT.json's outliers name: a row, or a steady window's first line)",
          text));
    }
  }
  FitResult result = fit(Kept(out));
  if (options.flagged && !result.points.flagged.empty()) {
    std::map<std::string, size_t> index;
    for (size_t i = 0; i < where.size(); ++i) index[where[i]] = i;
    const std::string first_warning = FlaggedPointsWarning(result.points);
    for (size_t row : result.points.flagged) {
      const auto it =
          row < result.points.where.size() ? index.find(result.points.where[row]) : index.end();
      if (it == index.end()) continue;
      out[it->second] = true;
      excluded.push_back({it->first, fmt::format("flagged: studentized residual {:+.2f}",
                                                 result.points.studentized[row])});
    }
    const size_t refit_without = excluded.size();
    result = fit(Kept(out));
    result.warnings.insert(
        result.warnings.begin(),
        fmt::format("refitted without the points the first fit flagged ({} left out in all); "
                    "the first fit: {}",
                    refit_without, first_warning));
  } else if (!excluded.empty()) {
    std::string list;
    for (size_t i = 0; i < excluded.size() && i < 10; ++i) {
      list += (i > 0 ? ", " : "") + excluded[i].where;
    }
    if (excluded.size() > 10) list += fmt::format(" and {} more", excluded.size() - 10);
    result.warnings.insert(result.warnings.begin(), fmt::format("left out by --exclude: {}", list));
  }
  result.excluded = std::move(excluded);
  return result;
}

}  // namespace mvemcal
