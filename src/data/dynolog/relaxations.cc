// The relaxations by name, and the warnings of what they let pass.
#include "data/dynolog/relaxations.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "data/dynolog/csv_lexer.h"
#include "data/dynolog/dyno_log.h"

namespace mvemcal {

using dynolog::kRelaxations;
using dynolog::RelaxationInfo;

void ParseRelaxations(const std::string& names, Relaxations* relax) {
  size_t begin = 0;
  while (begin <= names.size()) {
    size_t end = names.find(',', begin);
    if (end == std::string::npos) end = names.size();
    const std::string name(dynolog::TrimView(std::string_view(names).substr(begin, end - begin)));
    bool known = name == "all";
    for (const RelaxationInfo* r : kRelaxations) {
      if (name == r->name || name == "all") {
        relax->*(r->flag) = true;
        known = true;
      }
    }
    if (!known) {
      throw InputError(fmt::format("'{}' is not a relaxable check: expected {} or all",
                                   Printable(name), fmt::join(RelaxationNames(), ", ")));
    }
    begin = end + 1;
  }
}

std::vector<std::string> RelaxationNames() {
  std::vector<std::string> names;
  for (const RelaxationInfo* r : kRelaxations) names.push_back(r->name);
  return names;
}

std::vector<std::string> RelaxedWarnings(const DynoLog& log) {
  std::vector<std::string> out;
  for (const RelaxedFinding& f : log.relaxed) {
    out.push_back(fmt::format("{}: {} {} relaxed by {} ({}); the first: {}",
                              std::filesystem::path(log.path).filename().string(), f.rows,
                              f.rows == 1 ? "row" : "rows", f.check, f.action, f.first));
  }
  return out;
}

void AddRelaxedWarnings(const std::vector<DynoLog>& logs, std::vector<std::string>* warnings) {
  for (const DynoLog& log : logs) {
    for (std::string& w : RelaxedWarnings(log)) warnings->push_back(std::move(w));
  }
}

}  // namespace mvemcal
