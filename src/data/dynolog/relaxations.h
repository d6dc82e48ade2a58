#pragma once
// The relaxable checks of a log's rows (Relaxations, data/dynolog/dyno_log.h) by name, and a
// finding of one: thrown, or counted in the log where relaxed.

#include <filesystem>

#include "data/dynolog/dyno_log.h"
#include "model/common/error.h"

namespace mvemcal::dynolog {

// The relaxable checks (Relaxations), by name, with what a relaxed finding does.
struct RelaxationInfo {
  const char* name;
  bool Relaxations::*flag;
  const char* action;
};
inline constexpr RelaxationInfo kDropInvalid{"drop-invalid", &Relaxations::drop_invalid, "dropped"};
inline constexpr RelaxationInfo kExtraFields{"extra-fields", &Relaxations::extra_fields,
                                             "extra fields ignored"};
inline constexpr RelaxationInfo kDuplicateTime{"duplicate-time", &Relaxations::duplicate_time,
                                               "dropped"};
inline constexpr RelaxationInfo kRange{"range", &Relaxations::range, "kept"};
inline constexpr const RelaxationInfo* kRelaxations[] = {&kDropInvalid, &kExtraFields,
                                                         &kDuplicateTime, &kRange};

// A finding of check `which`: thrown as `strict()` unless `relax` relaxes it, else counted in
// the log (`strict()` is made for the first one only, so relaxing a million rows costs no
// million messages).
template <typename MakeError>
void Relaxed(const RelaxationInfo& which, const Relaxations& relax, DynoLog* log,
             MakeError&& strict) {
  if (!(relax.*which.flag)) throw strict();
  for (RelaxedFinding& f : log->relaxed) {
    if (f.check == which.name) {
      ++f.rows;
      return;
    }
  }
  const InputError e = strict();  // its place under the file's name, as the warning's prefix
  log->relaxed.push_back({which.name, which.action, 1,
                          InputError::Format(std::filesystem::path(e.file()).filename().string(),
                                             e.line(), e.column(), e.message())});
}

}  // namespace mvemcal::dynolog
