#pragma once
// The third error tier of DESIGN.md section 6: bad user input is an exception carrying the
// place it was found (file, line, column where there is one) and what was expected. The
// command line turns it into one line on stderr and exit code 2.

#include <fmt/format.h>

#include <stdexcept>
#include <string>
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

// A message as it may reach a terminal: control characters from the input (an escape
// sequence in a cell, a carriage return in a header) are shown as \xNN, so they can neither
// restyle the terminal nor overwrite the line they are on. Tabs and newlines are kept.
inline std::string Printable(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\n' && c != '\t') || u == 0x7f) {
      out += fmt::format("\\x{:02x}", u);
    } else {
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace mvemcal
