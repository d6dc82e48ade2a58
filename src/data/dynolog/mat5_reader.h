#pragma once
// MATLAB level-5 .mat files, read by hand in one pass, each variable once in file order:
// every data element's byte count is checked against the bytes that are there (the file's,
// or for a compressed variable the inflated stream's, which is inflated as it is read and
// capped at kMaxInflatedVariable), and a numeric part's against its dimensions, before
// anything is allocated for it. A file cut short, or a variable whose sizes disagree, is an
// InputError naming the variable and its byte offset in the file. Classes that give no
// column (cells, objects, sparse arrays, function handles, opaque classes) are skipped by
// their byte count, unread.

#include <cstdint>
#include <string>

#include "data/dynolog/mat_columns.h"

namespace mvemcal::dynolog {

// What the 128-byte header of a MAT file says: its level (0x0100 for 5, 0x0200 for 7.3;
// 0 for a file that is neither) and its byte order ('MI' read as 'IM': little-endian).
struct MatHeader {
  int version = 0;
  bool big_endian = false;
};
MatHeader ReadMatHeader(const std::string& path);

inline constexpr uint64_t kMaxInflatedVariable = uint64_t{1} << 30;

MatColumns ReadMat5(const std::string& path, const MatHeader& header);

}  // namespace mvemcal::dynolog
