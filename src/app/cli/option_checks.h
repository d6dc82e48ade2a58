#pragma once
// Checks of the command line's values as it is parsed, so that a value no engine test could
// mean is exit 2 before any work: numbers finite and within a stated interval, and every
// argument valid UTF-8 (file names are recorded in results as JSON text).

#include <CLI/CLI.hpp>
#include <limits>

namespace mvemcal {

// Which ends of an interval are open: kLow is (low, high], kBoth (low, high).
enum class OpenEnds { kNone, kLow, kHigh, kBoth };

// A number that is finite and in the interval from low to high, e.g. FiniteIn(0, 1,
// OpenEnds::kLow) for a pressure ratio in (0, 1]; for integer options too (the count is
// then converted by CLI11).
CLI::Validator FiniteIn(double low, double high, OpenEnds open = OpenEnds::kNone);

// The largest finite double, for "positive and finite": FiniteIn(0, kNoUpperLimit, kLow).
inline constexpr double kNoUpperLimit = std::numeric_limits<double>::max();

// Counts the commands take, with maxima that bound their cost (docs/limits.md).
inline constexpr int kMaxFolds = 1000;               // --cv
inline constexpr int kMaxSolverIterations = 100000;  // --max-iterations

// Adds a UTF-8 check to every option and positional argument of app and its subcommands
// (call it once every command is registered): a name that is not UTF-8 is refused with its
// bytes shown as \xNN.
void RequireUtf8Arguments(CLI::App* app);

}  // namespace mvemcal
