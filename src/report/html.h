#pragma once
// Small helpers for the self-contained HTML report: tables, inline SVG (text escaped by
// model/common/text_escape.h's MarkupEscape, included here).

#include <string>
#include <vector>

#include "model/common/text_escape.h"

namespace mvemcal {

// A table with a header row; cells are escaped. `numeric` right-aligns columns from 1 on.
std::string HtmlTable(const std::vector<std::string>& header,
                      const std::vector<std::vector<std::string>>& rows, bool numeric = true);
// An SVG file's <svg> element, for inlining (XML prolog and DOCTYPE stripped); a note when
// the file is missing (figures not drawn).
std::string InlineSvg(const std::string& path, const std::string& caption);
// The page around a body: title, a little CSS, no external resources, and a table of contents
// of the body's <h2> sections (each given an id, linked from the contents at the top).
std::string HtmlPage(const std::string& title, const std::string& body);
// A CSV text (one header row; RFC 4180 fields, quoted ones holding commas, quotes or line
// breaks) as an HTML table.
std::string CsvToHtmlTable(const std::string& csv, size_t max_rows = 1000);
// Only the named columns of a CSV text (in that order; names it lacks are skipped), numbers
// to `significant` digits and right-aligned: the key columns of a wide table whose whole is
// in its CSV file.
std::string CsvColumnsToHtmlTable(const std::string& csv, const std::vector<std::string>& columns,
                                  size_t max_rows = 1000, int significant = 4);

}  // namespace mvemcal
