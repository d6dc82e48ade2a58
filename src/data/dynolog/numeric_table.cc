// ReadNumericTable: a plain numeric CSV table for user-defined fits.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "data/dynolog/csv_lexer.h"
#include "data/dynolog/dyno_log.h"
#include "model/common/error.h"

namespace mvemcal {

using dynolog::Field;

NumericTable ReadNumericTable(const std::string& path, const std::vector<std::string>& wanted,
                              bool extended) {
  const std::unique_ptr<io::LineReader> reader = dynolog::OpenLines(path, "data file");
  NumericTable table;
  table.path = path;
  char* line = nullptr;
  int header_line = 0;
  bool any_line = false;
  while ((line = reader->next_line()) != nullptr) {
    any_line = true;
    const std::string_view view = dynolog::TrimView(line);
    if (view.empty() || view.front() == '#') continue;
    header_line = static_cast<int>(reader->get_file_line());
    break;
  }
  if (line == nullptr) {
    throw InputError(path, 0, 0,
                     any_line ? "no header row: the file holds only comments"
                              : "empty file: expected a header row of column names");
  }
  std::vector<Field> fields;
  dynolog::SplitFields(line, &fields);
  for (const Field& f : fields) table.headers.emplace_back(f.text);
  std::vector<std::pair<int, Column*>> sources;
  std::vector<std::vector<long double>*> extended_out;
  for (const std::string& name : wanted) {
    int found = -1;
    for (size_t i = 0; i < table.headers.size(); ++i) {
      const std::string& h = table.headers[i];
      if (h == name || h.substr(0, h.find('[')) == name) found = static_cast<int>(i);
    }
    if (found < 0) {
      std::string have;
      for (const std::string& h : table.headers) have += (have.empty() ? "" : ", ") + h;
      throw InputError(path, header_line, 0,
                       fmt::format("no column '{}': the header has {}", name, have));
    }
    sources.push_back({found, &table.columns[name]});
    extended_out.push_back(extended ? &table.extended[name] : nullptr);
  }
  int max_field = 0;
  for (const auto& s : sources) max_field = std::max(max_field, s.first);
  while ((line = reader->next_line()) != nullptr) {
    const int line_no = static_cast<int>(reader->get_file_line());
    const char* line_start = line;
    {
      const char* p = line;
      while (*p == ' ' || *p == '\t') ++p;
      if (*p == '\0' || *p == '#') continue;
    }
    dynolog::SplitFields(line, &fields);
    if (static_cast<int>(fields.size()) <= max_field) {
      throw InputError(
          path, line_no, static_cast<int>(std::strlen(line_start)) + 1,
          fmt::format("row has {} fields, the header has {}", fields.size(), table.headers.size()));
    }
    for (size_t k = 0; k < sources.size(); ++k) {
      const auto& [field, out] = sources[k];
      const Field& f = fields[static_cast<size_t>(field)];
      double value = 0.0;
      if (f.text.empty() || !dynolog::ParseNumber(f.text, &value) || !std::isfinite(value)) {
        throw InputError(path, line_no, static_cast<int>(f.begin - line_start) + 1,
                         fmt::format("'{}' in column '{}' is not a finite number", f.text,
                                     table.headers[static_cast<size_t>(field)]));
      }
      out->push_back(value);
      if (extended_out[k] != nullptr) {
        const std::string text(f.text);
        extended_out[k]->push_back(std::strtold(text.c_str(), nullptr));
      }
    }
    table.lines.push_back(line_no);
  }
  if (table.rows() == 0) throw InputError(path, header_line, 0, "a header but no data rows");
  return table;
}

}  // namespace mvemcal
