#pragma once
// The first error tier of DESIGN.md section 6 (Drake's DRAKE_DEMAND): a broken invariant of
// the code itself, never of its input, aborts with the condition and where it failed, in
// every build. An assert would vanish under NDEBUG, which the release and sanitizer builds
// define. Bad input is an InputError (error.h), an untrusted result an UntrustedResult.

#include <cstdio>
#include <cstdlib>

namespace mvemcal::internal {

[[noreturn]] inline void DemandFailed(const char* condition, const char* file, int line,
                                      const char* function) {
  std::fprintf(stderr, "mvemcal: internal error at %s:%d in %s(): '%s' failed\n", file, line,
               function, condition);
  std::abort();
}

}  // namespace mvemcal::internal

#define MVEMCAL_DEMAND(condition)                                                     \
  do {                                                                                \
    if (!(condition)) {                                                               \
      ::mvemcal::internal::DemandFailed(#condition, __FILE__, __LINE__, __func__);    \
    }                                                                                 \
  } while (false)
