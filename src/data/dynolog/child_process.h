#pragma once
// Work that may crash, hang or exhaust memory on hostile input (a library parsing a damaged
// file), run in a forked child process under resource limits: its output comes back through
// a pipe, and whatever becomes of it, the parent is left standing with a one-line reason.

#include <cstdint>
#include <functional>
#include <string>

namespace mvemcal::dynolog {

struct ChildLimits {
  unsigned cpu_seconds = 30;                   // RLIMIT_CPU
  int wall_seconds = 60;                       // killed after this long in all
  uint64_t address_space = uint64_t{8} << 30;  // RLIMIT_AS (not under AddressSanitizer)
  uint64_t max_output = uint64_t{4} << 30;     // killed when it writes more
};

// Runs `work` in a child: stdin, stdout and stderr on /dev/null (the library's diagnostics
// never reach the user), no core file, the default action for crash signals, and `work`'s
// result written to a pipe before the child ends with _exit. Returns true with that result
// in `output`; false with `why`, what the child did instead, as a verb phrase ("crashed
// (signal 11)", "ran out of time", "ended with status 1", "could not be started (fork:
// ...)"). An exception leaving `work` ends the child with status 70.
bool RunInChild(const std::function<std::string()>& work, const ChildLimits& limits,
                std::string* output, std::string* why);

}  // namespace mvemcal::dynolog
