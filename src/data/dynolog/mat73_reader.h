#pragma once
// MATLAB 7.3 .mat files (HDF5), read through libmatio in a child process
// (child_process.h): HDF5 may crash or print pages of diagnostics on a damaged file, and
// neither may reach the program reading the log. The child hands back the columns
// (mat_columns.h); a crash, a timeout or a malformed answer is an InputError naming the file.

#include <string>

#include "data/dynolog/child_process.h"
#include "data/dynolog/mat_columns.h"

namespace mvemcal::dynolog {

MatColumns ReadMat73(const std::string& path, const ChildLimits& limits = {});

}  // namespace mvemcal::dynolog
