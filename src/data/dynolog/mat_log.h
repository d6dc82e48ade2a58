#pragma once
// MATLAB .mat dyno logs (levels 5 and 7.3): each numeric vector variable is a column, and
// each field of a 1x1 struct variable is one too, named by its path ("Data.EngSpd");
// character variables become metadata lines ("name: text", as the CSV's '#' lines). The
// columns then resolve and are checked as a CSV's are (LogFromColumns in dyno_log.h): the
// same column maps, which may name a field path, the same units, checks (plausibility
// ranges included) and errors. A .mat variable has no unit, so every dimensional quantity
// needs a column map entry with its unit.
//
// Level 5 is read by hand (mat5_reader.h), each variable once in file order, every byte
// count checked against the bytes present and against the dimensions before anything is
// allocated. Level 7.3 (HDF5) is read by libmatio in a child process (mat73_reader.h), so
// that a damaged file that crashes HDF5, hangs it or makes it print diagnostics ends in an
// InputError and nothing on stderr.

#include <string>

#include "data/dynolog/dyno_log.h"

namespace mvemcal {

// By the extension, ".mat" in any case.
bool IsMatFile(const std::string& path);

// InputError (exit 2) naming the file, and the variable where one is at fault: a file that
// is not a level-5 or 7.3 MAT file, one cut short or with sizes that disagree (naming the
// variable and its byte offset), a 7.3 file the HDF5 library fails on (a crash, a timeout),
// a complex, sparse or matrix-shaped variable that a quantity is mapped to, columns of
// different lengths, and every check of the CSV reader.
DynoLog ReadMatLog(const std::string& path, const ReadOptions& options);

}  // namespace mvemcal
