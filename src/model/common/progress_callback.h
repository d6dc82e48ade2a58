#pragma once
// Progress reported by library code: a fraction in [0, 1] and the current step's name. The
// caller decides what to do with it (the command line draws a bar, app/cli/progress.h;
// tests and library callers pass nothing). Called from one thread at a time.

#include <functional>
#include <string>

namespace mvemcal {

using ProgressCallback = std::function<void(double fraction, const std::string& what)>;

}  // namespace mvemcal
