// The level-5 format as MathWorks' "MAT-File Format" documents it: a 128-byte header, then
// data elements, each an 8-byte tag (type, byte count) and its bytes padded to 8, or a
// small element (count in the tag's upper 16 bits, up to 4 bytes of data in the tag).
// A variable is a miMATRIX element: array flags, dimensions, name, then its class's parts;
// miCOMPRESSED holds one miMATRIX, zlib-deflated.
#include "data/dynolog/mat5_reader.h"

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>

#include "model/common/error.h"

namespace mvemcal::dynolog {
namespace {

enum Type : uint32_t {
  kInt8 = 1,
  kUint8 = 2,
  kInt16 = 3,
  kUint16 = 4,
  kInt32 = 5,
  kUint32 = 6,
  kSingle = 7,
  kDouble = 9,
  kInt64 = 12,
  kUint64 = 13,
  kMatrix = 14,
  kCompressed = 15,
  kUtf8 = 16,
  kUtf16 = 17,
  kUtf32 = 18,
};
enum Class : int { kStruct = 2, kChar = 4, kSparse = 5, kFirstNumeric = 6, kLastNumeric = 15 };

// Damage found in a variable: why, completed with the variable and its offset by ReadMat5.
struct Broken {
  std::string why;
};

uint64_t Unsigned(const unsigned char* p, int bytes, bool big) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= uint64_t{p[big ? bytes - 1 - i : i]} << (8 * i);
  return v;
}

// Bytes read in order: the file's, or a compressed element's inflated stream.
class Stream {
 public:
  virtual ~Stream() = default;
  // The next n bytes into `out`, or skipped where `out` is null: false where they end first.
  virtual bool Read(uint64_t n, unsigned char* out) = 0;
  virtual const char* what() const = 0;  // "the file", for "... ends inside its name"
};

class FileStream final : public Stream {
 public:
  FileStream(std::FILE* file, uint64_t size) : file_(file), size_(size) {}
  bool Read(uint64_t n, unsigned char* out) override {
    if (n > size_ - at_) return false;
    if (out != nullptr ? std::fread(out, 1, n, file_) != n
                       : fseeko(file_, static_cast<off_t>(n), SEEK_CUR) != 0) {
      throw Broken{"the file cannot be read"};
    }
    at_ += n;
    return true;
  }
  const char* what() const override { return "the file"; }
  uint64_t at() const { return at_; }
  uint64_t size() const { return size_; }
  void Seek(uint64_t at) {
    if (fseeko(file_, static_cast<off_t>(at), SEEK_SET) != 0) {
      throw Broken{"the file cannot be read"};
    }
    at_ = at;
  }

 private:
  std::FILE* file_;
  uint64_t size_, at_ = 0;
};

// `compressed` bytes of the file (all present), inflated as they are read.
class InflateStream final : public Stream {
 public:
  InflateStream(FileStream* file, uint64_t compressed) : file_(file), left_(compressed) {
    if (inflateInit(&z_) != Z_OK) throw Broken{"zlib cannot be initialised"};
  }
  ~InflateStream() override { inflateEnd(&z_); }
  InflateStream(const InflateStream&) = delete;
  InflateStream& operator=(const InflateStream&) = delete;

  bool Read(uint64_t n, unsigned char* out) override {
    unsigned char scratch[16384];
    while (n > 0) {
      if (ended_) return false;
      if (z_.avail_in == 0) {
        if (left_ == 0) return false;
        const uint64_t chunk = std::min<uint64_t>(left_, sizeof(in_));
        if (!file_->Read(chunk, in_)) throw Broken{"the file ends inside its compressed data"};
        left_ -= chunk;
        z_.next_in = in_;
        z_.avail_in = static_cast<uInt>(chunk);
      }
      const uInt step = static_cast<uInt>(std::min<uint64_t>(n, sizeof(scratch)));
      z_.next_out = out != nullptr ? out : scratch;
      z_.avail_out = step;
      const uInt input = z_.avail_in;
      const int result = inflate(&z_, Z_NO_FLUSH);
      const bool stuck = result == Z_BUF_ERROR && z_.avail_out == step && z_.avail_in == input;
      if (stuck || (result != Z_OK && result != Z_STREAM_END && result != Z_BUF_ERROR)) {
        throw Broken{fmt::format("its compressed data is corrupt (zlib: {})",
                                 z_.msg != nullptr ? z_.msg : zError(result))};
      }
      ended_ = result == Z_STREAM_END;
      const uInt produced = step - z_.avail_out;
      n -= produced;
      if (out != nullptr) out += produced;
    }
    return true;
  }
  const char* what() const override { return "its compressed data"; }

 private:
  FileStream* file_;
  uint64_t left_;
  z_stream z_{};
  unsigned char in_[16384];
  bool ended_ = false;
};

// A variable's reading: its stream, byte order, the name (a field's path) that an error
// names, set as soon as it is known, and the values decoded in the file so far, of at most
// `max_values`.
struct Reader {
  Stream* in;
  bool big;
  std::string* where;
  uint64_t* values;
  uint64_t max_values;
};

// What is read at a time: a claimed byte count is never allocated at once, only the bytes
// that arrive, so an inflated stream that ends early costs what it inflated.
constexpr uint64_t kChunk = uint64_t{1} << 20;
// The small parts of a matrix: dimensions (int32 each), a name, a struct's field names.
constexpr uint64_t kMaxDimensions = 32;
constexpr uint64_t kMaxNameBytes = uint64_t{64} << 10;

struct Tag {
  uint32_t type = 0;
  uint32_t bytes = 0;
  bool small = false;
  unsigned char data[4] = {};
};

// The next element's tag, within the `*left` bytes of the matrix it is part of.
Tag NextTag(const Reader& r, uint64_t* left, const char* what) {
  unsigned char b[8];
  if (*left < 8) throw Broken{fmt::format("its {} is missing: its matrix ends before it", what)};
  if (!r.in->Read(8, b)) throw Broken{fmt::format("{} ends inside its {}", r.in->what(), what)};
  *left -= 8;
  Tag t;
  const uint32_t first = static_cast<uint32_t>(Unsigned(b, 4, r.big));
  if ((first >> 16) != 0) {  // small element
    t.type = first & 0xffff;
    t.bytes = first >> 16;
    t.small = true;
    if (t.bytes > 4)
      throw Broken{fmt::format("its {} claims {} bytes in a small element", what, t.bytes)};
    std::memcpy(t.data, b + 4, 4);
  } else {
    t.type = first;
    t.bytes = static_cast<uint32_t>(Unsigned(b + 4, 4, r.big));
    if (t.bytes > *left) {
      throw Broken{
          fmt::format("its {} claims {} bytes, its matrix has {} left", what, t.bytes, *left)};
    }
  }
  return t;
}

// Bytes a matrix claims past what is read of it: padding, or parts that give no column.
// An inflated stream may end there: libmatio writes a compressed character variable with a
// byte count that is 8 more than its data (whatever is read after an early end is missing,
// and refused as such).
void SkipRest(const Reader& r, uint64_t bytes) { r.in->Read(bytes, nullptr); }

void Skip(const Reader& r, uint64_t* left) {
  SkipRest(r, *left);
  *left = 0;
}

// An element's data and its padding to 8 bytes: the first `keep` bytes of the data handed
// to `take` in pieces of at most kChunk (a multiple of 8) as they are read, the rest skipped.
using Take = std::function<void(const unsigned char*, size_t)>;
void ReadData(const Reader& r, const Tag& t, uint64_t* left, const char* what, uint64_t keep,
              const Take& take) {
  if (t.small) {
    if (take) take(t.data, std::min<uint64_t>(t.bytes, keep));
    return;
  }
  const uint64_t kept = take ? std::min<uint64_t>(t.bytes, keep) : 0;
  std::vector<unsigned char> chunk(std::min(kept, kChunk));
  for (uint64_t done = 0; done < t.bytes;) {
    const uint64_t n = done < kept ? std::min(kept - done, kChunk) : t.bytes - done;
    if (!r.in->Read(n, done < kept ? chunk.data() : nullptr)) {
      throw Broken{
          fmt::format("its {} claims {} bytes, {} ends before them", what, t.bytes, r.in->what())};
    }
    if (done < kept) take(chunk.data(), n);
    done += n;
  }
  *left -= t.bytes;
  const uint64_t padding = std::min<uint64_t>((8 - t.bytes % 8) % 8, *left);
  *left -= padding;
  SkipRest(r, padding);
}

// A small part's bytes: refused where it claims more than `max`.
std::vector<unsigned char> Data(const Reader& r, uint64_t* left, const char* what, uint32_t type,
                                uint64_t max) {
  const Tag t = NextTag(r, left, what);
  if (type != 0 && t.type != type) {
    throw Broken{fmt::format("its {} has type {}, expected {}", what, t.type, type)};
  }
  if (t.bytes > max) {
    throw Broken{fmt::format("its {} claims {} bytes, more than the {} it may have", what,
                             t.bytes, max)};
  }
  std::vector<unsigned char> data;
  ReadData(r, t, left, what, max, [&data](const unsigned char* p, size_t n) {
    data.insert(data.end(), p, p + n);
  });
  return data;
}

int TypeSize(uint32_t type) {
  switch (type) {
    case kInt8:
    case kUint8:
    case kUtf8:
      return 1;
    case kInt16:
    case kUint16:
    case kUtf16:
      return 2;
    case kInt32:
    case kUint32:
    case kSingle:
    case kUtf32:
      return 4;
    case kDouble:
    case kInt64:
    case kUint64:
      return 8;
    default:
      return 0;
  }
}

std::string Dims(const std::vector<size_t>& dims) {
  std::string s;
  for (size_t d : dims) s += (s.empty() ? "" : "x") + std::to_string(d);
  return s;
}

// Array flags, dimensions and name: what every matrix begins with.
struct Head {
  int cls = 0;
  bool complex = false;
  std::vector<size_t> dims;
  uint64_t elements = 1;
  std::string name;
};

Head ReadHead(const Reader& r, uint64_t* left) {
  Head h;
  const std::vector<unsigned char> flags = Data(r, left, "array flags", 0, 64);
  if (flags.size() != 8) throw Broken{"its array flags are not 8 bytes"};
  const uint32_t f = static_cast<uint32_t>(Unsigned(flags.data(), 4, r.big));
  h.cls = static_cast<int>(f & 0xff);
  h.complex = (f & 0x0800) != 0;
  const std::vector<unsigned char> d = Data(r, left, "dimensions", kInt32, 4 * kMaxDimensions);
  if (d.size() < 8 || d.size() % 4 != 0) throw Broken{"its dimensions are not 2 or more int32"};
  bool overflow = false;
  for (size_t i = 0; i < d.size(); i += 4) {
    const auto n = static_cast<int32_t>(static_cast<uint32_t>(Unsigned(&d[i], 4, r.big)));
    if (n < 0) throw Broken{fmt::format("its dimension {} is negative ({})", i / 4 + 1, n)};
    h.dims.push_back(static_cast<size_t>(n));
    overflow = overflow || (n != 0 && h.elements > UINT64_MAX / static_cast<uint64_t>(n));
    h.elements *= static_cast<uint64_t>(n);
  }
  if (overflow) throw Broken{fmt::format("its dimensions {} overflow a count", Dims(h.dims))};
  const std::vector<unsigned char> name = Data(r, left, "name", kInt8, kMaxNameBytes);
  h.name.assign(name.begin(), std::find(name.begin(), name.end(), '\0'));
  return h;
}

// A stored value, its bytes read as an unsigned integer, as the double it is.
double Value(uint64_t u, uint32_t type) {
  switch (type) {
    case kInt8:
      return static_cast<int8_t>(u);
    case kInt16:
      return static_cast<int16_t>(u);
    case kInt32:
      return static_cast<int32_t>(u);
    case kInt64:
      return static_cast<double>(static_cast<int64_t>(u));
    case kSingle: {
      const auto bits = static_cast<uint32_t>(u);
      float x;
      std::memcpy(&x, &bits, sizeof(x));
      return x;
    }
    case kDouble: {
      double x;
      std::memcpy(&x, &u, sizeof(x));
      return x;
    }
    default:
      return static_cast<double>(u);  // the unsigned types
  }
}

// A numeric part of `elements` values: its tag and size checked against them; the values
// decoded when `values` is not null.
void ReadPart(const Reader& r, uint64_t* left, const Head& h, const char* what,
              std::vector<double>* values) {
  const Tag t = NextTag(r, left, what);
  const int size = TypeSize(t.type);
  if (size == 0 || t.type == kUtf8 || t.type == kUtf16 || t.type == kUtf32) {
    throw Broken{fmt::format("its {} has type {}, not a number type", what, t.type)};
  }
  if (h.elements > UINT64_MAX / static_cast<uint64_t>(size) ||
      h.elements * static_cast<uint64_t>(size) != t.bytes) {
    throw Broken{fmt::format("its dimensions {} claim {} values of {} bytes, its {} has {} bytes",
                             Dims(h.dims), h.elements, size, what, t.bytes)};
  }
  if (values == nullptr) return ReadData(r, t, left, what, 0, nullptr);
  if (h.elements > r.max_values - *r.values) {
    throw Broken{fmt::format("its {} values bring the file's to {}, more than the {} a file may "
                             "have",
                             h.elements, *r.values + h.elements, r.max_values)};
  }
  *r.values += h.elements;
  // Decoded as the bytes arrive: the values grow with the data read, not with the claim.
  ReadData(r, t, left, what, t.bytes, [&](const unsigned char* p, size_t n) {
    for (size_t i = 0; i + static_cast<size_t>(size) <= n; i += static_cast<size_t>(size)) {
      values->push_back(Value(Unsigned(p + i, size, r.big), t.type));
    }
  });
}

void ReadNumeric(const Reader& r, uint64_t* left, const Head& h, MatColumns* out) {
  std::string why = h.complex          ? "is complex"
                    : h.cls == kSparse ? "is sparse"
                                       : ShapeProblem(h.dims);
  if (h.cls == kSparse) {  // row indices, column starts, values: unread
    Skip(r, left);
    AddNumeric(*r.where, h.dims, why, {}, out);
    return;
  }
  std::vector<double> values;
  ReadPart(r, left, h, "real part", why.empty() ? &values : nullptr);
  if (h.complex) ReadPart(r, left, h, "imaginary part", nullptr);
  AddNumeric(*r.where, h.dims, std::move(why), std::move(values), out);
}

// Only the characters a metadata line keeps are held; the rest are read past.
void ReadText(const Reader& r, uint64_t* left, const Head& h, MatColumns* out) {
  const Tag t = NextTag(r, left, "text");
  const int size = TypeSize(t.type);
  if (size != 1 && size != 2) throw Broken{fmt::format("its text has type {}", t.type)};
  if (t.type != kUtf8 && h.elements * static_cast<uint64_t>(size) != t.bytes) {
    throw Broken{
        fmt::format("its dimensions {} claim {} characters of {} bytes, its text has {} "
                    "bytes",
                    Dims(h.dims), h.elements, size, t.bytes)};
  }
  std::vector<uint16_t> codes;
  ReadData(r, t, left, "text", kMaxTextLength * static_cast<uint64_t>(size),
           [&](const unsigned char* p, size_t n) {
             for (size_t i = 0; i + static_cast<size_t>(size) <= n;
                  i += static_cast<size_t>(size)) {
               codes.push_back(static_cast<uint16_t>(Unsigned(p + i, size, r.big)));
             }
           });
  AddText(*r.where, h.dims, codes, out);
}

void ReadMatrix(const Reader& r, uint64_t bytes, const std::string& path, int depth,
                MatColumns* out);

// A struct's field names and, for a 1x1 struct, its fields as columns "name.field".
void ReadStruct(const Reader& r, uint64_t* left, const Head& h, int depth, MatColumns* out) {
  const std::vector<unsigned char> length = Data(r, left, "field name length", kInt32, 64);
  if (length.size() != 4) throw Broken{"its field name length is not one int32"};
  const uint64_t width = Unsigned(length.data(), 4, r.big);
  const std::vector<unsigned char> names = Data(r, left, "field names", kInt8, kMaxNameBytes);
  if (width == 0 ? !names.empty() : names.size() % width != 0) {
    throw Broken{
        fmt::format("its field names ({} bytes) are not of {} bytes each", names.size(), width)};
  }
  const uint64_t fields = width == 0 ? 0 : names.size() / width;
  if (h.elements != 0 && fields > *left / 8 / h.elements) {
    throw Broken{fmt::format("its {} elements of {} fields do not fit in the {} bytes left",
                             h.elements, fields, *left)};
  }
  const std::string self = *r.where;
  if (depth >= kMaxStructDepth) return Skip(r, left);
  if (h.elements != 1) {
    out->unusable.emplace_back(self, "is a struct array, not a 1x1 struct");
    return Skip(r, left);
  }
  for (uint64_t f = 0; f < fields; ++f) {
    const auto begin = names.begin() + static_cast<std::ptrdiff_t>(f * width);
    const std::string field(begin,
                            std::find(begin, begin + static_cast<std::ptrdiff_t>(width), '\0'));
    const Tag t = NextTag(r, left, "field");
    if (t.type != kMatrix || t.small) {
      throw Broken{fmt::format("its field '{}' has type {}, not a matrix", field, t.type)};
    }
    ReadMatrix(r, t.bytes, self + "." + field, depth + 1, out);
    *left -= t.bytes;
    *r.where = self;
  }
}

// A matrix element's `bytes`, as the variable (or field) `path`; empty for a top-level
// variable, which is named by its own name. Reads exactly `bytes`.
void ReadMatrix(const Reader& r, uint64_t bytes, const std::string& path, int depth,
                MatColumns* out) {
  uint64_t left = bytes;
  if (left == 0) return;  // an empty matrix: an unset struct field
  const Head h = ReadHead(r, &left);
  *r.where = path.empty() ? h.name : path;
  if (h.cls == kSparse || (h.cls >= kFirstNumeric && h.cls <= kLastNumeric)) {
    ReadNumeric(r, &left, h, out);
  } else if (h.cls == kChar) {
    ReadText(r, &left, h, out);
  } else if (h.cls == kStruct) {
    ReadStruct(r, &left, h, depth, out);
  }
  Skip(r, &left);  // what follows (or a class that gives no column)
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// A compressed variable: one matrix element, inflated as it is read. `present` of its
// `bytes` are in the file; where that is fewer, only its name is read, for the error.
void ReadCompressed(FileStream* file, const Reader& in, uint64_t bytes, uint64_t present,
                    MatColumns* out) {
  InflateStream z(file, std::min(bytes, present));
  const Reader r{&z, in.big, in.where, in.values, in.max_values};
  std::string* where = in.where;
  uint64_t room = UINT64_MAX;
  const Tag t = NextTag(r, &room, "compressed matrix");
  if (t.type != kMatrix || t.small) {
    throw Broken{fmt::format("its compressed element holds type {}, not a matrix", t.type)};
  }
  if (t.bytes > kMaxInflatedVariable) {
    throw Broken{fmt::format("it inflates to {} bytes, more than the {} a variable may have",
                             t.bytes, kMaxInflatedVariable)};
  }
  if (bytes > present) {
    uint64_t left = t.bytes;
    *where = ReadHead(r, &left).name;
    return;
  }
  ReadMatrix(r, t.bytes, "", 0, out);
}

// The top-level element at the file's position, read whole; Broken for damage.
void ReadElement(FileStream* file, bool big, std::string* where, uint64_t* values,
                 uint64_t max_values, MatColumns* out) {
  const uint64_t at = file->at();
  const Reader r{file, big, where, values, max_values};
  unsigned char b[8];
  if (!file->Read(8, b)) throw Broken{"the file ends inside its tag"};
  const uint32_t type = static_cast<uint32_t>(Unsigned(b, 4, big));
  const uint64_t bytes = Unsigned(b + 4, 4, big);
  const uint64_t present = file->size() - at - 8;
  if (type != kMatrix && type != kCompressed) {
    throw Broken{fmt::format("it has type {}, not a matrix (14) or compressed (15)", type)};
  }
  const char* kind = type == kCompressed ? "compressed data" : "data";
  if (bytes > present) {  // cut short: named where its name is there, then refused
    try {
      if (type == kCompressed) {
        ReadCompressed(file, r, bytes, present, out);
      } else {
        uint64_t left = present;
        *where = ReadHead(r, &left).name;
      }
    } catch (const Broken&) {
    }
    throw Broken{
        fmt::format("its {} claims {} bytes, the file ends after {}", kind, bytes, present)};
  }
  if (type == kCompressed) {
    ReadCompressed(file, r, bytes, present, out);
  } else {
    ReadMatrix(r, bytes, "", 0, out);
  }
  file->Seek(at + 8 + bytes);
}

}  // namespace

MatHeader ReadMatHeader(const std::string& path) {
  MatHeader h;
  const std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  unsigned char b[128];
  if (f == nullptr || std::fread(b, 1, sizeof(b), f.get()) != sizeof(b)) return h;
  if (!((b[126] == 'I' && b[127] == 'M') || (b[126] == 'M' && b[127] == 'I'))) return h;
  h.big_endian = b[126] == 'M';
  const auto version = static_cast<int>(Unsigned(b + 124, 2, h.big_endian));
  if (version == 0x0100 || version == 0x0200) h.version = version;
  return h;
}

MatColumns ReadMat5(const std::string& path, const MatHeader& header, uint64_t max_values) {
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  const std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (ec || f == nullptr) throw InputError(path, 0, 0, "cannot open log file");
  FileStream file(f.get(), size);
  MatColumns out;
  std::string where;
  uint64_t values = 0;
  try {
    file.Seek(128);
  } catch (const Broken& b) {
    throw InputError(path, 0, 0, b.why);
  }
  while (file.at() < size) {
    const uint64_t at = file.at();
    where.clear();
    try {
      ReadElement(&file, header.big_endian, &where, &values, max_values, &out);
    } catch (const Broken& b) {
      const std::string who = where.empty() ? "the variable" : fmt::format("variable '{}'", where);
      throw InputError(path, 0, 0, fmt::format("{} at byte {}: {}", who, at, b.why));
    }
  }
  return out;
}

}  // namespace mvemcal::dynolog
