#include "data/dynolog/mat_columns.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>

namespace mvemcal::dynolog {

std::string ShapeProblem(const std::vector<size_t>& dims) {
  size_t n = 1, longest = 0;
  bool overflow = false;
  for (size_t d : dims) {
    overflow = overflow || (d != 0 && n > SIZE_MAX / d);
    n *= d;
    longest = std::max(longest, d);
  }
  if (!overflow && (n == longest || n == 0)) return "";
  return fmt::format("is a {}x{} matrix, not a vector", dims.empty() ? 0 : dims[0],
                     dims.size() > 1 ? dims[1] : 1);
}

void AddNumeric(const std::string& name, const std::vector<size_t>& dims, std::string why,
                std::vector<double> values, MatColumns* out) {
  if (why.empty()) why = ShapeProblem(dims);
  if (why.empty()) {
    out->columns.push_back({name, std::move(values)});
  } else {
    out->unusable.emplace_back(name, std::move(why));
  }
}

void AddText(const std::string& name, const std::vector<size_t>& dims,
             const std::vector<uint16_t>& codes, MatColumns* out) {
  if (dims.size() != 2 || (dims[0] != 1 && dims[1] != 1)) return;
  std::string line;
  for (size_t i = 0; i < codes.size() && i < kMaxTextLength; ++i) {
    const unsigned code = codes[i];
    line += code < 128 && std::isprint(static_cast<int>(code)) ? static_cast<char>(code) : ' ';
  }
  out->metadata.push_back(name + ": " + line);
}

namespace {

void PutSize(uint64_t n, std::string* out) {
  for (int b = 0; b < 8; ++b) out->push_back(static_cast<char>((n >> (8 * b)) & 0xff));
}

void PutString(const std::string& s, std::string* out) {
  PutSize(s.size(), out);
  out->append(s);
}

// Reads from `bytes` at `*at`, each read checked against the bytes left.
class Cursor {
 public:
  explicit Cursor(std::string_view bytes) : bytes_(bytes) {}
  bool Size(uint64_t* n) {
    if (bytes_.size() - at_ < 8) return false;
    *n = 0;
    for (int b = 0; b < 8; ++b) {
      *n |= uint64_t{static_cast<unsigned char>(bytes_[at_ + static_cast<size_t>(b)])} << (8 * b);
    }
    at_ += 8;
    return true;
  }
  // A count of records of at least `record` bytes each, no more than the bytes left hold.
  bool Count(uint64_t record, uint64_t* n) { return Size(n) && *n <= Left() / record; }
  bool String(std::string* s) {
    uint64_t n = 0;
    if (!Size(&n) || n > Left()) return false;
    s->assign(bytes_.substr(at_, n));
    at_ += n;
    return true;
  }
  bool Doubles(std::vector<double>* v) {
    uint64_t n = 0;
    if (!Count(sizeof(double), &n)) return false;
    v->resize(n);
    if (n > 0) std::memcpy(v->data(), bytes_.data() + at_, n * sizeof(double));
    at_ += n * sizeof(double);
    return true;
  }
  uint64_t Left() const { return bytes_.size() - at_; }

 private:
  std::string_view bytes_;
  size_t at_ = 0;
};

constexpr uint64_t kMagic = 0x31534c4f434d564dULL;  // "MVMCOLS1"

}  // namespace

// The doubles are in the host's byte order: parent and child are one program on one host.
std::string Serialize(const MatColumns& c) {
  std::string out;
  PutSize(kMagic, &out);
  PutSize(c.columns.size(), &out);
  for (const NamedColumn& col : c.columns) {
    PutString(col.name, &out);
    PutSize(col.values.size(), &out);
    out.append(reinterpret_cast<const char*>(col.values.data()),
               col.values.size() * sizeof(double));
  }
  PutSize(c.unusable.size(), &out);
  for (const auto& [name, why] : c.unusable) {
    PutString(name, &out);
    PutString(why, &out);
  }
  PutSize(c.metadata.size(), &out);
  for (const std::string& line : c.metadata) PutString(line, &out);
  return out;
}

bool Parse(std::string_view bytes, MatColumns* c) {
  Cursor in(bytes);
  uint64_t magic = 0, n = 0;
  if (!in.Size(&magic) || magic != kMagic || !in.Count(16, &n)) return false;
  c->columns.resize(n);
  for (NamedColumn& col : c->columns) {
    if (!in.String(&col.name) || !in.Doubles(&col.values)) return false;
  }
  if (!in.Count(16, &n)) return false;
  c->unusable.resize(n);
  for (auto& [name, why] : c->unusable) {
    if (!in.String(&name) || !in.String(&why)) return false;
  }
  if (!in.Count(8, &n)) return false;
  c->metadata.resize(n);
  for (std::string& line : c->metadata) {
    if (!in.String(&line)) return false;
  }
  return in.Left() == 0;
}

}  // namespace mvemcal::dynolog
