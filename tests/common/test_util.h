#pragma once
// Shared test helpers: a relative-or-absolute comparison (never EXPECT_EQ on doubles) and a
// way to run the mvemcal binary and capture its exit code and output.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace mvemcal::testing {

// |a - b| <= atol + rtol * |b|.
inline ::testing::AssertionResult Near(double a, double b, double rtol, double atol = 0.0) {
  const double err = std::abs(a - b);
  if (err <= atol + rtol * std::abs(b)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << a << " vs " << b << ": |diff| = " << err << " > " << atol << " + " << rtol << " * |b|";
}

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

// Whether a temporary of the atomic writer (PATH.mvemcal-tmp.XXXXXX) was left beside path.
inline bool TemporaryLeftBeside(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  const std::string prefix = p.filename().string() + ".mvemcal-tmp.";
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().filename().string().rfind(prefix, 0) == 0) return true;
  }
  return false;
}

// The message of the E that f throws; a test failure (and "") if it throws nothing.
template <class E, class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception thrown";
  return "";
}

// The records of a CSV text by RFC 4180's grammar (fields in double quotes may hold commas,
// line breaks and doubled quotes), written from the RFC, not from the project's writers.
inline std::vector<std::vector<std::string>> ParseCsvRfc4180(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    any = true;
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      row.push_back(field);
      field.clear();
      rows.push_back(row);
      row.clear();
      any = false;
    } else {
      field += c;
    }
  }
  if (any) {
    row.push_back(field);
    rows.push_back(row);
  }
  return rows;
}

// Runs `PROGRAM ARGS` through the shell, stdout and stderr captured to temporary files named
// by the program and `tag`.
inline CommandResult RunProgram(const std::string& program, const std::string& args,
                                const std::string& tag) {
  const std::string dir = ::testing::TempDir();
  const std::string name = std::filesystem::path(program).filename().string();
  const std::string out = dir + "/" + name + "_" + tag + ".out";
  const std::string err = dir + "/" + name + "_" + tag + ".err";
  const std::string command = program + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

// Runs `mvemcal ARGS` (the build's binary).
inline CommandResult RunMvemcal(const std::string& args, const std::string& tag) {
  return RunProgram(MVEMCAL_BINARY, args, tag);
}

}  // namespace mvemcal::testing
