#pragma once
// The escapes of text from the user (an engine, log, file, scenario or form name) written
// into the project's text formats: one for HTML and XML (index.html, the FMU's
// modelDescription.xml), one for Markdown (summary.md, validation.md, compare.md, a
// generated dataset's README), and the one line of a line-oriented format (a DCM's comments
// and texts). All write control characters as \xNN (error.h's Printable); XML 1.0 cannot
// carry most of them at all. CSV fields have theirs in csv_field.h.

#include <algorithm>
#include <string>

#include "model/common/error.h"

namespace mvemcal {

// & < > as the HTML entities every escape below writes for them; false for other characters.
inline bool AppendEntity(char c, std::string* out) {
  switch (c) {
    case '&':
      *out += "&amp;";
      return true;
    case '<':
      *out += "&lt;";
      return true;
    case '>':
      *out += "&gt;";
      return true;
    default:
      return false;
  }
}

// Text for an HTML or XML element or a double-quoted attribute (the only kind written): & <
// > " as entities, control characters other than tab and newline as \xNN.
inline std::string MarkupEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : Printable(text)) {
    if (c == '"') {
      out += "&quot;";
    } else if (!AppendEntity(c, &out)) {
      out += c;
    }
  }
  return out;
}

// Text that must stay on its line (a DCM comment or text, a Markdown table cell or list
// item): every control character as \xNN, tab, carriage return and newline too.
inline std::string OneLine(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      out += fmt::format("\\x{:02x}", u);
    } else {
      out.push_back(c);
    }
  }
  return out;
}

// Text for Markdown prose, a list item or a table cell: < > & as HTML entities (no raw HTML
// reaches a renderer), the characters that open inline markup or end a table cell
// (\ ` * [ ] |) backslash-escaped, control characters and line breaks as \xNN (its
// backslash as it is: "\x" is no Markdown escape, and reads as written).
inline std::string MarkdownEscape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      out += OneLine(std::string(1, c));
      continue;
    }
    if (AppendEntity(c, &out)) continue;
    switch (c) {
      case '\\':
      case '`':
      case '*':
      case '[':
      case ']':
      case '|':
        out += '\\';
        out += c;
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Text as a Markdown code span (HTML and emphasis are inert there): fenced by a run of
// backticks longer than any inside, a pipe escaped (a table cell would end at it), control
// characters and line breaks as \xNN.
inline std::string MarkdownCode(const std::string& text) {
  std::string body;
  size_t run = 0, longest = 0;
  for (const char c : OneLine(text)) {
    run = c == '`' ? run + 1 : 0;
    longest = std::max(longest, run);
    if (c == '|') body += '\\';
    body += c;
  }
  const std::string fence(longest + 1, '`');
  const bool pad = !body.empty() && (body.front() == '`' || body.back() == '`');
  return fence + (pad ? " " : "") + body + (pad ? " " : "") + fence;
}

}  // namespace mvemcal
