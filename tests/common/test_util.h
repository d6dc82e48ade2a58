#pragma once
// Shared test helpers: a relative-or-absolute comparison (never EXPECT_EQ on doubles) and a
// way to run the mvemcal binary and capture its exit code and output.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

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

// Runs `mvemcal ARGS` through the shell, stdout and stderr captured to temporary files.
inline CommandResult RunMvemcal(const std::string& args, const std::string& tag) {
  const std::string dir = ::testing::TempDir();
  const std::string out = dir + "/mvemcal_" + tag + ".out";
  const std::string err = dir + "/mvemcal_" + tag + ".err";
  const std::string command = std::string(MVEMCAL_BINARY) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

}  // namespace mvemcal::testing
