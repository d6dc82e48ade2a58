#pragma once
// Work that may crash, hang or exhaust memory on hostile input (a library parsing a damaged
// file), run in a forked child process under resource limits: its output comes back through
// a pipe, and whatever becomes of it, the parent is left standing with a one-line reason.

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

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
// ...)"). An exception leaving `work` ends the child with status 70. A child killed by
// RLIMIT_CPU (SIGXCPU, or SIGKILL where it ignored that) "ran out of time". `on_read`, where
// given, sees each piece of output as it arrives; whatever leaves RunInChild (an exception
// from `on_read` or from growing `output`), the child is killed and reaped and the pipe
// closed.
bool RunInChild(const std::function<std::string()>& work, const ChildLimits& limits,
                std::string* output, std::string* why,
                const std::function<void(std::string_view)>& on_read = {});

}  // namespace mvemcal::dynolog
