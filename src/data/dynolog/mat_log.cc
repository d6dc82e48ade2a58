#include "data/dynolog/mat_log.h"

#include <fmt/format.h>
#include <matio.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <memory>

#include "model/common/error.h"

namespace mvemcal {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};

template <typename T>
void Copy(const matvar_t* v, size_t n, std::vector<double>* out) {
  const T* data = static_cast<const T*>(v->data);
  for (size_t i = 0; i < n; ++i) out->push_back(static_cast<double>(data[i]));
}

// A numeric variable's values as doubles; false (and `why`) for what is not a real vector.
bool VectorOf(const matvar_t* v, std::vector<double>* out, std::string* why) {
  if (v->isComplex) {
    *why = "is complex";
    return false;
  }
  if (v->class_type == MAT_C_SPARSE) {
    *why = "is sparse";
    return false;
  }
  size_t n = 1, longest = 0;
  for (int d = 0; d < v->rank; ++d) {
    n *= v->dims[d];
    longest = std::max(longest, v->dims[d]);
  }
  if (n != longest) {
    *why = fmt::format("is a {}x{} matrix, not a vector", v->dims[0], v->rank > 1 ? v->dims[1] : 1);
    return false;
  }
  if (v->data == nullptr && n > 0) {
    *why = "has no data";
    return false;
  }
  out->reserve(n);
  switch (v->data_type) {
    case MAT_T_DOUBLE:
      Copy<double>(v, n, out);
      return true;
    case MAT_T_SINGLE:
      Copy<float>(v, n, out);
      return true;
    case MAT_T_INT8:
      Copy<int8_t>(v, n, out);
      return true;
    case MAT_T_UINT8:
      Copy<uint8_t>(v, n, out);
      return true;
    case MAT_T_INT16:
      Copy<int16_t>(v, n, out);
      return true;
    case MAT_T_UINT16:
      Copy<uint16_t>(v, n, out);
      return true;
    case MAT_T_INT32:
      Copy<int32_t>(v, n, out);
      return true;
    case MAT_T_UINT32:
      Copy<uint32_t>(v, n, out);
      return true;
    case MAT_T_INT64:
      Copy<int64_t>(v, n, out);
      return true;
    case MAT_T_UINT64:
      Copy<uint64_t>(v, n, out);
      return true;
    default:
      *why = "is not numeric";
      return false;
  }
}

bool IsNumericClass(matio_classes c) {
  return c == MAT_C_DOUBLE || c == MAT_C_SINGLE || c == MAT_C_INT8 || c == MAT_C_UINT8 ||
         c == MAT_C_INT16 || c == MAT_C_UINT16 || c == MAT_C_INT32 || c == MAT_C_UINT32 ||
         c == MAT_C_INT64 || c == MAT_C_UINT64 || c == MAT_C_SPARSE;
}

struct Collected {
  std::vector<NamedColumn> columns;
  std::vector<std::pair<std::string, std::string>> unusable;  // name, why
  std::vector<std::string> metadata;
};

// A variable (or struct field) named `name`: its column, its fields, or its text.
void Collect(const matvar_t* v, const std::string& name, int depth, Collected* out) {
  if (IsNumericClass(v->class_type)) {
    NamedColumn c{name, {}};
    std::string why;
    if (VectorOf(v, &c.values, &why)) {
      out->columns.push_back(std::move(c));
    } else {
      out->unusable.emplace_back(name, why);
    }
  } else if (v->class_type == MAT_C_STRUCT && depth < 8) {
    size_t elements = 1;
    for (int d = 0; d < v->rank; ++d) elements *= v->dims[d];
    if (elements != 1) {
      out->unusable.emplace_back(name, "is a struct array, not a 1x1 struct");
      return;
    }
    const unsigned fields = Mat_VarGetNumberOfFields(const_cast<matvar_t*>(v));
    char* const* names = Mat_VarGetStructFieldnames(v);
    for (unsigned f = 0; f < fields; ++f) {
      const matvar_t* field = Mat_VarGetStructFieldByIndex(const_cast<matvar_t*>(v), f, 0);
      if (field != nullptr && names != nullptr && names[f] != nullptr) {
        Collect(field, name + "." + names[f], depth + 1, out);
      }
    }
  } else if (v->class_type == MAT_C_CHAR && v->data != nullptr && v->rank == 2 &&
             (v->dims[0] == 1 || v->dims[1] == 1)) {
    // One- or two-byte characters (MATLAB stores UTF-16; matio converts some files to
    // bytes); printable ASCII is kept, anything else becomes a space.
    const size_t n = v->dims[0] * v->dims[1];
    const bool wide = v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16;
    if (!wide && v->data_type != MAT_T_UINT8 && v->data_type != MAT_T_UTF8) return;
    std::string line;
    for (size_t i = 0; i < n && i < 4096; ++i) {
      const unsigned code = wide ? static_cast<const uint16_t*>(v->data)[i]
                                 : static_cast<const unsigned char*>(v->data)[i];
      line += code < 128 && std::isprint(static_cast<int>(code)) ? static_cast<char>(code) : ' ';
    }
    out->metadata.push_back(name + ": " + line);
  }
}

}  // namespace

bool IsMatFile(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".mat";
}

DynoLog ReadMatLog(const std::string& path, const ReadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path, 0, 0, "cannot open log file: no such file");
  }
  const std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (mat == nullptr) {
    throw InputError(path, 0, 0,
                     "not a MATLAB .mat file (level 5 or 7.3) that can be read: expected one "
                     "numeric vector variable per quantity");
  }
  // By name from the directory: a variable that cannot be read is named (reading on after a
  // failed one would end the file there).
  Collected collected;
  size_t count = 0;
  char* const* names = Mat_GetDir(mat.get(), &count);
  if (names == nullptr && count > 0) {
    throw InputError(path, 0, 0, "the .mat file's variable directory cannot be read");
  }
  std::vector<std::string> variables;
  for (size_t i = 0; i < count; ++i) {
    if (names[i] != nullptr) variables.emplace_back(names[i]);
  }
  for (const std::string& name : variables) {
    const std::unique_ptr<matvar_t, VarFree> v(Mat_VarRead(mat.get(), name.c_str()));
    if (v == nullptr) {
      throw InputError(path, 0, 0, fmt::format("variable '{}' cannot be read", name));
    }
    Collect(v.get(), name, 0, &collected);
  }
  // A variable that a quantity is mapped to must be usable; others are ignored, as a CSV's
  // extra columns are.
  std::map<std::string, ColumnMapping> map;
  if (options.engine != nullptr) map = options.engine->columns;
  for (const auto& [q, m] : options.column_map) map[q] = m;
  for (const auto& [name, why] : collected.unusable) {
    for (const auto& [q, m] : map) {
      if (m.column == name) {
        throw InputError(path, 0, 0,
                         fmt::format("variable '{}' (mapped to {}) {}: expected a real vector, "
                                     "one value per row",
                                     name, q, why));
      }
    }
  }
  DynoLog log = LogFromColumns(path, collected.columns, options);
  log.metadata = std::move(collected.metadata);
  return log;
}

}  // namespace mvemcal
