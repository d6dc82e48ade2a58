#pragma once
// What a .mat file's variables give a log, whichever reader decoded them (the level-5
// reader, or libmatio for 7.3 in a child process): the numeric vectors as columns, the
// variables that are no real vector with the reason, and the text variables as metadata
// lines. The rules of what is a column are here, once; and the byte form in which a child
// process hands the result to its parent.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "data/dynolog/dyno_log.h"

namespace mvemcal::dynolog {

struct MatColumns {
  std::vector<NamedColumn> columns;
  std::vector<std::pair<std::string, std::string>> unusable;  // name, why
  std::vector<std::string> metadata;                          // "name: text"
};

// Why a numeric variable of these dimensions is no vector ("is a 2x3 matrix, not a
// vector"), or empty for a vector: as many elements as its longest dimension, or none.
std::string ShapeProblem(const std::vector<size_t>& dims);

// A numeric variable: a column when it is real and a vector, else an unusable one.
// `values` (one per element) is read only for a column; `why` non-empty marks it unusable.
void AddNumeric(const std::string& name, const std::vector<size_t>& dims, std::string why,
                std::vector<double> values, MatColumns* out);

// A character variable: a metadata line when it is a row or column of text. `codes` are
// its characters (bytes or UTF-16 units); printable ASCII is kept, anything else becomes a
// space, and a line keeps at most kMaxTextLength of them.
inline constexpr size_t kMaxTextLength = 4096;
void AddText(const std::string& name, const std::vector<size_t>& dims,
             const std::vector<uint16_t>& codes, MatColumns* out);

// Struct fields deeper than this are not read.
inline constexpr int kMaxStructDepth = 8;

// The values a file's columns may have in all, as doubles: 256 Mi, 2 GiB (a log of 2000
// channels of 100 000 rows each has 200 M). A value stored in one byte takes 8 as a double,
// so this, and not the file's size or a variable's inflated size, bounds the memory decoded
// values take; a file over it is refused naming the variable that brings it there.
inline constexpr uint64_t kMaxDecodedValues = uint64_t{1} << 28;

// The columns as bytes, and back: length-prefixed little-endian records. Parse checks every
// length against the bytes left and returns false for a malformed stream.
std::string Serialize(const MatColumns& columns);
bool Parse(std::string_view bytes, MatColumns* columns);

}  // namespace mvemcal::dynolog
