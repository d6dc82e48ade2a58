#include "data/dynolog/mat73_reader.h"

#include <fmt/format.h>
#include <matio.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string_view>

#include "model/common/error.h"

namespace mvemcal::dynolog {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};

template <typename T>
std::vector<double> Values(const matvar_t* v, size_t n) {
  const T* data = static_cast<const T*>(v->data);
  return std::vector<double>(data, data + n);
}

// A numeric variable's values as doubles; `why` set for what has none.
std::vector<double> ValuesOf(const matvar_t* v, size_t n, std::string* why) {
  if (v->data == nullptr && n > 0) {
    *why = "has no data";
    return {};
  }
  switch (v->data_type) {
    case MAT_T_DOUBLE:
      return Values<double>(v, n);
    case MAT_T_SINGLE:
      return Values<float>(v, n);
    case MAT_T_INT8:
      return Values<int8_t>(v, n);
    case MAT_T_UINT8:
      return Values<uint8_t>(v, n);
    case MAT_T_INT16:
      return Values<int16_t>(v, n);
    case MAT_T_UINT16:
      return Values<uint16_t>(v, n);
    case MAT_T_INT32:
      return Values<int32_t>(v, n);
    case MAT_T_UINT32:
      return Values<uint32_t>(v, n);
    case MAT_T_INT64:
      return Values<int64_t>(v, n);
    case MAT_T_UINT64:
      return Values<uint64_t>(v, n);
    default:
      *why = "is not numeric";
      return {};
  }
}

bool IsNumericClass(matio_classes c) {
  return c == MAT_C_DOUBLE || c == MAT_C_SINGLE || c == MAT_C_INT8 || c == MAT_C_UINT8 ||
         c == MAT_C_INT16 || c == MAT_C_UINT16 || c == MAT_C_INT32 || c == MAT_C_UINT32 ||
         c == MAT_C_INT64 || c == MAT_C_UINT64 || c == MAT_C_SPARSE;
}

// The values decoded in the file so far, of at most `max`; over it, the variable that
// brought it there is thrown as a reason.
struct Budget {
  uint64_t used = 0, max = kMaxDecodedValues;
};
struct OverBudget {
  std::string why;
};

void Collect(const matvar_t* v, const std::string& name, int depth, Budget* budget,
             MatColumns* out);

void CollectNumeric(const matvar_t* v, const std::string& name, Budget* budget,
                    MatColumns* out) {
  const std::vector<size_t> dims(v->dims, v->dims + v->rank);
  std::string why = v->isComplex                    ? "is complex"
                    : v->class_type == MAT_C_SPARSE ? "is sparse"
                                                    : ShapeProblem(dims);
  std::vector<double> values;
  if (why.empty()) {
    size_t n = 1;
    for (size_t d : dims) n *= d;
    if (n > budget->max - budget->used) {
      throw OverBudget{fmt::format("variable '{}': its {} values bring the file's to {}, more "
                                   "than the {} a file may have",
                                   name, n, budget->used + n, budget->max)};
    }
    budget->used += n;
    values = ValuesOf(v, n, &why);
  }
  AddNumeric(name, dims, std::move(why), std::move(values), out);
}

void CollectStruct(const matvar_t* v, const std::string& name, int depth, Budget* budget,
                   MatColumns* out) {
  size_t elements = 1;
  for (int d = 0; d < v->rank; ++d) elements *= v->dims[d];
  if (elements != 1) {
    out->unusable.emplace_back(name, "is a struct array, not a 1x1 struct");
    return;
  }
  matvar_t* s = const_cast<matvar_t*>(v);
  const unsigned fields = Mat_VarGetNumberOfFields(s);
  char* const* names = Mat_VarGetStructFieldnames(v);
  for (unsigned f = 0; f < fields; ++f) {
    const matvar_t* field = Mat_VarGetStructFieldByIndex(s, f, 0);
    if (field != nullptr && names != nullptr && names[f] != nullptr) {
      Collect(field, name + "." + names[f], depth + 1, budget, out);
    }
  }
}

// A variable (or struct field) named `name`: its column, its fields, or its text.
void Collect(const matvar_t* v, const std::string& name, int depth, Budget* budget,
             MatColumns* out) {
  if (IsNumericClass(v->class_type)) {
    CollectNumeric(v, name, budget, out);
  } else if (v->class_type == MAT_C_STRUCT && depth < kMaxStructDepth) {
    CollectStruct(v, name, depth, budget, out);
  } else if (v->class_type == MAT_C_CHAR && v->data != nullptr && v->rank == 2) {
    const bool wide = v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16;
    if (!wide && v->data_type != MAT_T_UINT8 && v->data_type != MAT_T_UTF8) return;
    const size_t n = std::min(v->dims[0] * v->dims[1], kMaxTextLength);
    std::vector<uint16_t> codes(n);
    for (size_t i = 0; i < n; ++i) {
      codes[i] = wide ? static_cast<const uint16_t*>(v->data)[i]
                      : static_cast<const unsigned char*>(v->data)[i];
    }
    AddText(name, {v->dims[0], v->dims[1]}, codes, out);
  }
}

// The child's work: 'C' and the columns, or 'E' and the reason the file cannot be read.
std::string ReadInChild(const std::string& path, uint64_t max_values) {
  Mat_LogInitFunc("mvemcal", [](int, char*) {});
  const std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (mat == nullptr || Mat_GetVersion(mat.get()) != MAT_FT_MAT73) {
    return "Enot a MATLAB 7.3 .mat file that can be read (its HDF5 structure is damaged)";
  }
  // In the file's order, each read once. libmatio ends the sequence at the first variable
  // whose description cannot be read, as its directory (Mat_GetDir) does.
  MatColumns columns;
  Budget budget;
  budget.max = max_values;
  for (;;) {
    const std::unique_ptr<matvar_t, VarFree> v(Mat_VarReadNext(mat.get()));
    if (v == nullptr) break;
    try {
      if (v->name != nullptr) Collect(v.get(), v->name, 0, &budget, &columns);
    } catch (const OverBudget& e) {
      return "E" + e.why;
    }
  }
  return "C" + Serialize(columns);
}

// Where the file's HDF5 superblock (after MATLAB's 512-byte user block) says its data ends,
// or 0 where it cannot be read: an end past the file's is a file cut short.
uint64_t Hdf5End(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char b[64] = {};
  in.seekg(512);
  if (!in.read(reinterpret_cast<char*>(b), sizeof(b))) return 0;
  if (std::memcmp(b, "\x89HDF\r\n\x1a\n", 8) != 0) return 0;
  const int version = b[8];
  const int offset_size = version <= 1 ? b[13] : b[9];
  if (version > 3 || (offset_size != 4 && offset_size != 8)) return 0;
  const int at = (version == 0 ? 24 : version == 1 ? 28 : 12) + 2 * offset_size;
  uint64_t end = 0;
  for (int i = 0; i < offset_size; ++i) end |= uint64_t{b[at + i]} << (8 * i);
  return end;
}

}  // namespace

ChildLimits Mat73Limits() {
  ChildLimits limits;
  limits.max_output = kMaxMat73Output;
  return limits;
}

MatColumns ReadMat73(const std::string& path, const ChildLimits& limits, uint64_t max_values) {
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  const uint64_t end = Hdf5End(path);
  if (!ec && end > size) {
    throw InputError(
        path, 0, 0,
        fmt::format("this MATLAB 7.3 file is cut short: its HDF5 data ends at byte {}, "
                    "the file after {}",
                    end, size));
  }
  std::string output, why;
  if (!RunInChild([&] { return ReadInChild(path, max_values); }, limits, &output, &why)) {
    throw InputError(path, 0, 0,
                     fmt::format("the HDF5 library {} reading this MATLAB 7.3 file: the file "
                                 "is damaged",
                                 why));
  }
  if (!output.empty() && output[0] == 'E') throw InputError(path, 0, 0, output.substr(1));
  MatColumns columns;
  if (output.empty() || output[0] != 'C' || !Parse(std::string_view(output).substr(1), &columns)) {
    throw InputError(path, 0, 0,
                     "reading this MATLAB 7.3 file gave a malformed answer: the file is damaged");
  }
  return columns;
}

}  // namespace mvemcal::dynolog
