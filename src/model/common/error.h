#pragma once
// The third error tier of DESIGN.md section 6: bad user input is an exception carrying the
// place it was found (file, line, column where there is one) and what was expected. The
// command line turns it into one line on stderr and exit code 2.

#include <fmt/format.h>

#include <stdexcept>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

namespace mvemcal {

class InputError : public std::runtime_error {
 public:
  explicit InputError(std::string message)
      : std::runtime_error(message), message_(std::move(message)) {}
  InputError(std::string file, int line, int column, std::string message)
      : std::runtime_error(Format(file, line, column, message)),
        file_(std::move(file)),
        line_(line),
        column_(column),
        message_(std::move(message)) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  // The message without the location prefix.
  const std::string& message() const { return message_; }

  // "file:line:column: message", leaving out the parts that are unknown (0 or empty).
  static std::string Format(const std::string& file, int line, int column,
                            const std::string& message) {
    std::string where = file;
    if (line > 0) where += fmt::format(":{}", line);
    if (line > 0 && column > 0) where += fmt::format(":{}", column);
    return where.empty() ? message : where + ": " + message;
  }

 private:
  std::string file_;
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

// The second tier: a result that was computed and written whole but must not be trusted
// (a fit that did not converge; a parameter set with a slot the selection rule could not
// validate). The command line prints it and exits with code 3, after the outputs.
class UntrustedResult : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The length of the UTF-8 sequence that starts at text[i] (1 to 4), or 0 where the bytes
// there are not one (a stray continuation byte, an overlong form, a surrogate, a truncated
// sequence, a code point above U+10FFFF).
inline size_t Utf8SequenceLength(std::string_view text, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  size_t length = 0;
  unsigned char low = 0x80, high = 0xBF;  // the range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    length = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    length = 3;
    if (c == 0xE0) low = 0xA0;   // overlong below U+0800
    if (c == 0xED) high = 0x9F;  // the surrogates U+D800..U+DFFF
  } else if (c >= 0xF0 && c <= 0xF4) {
    length = 4;
    if (c == 0xF0) low = 0x90;   // overlong below U+10000
    if (c == 0xF4) high = 0x8F;  // above U+10FFFF
  } else {
    return 0;
  }
  if (i + length > text.size() || byte(i + 1) < low || byte(i + 1) > high) return 0;
  for (size_t k = 2; k < length; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return length;
}

// Whether text is valid UTF-8 (what nlohmann::json can dump, and a terminal can show).
inline bool IsUtf8(std::string_view text) {
  for (size_t i = 0; i < text.size();) {
    const size_t length = Utf8SequenceLength(text, i);
    if (length == 0) return false;
    i += length;
  }
  return true;
}

// A message as it may reach a terminal: control characters from the input (an escape
// sequence in a cell, a carriage return in a header) and bytes that are not UTF-8 (a file
// name in Latin-1) are shown as \xNN, so they can neither restyle the terminal nor overwrite
// the line they are on, and the line stays valid UTF-8. Tabs and newlines are kept.
inline std::string Printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const auto u = static_cast<unsigned char>(text[i]);
    const size_t length = Utf8SequenceLength(text, i);
    if (length == 0 || (u < 0x20 && u != '\n' && u != '\t') || u == 0x7f) {
      out += fmt::format("\\x{:02x}", u);
      ++i;
    } else {
      out.append(text.substr(i, length));
      i += length;
    }
  }
  return out;
}

}  // namespace mvemcal
