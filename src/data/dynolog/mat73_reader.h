#pragma once
// MATLAB 7.3 .mat files (HDF5), read through libmatio in a child process
// (child_process.h): HDF5 may crash or print pages of diagnostics on a damaged file, and
// neither may reach the program reading the log. The child hands back the columns
// (mat_columns.h); a crash, a timeout or a malformed answer is an InputError naming the file.

#include <cstdint>
#include <string>

#include "data/dynolog/child_process.h"
#include "data/dynolog/mat_columns.h"

namespace mvemcal::dynolog {

// The child's output: the file's values (at most kMaxDecodedValues, as doubles) and room
// for the names, reasons and metadata lines besides.
inline constexpr uint64_t kMaxMat73Output =
    kMaxDecodedValues * sizeof(double) + (uint64_t{256} << 20);
ChildLimits Mat73Limits();  // the defaults, with max_output kMaxMat73Output

// `max_values`: the values the file may decode in all, as in ReadMat5; a file over it is an
// InputError naming the variable that brings it there.
MatColumns ReadMat73(const std::string& path, const ChildLimits& limits = Mat73Limits(),
                     uint64_t max_values = kMaxDecodedValues);

}  // namespace mvemcal::dynolog
