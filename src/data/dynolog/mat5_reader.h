#pragma once
// MATLAB level-5 .mat files, read by hand in one pass, each variable once in file order.
// Every data element's byte count is checked before it is read: in the file, against the
// bytes the file has; in a compressed variable, only against its matrix's claimed inflated
// size (at most kMaxInflatedVariable), since whether the bytes are there is known only as
// they are inflated. Nothing is allocated by a claim: data is read in pieces of at most
// 1 MiB and held as it arrives, so memory follows the bytes actually read (a stream that
// ends early costs what it inflated). A numeric part's byte count is checked against its
// dimensions, and its values against what the file may decode in all (kMaxDecodedValues),
// before any of it is read; dimensions (at most 32), a name and a struct's field names (at
// most 64 KiB each) are refused over their caps. A file cut short, or a variable whose
// sizes disagree, is an InputError naming the variable and its byte offset in the file.
// Classes that give no column (cells, objects, sparse arrays, function handles, opaque
// classes) are skipped by their byte count, unread.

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

// `max_values`: the values decoded in the file in all (kMaxDecodedValues but in tests).
MatColumns ReadMat5(const std::string& path, const MatHeader& header,
                    uint64_t max_values = kMaxDecodedValues);

}  // namespace mvemcal::dynolog
