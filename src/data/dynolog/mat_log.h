#pragma once
// MATLAB .mat dyno logs (levels 5 and 7.3, through libmatio): each numeric vector variable
// is a column, and each field of a 1x1 struct variable is one too, named by its path
// ("Data.EngSpd"); character variables become metadata lines ("name: text", as the CSV's
// '#' lines). The columns then resolve and are checked as a CSV's are (LogFromColumns in
// dyno_log.h): the same column maps, which may name a field path, the same units, checks
// and errors. A .mat variable has no unit, so every dimensional quantity needs a column map
// entry with its unit.

#include <string>

#include "data/dynolog/dyno_log.h"

namespace mvemcal {

// By the extension, ".mat" in any case.
bool IsMatFile(const std::string& path);

// InputError (exit 2) naming the file, and the variable where one is at fault: a file that
// is not a MAT file, a complex, sparse or matrix-shaped variable that a quantity is mapped
// to, columns of different lengths, and every check of the CSV reader.
DynoLog ReadMatLog(const std::string& path, const ReadOptions& options);

}  // namespace mvemcal
