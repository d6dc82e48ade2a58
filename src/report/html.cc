#include "report/html.h"

#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace mvemcal {

std::string HtmlTable(const std::vector<std::string>& header,
                      const std::vector<std::vector<std::string>>& rows, bool numeric) {
  std::string out = "<table><thead><tr>";
  for (const std::string& h : header) out += "<th>" + MarkupEscape(h) + "</th>";
  out += "</tr></thead><tbody>\n";
  for (const auto& row : rows) {
    out += "<tr>";
    for (size_t i = 0; i < row.size(); ++i) {
      out += (numeric && i > 0 ? "<td class=\"n\">" : "<td>") + MarkupEscape(row[i]) + "</td>";
    }
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

std::string InlineSvg(const std::string& path, const std::string& caption) {
  std::ifstream in(path);
  // (Not the path: a report is written in a staging directory and moved into place.)
  if (!in) return "<p class=\"note\">(figure not drawn: " + MarkupEscape(caption) + ")</p>\n";
  std::stringstream text;
  text << in.rdbuf();
  std::string svg = text.str();
  const size_t start = svg.find("<svg");
  if (start != std::string::npos) svg = svg.substr(start);
  return "<figure>" + svg + "<figcaption>" + MarkupEscape(caption) + "</figcaption></figure>\n";
}

std::string HtmlPage(const std::string& title, const std::string& body) {
  // The contents: every <h2>, given an id.
  std::string sections, contents;
  size_t from = 0, n = 0;
  for (size_t at; (at = body.find("<h2>", from)) != std::string::npos;) {
    const size_t end = body.find("</h2>", at);
    if (end == std::string::npos) break;
    const std::string id = fmt::format("s{}", ++n);
    sections += body.substr(from, at - from) + "<h2 id=\"" + id + "\">";
    contents +=
        fmt::format("<li><a href=\"#{}\">{}</a></li>", id, body.substr(at + 4, end - at - 4));
    from = at + 4;
  }
  sections += body.substr(from);
  if (!contents.empty()) {
    // After the title, where there is one.
    const size_t title_end = sections.find("</h1>");
    const size_t at = title_end == std::string::npos ? 0 : title_end + 5;
    sections.insert(at, "\n<nav class=\"toc\"><b>Contents</b><ol>" + contents + "</ol></nav>\n");
  }
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>{}</title>\n"
      "<style>\nbody{{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;"
      "color:#222}}\nh1,h2,h3{{color:#124}}\ntable{{border-collapse:collapse;margin:0.5em 0 1.5em;"
      "font-size:0.85em}}\nth,td{{border:1px solid #ccc;padding:0.2em 0.5em}}\nth{{background:"
      "#eef}}\ntd.n{{text-align:right;font-variant-numeric:tabular-nums}}\nfigure{{margin:1em 0}}"
      "\nfigure svg{{max-width:100%;height:auto}}\nfigcaption{{font-size:0.85em;color:#555}}\n"
      ".toc ol{{columns:2;margin:0.3em "
      "0}}\n.note{{color:#777}}\n.warn{{color:#a40}}\n.verdict{{border:1px solid #ccc;padding:0 "
      "1em;margin:1em 0}}\n</style></head><body>\n{}\n</body></html>\n",
      MarkupEscape(title), sections);
}

namespace {

// The next record of an RFC 4180 text from *pos (a quoted field may hold commas, doubled
// quotes and line breaks, as a scenario's name can), and *pos past it. False at the end.
bool NextCsvRecord(const std::string& text, size_t* pos, std::vector<std::string>* fields) {
  fields->clear();
  if (*pos >= text.size()) return false;
  std::string cur;
  bool quoted = false;
  size_t i = *pos;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') continue;  // CRLF is LF
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields->push_back(std::move(cur));
      cur.clear();
    } else if (c == '\n') {
      break;
    } else {
      cur += c;
    }
  }
  fields->push_back(std::move(cur));
  *pos = i + 1;
  return true;
}

}  // namespace

std::string CsvToHtmlTable(const std::string& csv, size_t max_rows) {
  size_t pos = 0;
  std::vector<std::string> header, fields;
  std::vector<std::vector<std::string>> rows;
  NextCsvRecord(csv, &pos, &header);
  while (rows.size() < max_rows && NextCsvRecord(csv, &pos, &fields)) rows.push_back(fields);
  return HtmlTable(header, rows, false);
}

std::string CsvColumnsToHtmlTable(const std::string& csv, const std::vector<std::string>& columns,
                                  size_t max_rows, int significant) {
  size_t pos = 0;
  std::vector<std::string> header, fields;
  if (!NextCsvRecord(csv, &pos, &header)) return "";
  std::vector<size_t> index;
  std::vector<std::string> shown;
  for (const std::string& c : columns) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == c) {
        index.push_back(i);
        shown.push_back(c);
      }
    }
  }
  std::string out = "<table><thead><tr>";
  for (const std::string& h : shown) out += "<th>" + MarkupEscape(h) + "</th>";
  out += "</tr></thead><tbody>\n";
  for (size_t r = 0; r < max_rows && NextCsvRecord(csv, &pos, &fields); ++r) {
    out += "<tr>";
    for (size_t i : index) {
      const std::string cell = i < fields.size() ? fields[i] : "";
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      const bool number = !cell.empty() && end != nullptr && *end == '\0';
      // Counts as they are (10000 samples, not 1e+04).
      const bool integer = number && cell.find_first_not_of("-0123456789") == std::string::npos;
      out += number ? "<td class=\"n\">" +
                          (integer ? cell : fmt::format("{:.{}g}", v, significant)) + "</td>"
                    : "<td>" + MarkupEscape(cell) + "</td>";
    }
    out += "</tr>\n";
  }
  return out + "</tbody></table>\n";
}

}  // namespace mvemcal
