// MATLAB .mat logs against the CSV reader as the independent reference: the bundled throttle
// sweep written as a .mat (with libmatio: top-level vectors, one in a struct, integer and
// single-precision classes) reads to the same SI values as its CSV, through a column map
// that gives units and names a struct field path; bad files and variables exit 2 naming the
// file and the variable. Damaged files (cut short, sizes that disagree, a 7.3 file that
// crashes HDF5) are refused with one line and nothing on stderr.

#include "data/dynolog/mat_log.h"

#include <gtest/gtest.h>
#include <matio.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "data/dynolog/mat5_reader.h"
#include "data/dynolog/mat73_reader.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"

namespace mvemcal {
namespace {

const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

struct Var {
  std::string name;
  std::vector<double> values;
  matio_classes cls = MAT_C_DOUBLE;
  size_t rows = 0, cols = 0;  // 0: a column vector of values.size()
};

matvar_t* MakeVar(const Var& v) {
  size_t dims[2] = {v.rows > 0 ? v.rows : v.values.size(), v.cols > 0 ? v.cols : 1};
  if (v.cls == MAT_C_SINGLE) {
    std::vector<float> f(v.values.begin(), v.values.end());
    return Mat_VarCreate(v.name.c_str(), MAT_C_SINGLE, MAT_T_SINGLE, 2, dims, f.data(), 0);
  }
  if (v.cls == MAT_C_INT32) {
    std::vector<int32_t> d;
    for (double x : v.values) d.push_back(static_cast<int32_t>(x));
    return Mat_VarCreate(v.name.c_str(), MAT_C_INT32, MAT_T_INT32, 2, dims, d.data(), 0);
  }
  return Mat_VarCreate(v.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                       const_cast<double*>(v.values.data()), 0);
}

// Writes `vars` as top-level variables and `fields` inside a 1x1 struct `Data`.
void WriteMat(const std::string& path, const std::vector<Var>& vars, const std::vector<Var>& fields,
              const std::string& note = "", matio_compression compression = MAT_COMPRESSION_NONE,
              mat_ft version = MAT_FT_MAT5) {
  std::remove(path.c_str());
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, version);
  ASSERT_NE(mat, nullptr);
  for (const Var& v : vars) {
    matvar_t* m = MakeVar(v);
    Mat_VarWrite(mat, m, compression);
    Mat_VarFree(m);
  }
  if (!fields.empty()) {
    std::vector<const char*> names;
    for (const Var& f : fields) names.push_back(f.name.c_str());
    size_t dims[2] = {1, 1};
    matvar_t* s =
        Mat_VarCreateStruct("Data", 2, dims, names.data(), static_cast<unsigned>(names.size()));
    for (size_t k = 0; k < fields.size(); ++k) {
      Mat_VarSetStructFieldByIndex(s, k, 0, MakeVar(fields[k]));
    }
    Mat_VarWrite(mat, s, compression);
    Mat_VarFree(s);
  }
  if (!note.empty()) {
    size_t dims[2] = {1, note.size()};
    matvar_t* c = Mat_VarCreate("comment", MAT_C_CHAR, MAT_T_UINT8, 2, dims,
                                const_cast<char*>(note.data()), 0);
    Mat_VarWrite(mat, c, compression);
    Mat_VarFree(c);
  }
  Mat_Close(mat);
}

// The sweep's columns in its CSV units (rpm, deg, kPa, g/s, kPa, K, K).
std::vector<std::vector<double>> SweepColumns() {
  std::ifstream in(kDataset + "/throttle_sweep.csv");
  std::vector<std::vector<double>> cols(7);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'e') continue;
    size_t start = 0;
    for (int k = 0; k < 7; ++k) {
      const size_t comma = line.find(',', start);
      cols[static_cast<size_t>(k)].push_back(std::stod(line.substr(start, comma - start)));
      start = comma + 1;
    }
  }
  return cols;
}

ReadOptions MatOptions(const EngineSpec& engine) {
  ReadOptions o;
  o.engine = &engine;
  o.column_map = {
      {"engine_speed", {"EngSpd", "rpm"}},        {"throttle_angle", {"Data.Thr", "deg"}},
      {"manifold_pressure", {"Data.MAP", "kPa"}}, {"air_mass_flow", {"MAF", "g/s"}},
      {"ambient_pressure", {"Baro", "kPa"}},      {"ambient_temperature", {"Tamb", "K"}},
      {"manifold_temperature", {"Tman", "K"}}};
  return o;
}

void ExpectError(const std::string& path, const ReadOptions& o, const std::string& part);

TEST(MatLog, ReadsTheSameValuesAsTheCsv) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  const auto c = SweepColumns();
  const std::string path = ::testing::TempDir() + "/mat_log_sweep.mat";
  WriteMat(path,
           {{"EngSpd", c[0]},
            {"MAF", c[3]},
            {"Baro", c[4]},
            {"Tamb", c[5], MAT_C_SINGLE},
            {"Tman", c[6]}},
           {{"Thr", c[1], MAT_C_INT32}, {"MAP", c[2]}}, "test cell 4, sweep");
  ASSERT_TRUE(IsMatFile(path));
  const DynoLog mat = ReadDynoLog(path, MatOptions(engine));
  ReadOptions csv_options;
  csv_options.engine = &engine;
  const DynoLog csv = ReadDynoLog(kDataset + "/throttle_sweep.csv", csv_options);
  ASSERT_EQ(mat.rows(), csv.rows());
  EXPECT_EQ(mat.lines.front(), 1);  // rows, from 1
  for (const char* q : {"engine_speed", "throttle_angle", "manifold_pressure", "air_mass_flow",
                        "ambient_pressure", "manifold_temperature"}) {
    for (size_t i = 0; i < csv.rows(); ++i) {
      ASSERT_NEAR(mat.at(q)[i], csv.at(q)[i], 1e-12 * std::abs(csv.at(q)[i])) << q << " " << i;
    }
  }
  // Single precision: equal to float rounding.
  for (size_t i = 0; i < csv.rows(); ++i) {
    EXPECT_NEAR(mat.at("ambient_temperature")[i], csv.at("ambient_temperature")[i], 1e-4);
  }
  ASSERT_EQ(mat.metadata.size(), 1u);
  EXPECT_EQ(mat.metadata[0], "comment: test cell 4, sweep");
  // Compressed, as MATLAB writes by default: the same values and text.
  const std::string zipped = ::testing::TempDir() + "/mat_log_sweep_z.mat";
  WriteMat(zipped,
           {{"EngSpd", c[0]}, {"MAF", c[3]}, {"Baro", c[4]}, {"Tamb", c[5], MAT_C_SINGLE},
            {"Tman", c[6]}},
           {{"Thr", c[1], MAT_C_INT32}, {"MAP", c[2]}}, "test cell 4, sweep",
           MAT_COMPRESSION_ZLIB);
  const DynoLog z = ReadDynoLog(zipped, MatOptions(engine));
  ASSERT_EQ(z.rows(), csv.rows());
  EXPECT_EQ(z.at("manifold_pressure")[17], mat.at("manifold_pressure")[17]);
  ASSERT_EQ(z.metadata.size(), 1u);
  EXPECT_EQ(z.metadata[0], "comment: test cell 4, sweep");
}

// Time is checked on the rows kept: a repeated time on a row dropped for its NaN is no error,
// and the rows stay numbered as in the file.
TEST(MatLog, TimeIsCheckedOnTheRowsKept) {
  const std::string path = ::testing::TempDir() + "/mat_log_time.mat";
  WriteMat(path, {{"t", {0.0, 1.0, 1.0, 2.0}}, {"N", {1000, 1000, NAN, 1000}}}, {});
  ReadOptions o;
  o.column_map = {{"time", {"t", "s"}}, {"engine_speed", {"N", "rpm"}}};
  o.relax.drop_invalid = true;
  const DynoLog log = ReadDynoLog(path, o);
  EXPECT_EQ(log.rows(), 3u);
  EXPECT_EQ(log.dropped_rows, 1u);
  EXPECT_EQ(log.lines, (std::vector<int>{1, 2, 4}));
  WriteMat(path, {{"t", {0.0, 1.0, 1.0}}, {"N", {1000, 1000, 1000}}}, {});
  ExpectError(path, o, "variable 't', row 3: time 1 s is not after the previous row's (2)");
}

void ExpectError(const std::string& path, const ReadOptions& o, const std::string& part) {
  try {
    ReadDynoLog(path, o);
    ADD_FAILURE() << "expected an InputError containing: " << part;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

TEST(MatLog, BadFilesAndVariablesNameTheFileAndTheVariable) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  const ReadOptions o = MatOptions(engine);
  const std::string dir = ::testing::TempDir();
  const std::string not_mat = dir + "/mat_log_text.mat";
  std::ofstream(not_mat) << "engine_speed[rpm]\n1000\n";
  ExpectError(not_mat, o, "not a MATLAB .mat file");
  const std::vector<double> ok = {1000, 2000, 3000};
  const std::vector<Var> base = {{"MAF", {10, 20, 30}},
                                 {"Baro", {100, 100, 100}},
                                 {"Tamb", {298, 298, 298}},
                                 {"Tman", {305, 305, 305}}};
  auto with = [&](std::vector<Var> extra) {
    std::vector<Var> v = base;
    v.insert(v.end(), extra.begin(), extra.end());
    return v;
  };
  const std::vector<Var> fields = {{"Thr", {10, 20, 30}}, {"MAP", {40, 60, 80}}};
  const std::string path = dir + "/mat_log_bad.mat";
  WriteMat(path, with({{"EngSpd", {1000, 2000, 3000, 4000, 5000, 6000}, MAT_C_DOUBLE, 2, 3}}),
           fields);
  ExpectError(path, o, "variable 'EngSpd' (mapped to engine_speed) is a 2x3 matrix");
  WriteMat(path, with({{"EngSpd", {1000, 2000}}}), fields);
  ExpectError(path, o, "has 2 rows");
  WriteMat(path, with({{"EngSpd", {1000, NAN, 3000}}}), fields);
  ExpectError(path, o, "variable 'EngSpd', row 2: nan is not a finite number");
  WriteMat(path, with({{"EngSpd", {1000, -5, 3000}}}), fields);
  ExpectError(path, o, "variable 'EngSpd', row 2: engine_speed = -5 rpm is physically impossible");
  // Beyond what a test cell logs, as in a CSV: Pa logged under kPa, the slip named; dropped
  // as a sensor glitch with --drop-invalid.
  WriteMat(path, with({{"EngSpd", ok}}), {{"Thr", {10, 20, 30}}, {"MAP", {40, 60000, 80}}});
  ExpectError(path, o,
              "variable 'Data.MAP', row 2: manifold_pressure = 60000 kPa is implausible for an "
              "engine (expected 1 kPa to 1 MPa): did you mean Pa?");
  ReadOptions dropping = o;
  dropping.relax.drop_invalid = true;
  const DynoLog kept = ReadDynoLog(path, dropping);
  EXPECT_EQ(kept.rows(), 2u);
  EXPECT_EQ(kept.dropped_rows, 1u);
  // A canonical name without a column map entry has no unit.
  WriteMat(path, with({{"engine_speed", ok}}), fields);
  ReadOptions unmapped = o;
  unmapped.column_map.erase("engine_speed");
  ExpectError(path, unmapped, "a .mat variable carries no unit");
  // A map naming a variable the file lacks, for a quantity the use needs.
  ReadOptions required = o;
  required.required = {"engine_speed"};
  WriteMat(path, base, fields);
  ExpectError(path, required, "'EngSpd'");
}

// The file's bytes, and a file of the first `size` of them.
std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::vector<double> Ramp(size_t n, double from) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = from + static_cast<double>(i);
  return v;
}

// The InputError's message, with nothing printed on stderr.
std::string QuietError(const std::string& path, const ReadOptions& o) {
  ::testing::internal::CaptureStderr();
  std::string what;
  try {
    ReadMatLog(path, o);
  } catch (const InputError& e) {
    what = e.what();
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_FALSE(what.empty()) << "expected an InputError for " << path;
  EXPECT_EQ(what.find(path), 0u) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  return what;
}

ReadOptions SpeedAndFlow() {
  ReadOptions o;
  o.column_map = {{"engine_speed", {"EngSpd", "rpm"}}, {"air_mass_flow", {"MAF", "g/s"}}};
  return o;
}

// Cut inside a variable's data, plain and compressed: refused, naming the variable and the
// byte where it begins (the size of the file of the variables before it), where the old
// reader gave the rows of `MAF` the values of `EngSpd`.
TEST(MatLog, AFileCutShortInsideAVariableIsRefusedNamingIt) {
  const std::string dir = ::testing::TempDir();
  for (const auto compression : {MAT_COMPRESSION_NONE, MAT_COMPRESSION_ZLIB}) {
    SCOPED_TRACE(compression);
    const std::string before = dir + "/mat_log_cut_before.mat", path = dir + "/mat_log_cut.mat";
    WriteMat(before, {{"EngSpd", Ramp(500, 58065)}}, {}, "", compression);
    WriteMat(path, {{"EngSpd", Ramp(500, 58065)}, {"MAF", Ramp(500, 10)}}, {}, "", compression);
    const std::string bytes = Bytes(path);
    const size_t at = Bytes(before).size();
    const size_t cut = 100;  // past MAF's name
    ASSERT_GT(bytes.size(), at + 8 + 2 * cut);
    WriteBytes(path, bytes.substr(0, at + 8 + cut));
    const std::string what = QuietError(path, SpeedAndFlow());
    const std::string kind = compression == MAT_COMPRESSION_NONE ? "data" : "compressed data";
    EXPECT_NE(what.find(fmt::format("variable 'MAF' at byte {}: its {} claims {} bytes, the file "
                                    "ends after {}",
                                    at, kind, bytes.size() - at - 8, cut)),
              std::string::npos)
        << what;
  }
}

// Dimensions that claim 2^31-1 rows of a 3-row variable: refused by the sizes, before any
// allocation (the old reader had libmatio allocate 16 GB for it). Only the error is
// asserted; the check comes before the variable's data is read.
TEST(MatLog, DimensionsThatClaimMoreThanTheDataAreRefused) {
  const std::string path = ::testing::TempDir() + "/mat_log_dims.mat";
  WriteMat(path, {{"EngSpd", {1000, 2000, 3000}}, {"MAF", {10, 20, 30}}}, {});
  std::string bytes = Bytes(path);
  // The first variable's element: tag (8), array flags (16), dimensions tag (8), rows.
  const size_t rows = 128 + 8 + 16 + 8;
  uint32_t n = 0;
  std::memcpy(&n, &bytes[rows], 4);
  ASSERT_EQ(n, 3u);
  n = 0x7fffffff;
  std::memcpy(&bytes[rows], &n, 4);
  WriteBytes(path, bytes);
  const std::string what = QuietError(path, SpeedAndFlow());
  EXPECT_NE(what.find("variable 'EngSpd' at byte 128: its dimensions 2147483647x1 claim "
                      "2147483647 values of 8 bytes, its real part has 24 bytes"),
            std::string::npos)
      << what;
}

// A compressed variable whose matrix claims more than a variable may inflate to (1 GiB):
// refused by its claim, before inflating any of it.
TEST(MatLog, ACompressedVariableOverTheInflateCapIsRefused) {
  const std::string path = ::testing::TempDir() + "/mat_log_cap.mat";
  WriteMat(path, {{"EngSpd", {1000}}}, {});
  const std::string header = Bytes(path).substr(0, 128);
  const uint32_t matrix[2] = {14, 0x50000000};  // miMATRIX of 1.25 GiB
  std::vector<unsigned char> deflated(64);
  uLongf size = deflated.size();
  ASSERT_EQ(compress(deflated.data(), &size, reinterpret_cast<const Bytef*>(matrix), 8), Z_OK);
  const uint32_t tag[2] = {15, static_cast<uint32_t>(size)};  // miCOMPRESSED
  WriteBytes(path, header + std::string(reinterpret_cast<const char*>(tag), 8) +
                       std::string(reinterpret_cast<const char*>(deflated.data()), size));
  const std::string what = QuietError(path, SpeedAndFlow());
  EXPECT_NE(what.find("the variable at byte 128: it inflates to 1342177280 bytes, more than the "
                      "1073741824 a variable may have"),
            std::string::npos)
      << what;
}

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MVEMCAL_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define MVEMCAL_TEST_ASAN 1
#endif

// A compressed file: the header of a level-5 file, then one miCOMPRESSED element of `matrix`
// deflated.
std::string CompressedFile(const std::string& path, const std::string& matrix) {
  WriteMat(path, {{"EngSpd", {1000}}}, {});
  const std::string header = Bytes(path).substr(0, 128);
  std::vector<unsigned char> deflated(compressBound(matrix.size()));
  uLongf size = deflated.size();
  EXPECT_EQ(compress(deflated.data(), &size, reinterpret_cast<const Bytef*>(matrix.data()),
                     matrix.size()),
            Z_OK);
  const uint32_t tag[2] = {15, static_cast<uint32_t>(size)};  // miCOMPRESSED
  return header + std::string(reinterpret_cast<const char*>(tag), 8) +
         std::string(reinterpret_cast<const char*>(deflated.data()), size);
}

const std::string kName("EngSpd\0\0", 8);  // a name padded to 8

std::string Words(uint32_t a, uint32_t b) {
  const uint32_t w[2] = {a, b};
  return std::string(reinterpret_cast<const char*>(w), 8);
}

// A compressed variable whose matrix claims nearly the inflate cap (1 GiB of doubles) and
// whose stream ends 16 bytes into its data: the 174-byte file is refused, and the reading
// holds what it inflated, not the claim (the old reader allocated the claimed 1 GiB
// first). Read in a forked child whose address space is limited to 256 MiB more than it
// uses: a claim-sized allocation fails there (bad_alloc, exit 2), the refusal exits 0.
// Not under AddressSanitizer, whose shadow memory needs terabytes of address space.
TEST(MatLog, ACompressedVariableThatEndsEarlyIsRefusedWithoutItsClaimedMemory) {
#ifdef MVEMCAL_TEST_ASAN
  GTEST_SKIP() << "RLIMIT_AS cannot bound an AddressSanitizer process";
#else
  const std::string path = ::testing::TempDir() + "/mat_log_claim.mat";
  const uint32_t n = (uint32_t{1} << 27) - 8;  // values: 8n + 56 bytes of matrix < 1 GiB
  const std::string matrix = Words(14, 56 + 8 * n) + Words(6, 8) + Words(6, 0) +  // double
                             Words(5, 8) + Words(n, 1) + Words(1, 6) + kName +
                             Words(9, 8 * n) + std::string(16, '\x11');
  WriteBytes(path, CompressedFile(path, matrix));
  const std::string expected = fmt::format(
      "variable 'EngSpd' at byte 128: its real part claims {} bytes, its compressed data ends "
      "before them",
      8 * n);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    unsigned long pages = 0;  // NOLINT(runtime/int): statm's unit
    std::FILE* statm = std::fopen("/proc/self/statm", "r");
    if (statm == nullptr || std::fscanf(statm, "%lu", &pages) != 1) ::_exit(5);
    std::fclose(statm);
    const rlim_t limit = pages * static_cast<rlim_t>(::sysconf(_SC_PAGESIZE)) + (rlim_t{256} << 20);
    const rlimit r{limit, limit};
    if (::setrlimit(RLIMIT_AS, &r) != 0) ::_exit(6);
    try {
      dynolog::ReadMat5(path, dynolog::ReadMatHeader(path));
    } catch (const InputError& e) {
      ::_exit(std::string(e.what()).find(expected) != std::string::npos ? 0 : 3);
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(4);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 0) << "2: an allocation failed; 3: another error than: "
                                    << expected;
  // The same file read here: the message itself.
  const std::string what = QuietError(path, SpeedAndFlow());
  EXPECT_NE(what.find(expected), std::string::npos) << what;
#endif
}

// The small parts of a matrix have caps of their own: a name claiming 1 MiB of a compressed
// variable is refused by its claim.
TEST(MatLog, ANameOverItsCapIsRefused) {
  const std::string path = ::testing::TempDir() + "/mat_log_long_name.mat";
  const std::string matrix = Words(14, 32 + 8 + (1u << 20)) + Words(6, 8) + Words(6, 0) +
                             Words(5, 8) + Words(1, 1) + Words(1, 1u << 20) + kName;
  WriteBytes(path, CompressedFile(path, matrix));
  const std::string what = QuietError(path, SpeedAndFlow());
  EXPECT_NE(what.find("the variable at byte 128: its name claims 1048576 bytes, more than the "
                      "65536 it may have"),
            std::string::npos)
      << what;
}

// The values a file decodes in all are capped (kMaxDecodedValues; lowered here to 250):
// three variables of 100 values are refused at the third, named with its offset, in level 5
// plain and compressed, and in 7.3 (read in the child); at 300 they are read.
TEST(MatLog, AFileOverTheTotalOfValuesIsRefusedNamingTheVariable) {
  const std::string dir = ::testing::TempDir();
  const std::vector<Var> vars = {{"v0", Ramp(100, 0)}, {"v1", Ramp(100, 1)}, {"v2", Ramp(100, 2)}};
  const std::string path = dir + "/mat_log_total.mat", before = dir + "/mat_log_total_2.mat";
  for (const auto compression : {MAT_COMPRESSION_NONE, MAT_COMPRESSION_ZLIB}) {
    SCOPED_TRACE(compression);
    WriteMat(before, {vars[0], vars[1]}, {}, "", compression);
    WriteMat(path, vars, {}, "", compression);
    const dynolog::MatHeader header = dynolog::ReadMatHeader(path);
    EXPECT_EQ(dynolog::ReadMat5(path, header, 300).columns.size(), 3u);
    try {
      dynolog::ReadMat5(path, header, 250);
      ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fmt::format(
                    "variable 'v2' at byte {}: its 100 values bring the file's to 300, more "
                    "than the 250 a file may have",
                    Bytes(before).size())),
                std::string::npos)
          << e.what();
    }
  }
  WriteMat(path, vars, {}, "", MAT_COMPRESSION_NONE, MAT_FT_MAT73);
  EXPECT_EQ(dynolog::ReadMat73(path, dynolog::Mat73Limits(), 300).columns.size(), 3u);
  try {
    dynolog::ReadMat73(path, dynolog::Mat73Limits(), 250);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("variable 'v2': its 100 values bring the file's to 300, "
                                         "more than the 250 a file may have"),
              std::string::npos)
        << e.what();
  }
}

// A little-endian level-5 file of uncompressed double vectors, as a big-endian machine
// writes it: the header's version and endian indicator, every tag, flag and dimension word,
// and every double, byte-swapped.
std::string BigEndian(const std::string& little) {
  std::string big = little;
  auto swap = [&](size_t at, size_t n) { std::reverse(big.begin() + at, big.begin() + at + n); };
  auto word = [&](size_t at) {
    uint32_t w;
    std::memcpy(&w, &little[at], 4);
    return w;
  };
  swap(124, 2);
  std::swap(big[126], big[127]);
  for (size_t at = 128; at < little.size(); at += 8 + word(at + 4)) {
    const size_t end = at + 8 + word(at + 4);
    swap(at, 4);
    swap(at + 4, 4);
    for (size_t e = at + 8; e < end;) {  // the matrix's parts
      const uint32_t type = word(e), small = type >> 16, bytes = small != 0 ? small : word(e + 4);
      swap(e, 4);
      if (small != 0) {
        e += 8;
        continue;
      }
      swap(e + 4, 4);
      const size_t size = type == 9 ? 8 : type == 5 || type == 6 ? 4 : 1;
      for (size_t k = 0; k < bytes; k += size) swap(e + 8 + k, size);
      e += 8 + (bytes + 7) / 8 * 8;
    }
  }
  return big;
}

TEST(MatLog, ABigEndianFileReadsAsItsLittleEndianTwin) {
  const std::string little = ::testing::TempDir() + "/mat_log_little.mat";
  const std::string big = ::testing::TempDir() + "/mat_log_big.mat";
  WriteMat(little, {{"EngSpd", {1000, 2000, 3000}}, {"MAF", {10.5, 20.25, 30.125}}}, {});
  WriteBytes(big, BigEndian(Bytes(little)));
  const DynoLog a = ReadMatLog(little, SpeedAndFlow());
  const DynoLog b = ReadMatLog(big, SpeedAndFlow());
  EXPECT_EQ(a.values, b.values);
  ASSERT_EQ(b.rows(), 3u);
  EXPECT_EQ(b.at("air_mass_flow")[2], 30.125e-3);
}

// A level-5 data element as MATLAB writes it: tag (type, byte count), data, padding to 8.
std::string Element(uint32_t type, const std::string& data) {
  const uint32_t tag[2] = {type, static_cast<uint32_t>(data.size())};
  return std::string(reinterpret_cast<const char*>(tag), 8) + data +
         std::string((8 - data.size() % 8) % 8, '\0');
}

// MATLAB stores a double variable's values in a smaller type where they fit (here uint8,
// and int16 for negative ones): legal, read as the doubles they are.
TEST(MatLog, DoublesStoredInASmallerTypeReadAsDoubles) {
  const std::string path = ::testing::TempDir() + "/mat_log_small_type.mat";
  WriteMat(path, {{"EngSpd", {1000, 2000, 3000}}}, {});
  const std::string file = Bytes(path);
  auto matrix = [](const std::string& name, const std::string& real) {
    const uint32_t flags[2] = {6, 0}, dims[2] = {3, 1};  // mxDOUBLE_CLASS, 3x1
    return Element(14, Element(6, std::string(reinterpret_cast<const char*>(flags), 8)) +
                           Element(5, std::string(reinterpret_cast<const char*>(dims), 8)) +
                           Element(1, name) + real);
  };
  const int16_t offsets[3] = {-5, 0, 7};
  WriteBytes(
      path, file + matrix("MAF", Element(2, "\x0a\x14\x1e")) +
                matrix("Tamb", Element(3, std::string(reinterpret_cast<const char*>(offsets), 6))));
  ReadOptions o = SpeedAndFlow();
  o.column_map["ambient_temperature"] = {"Tamb", "degC"};
  const DynoLog log = ReadMatLog(path, o);
  ASSERT_EQ(log.rows(), 3u);
  EXPECT_DOUBLE_EQ(log.at("air_mass_flow")[2], 30e-3);
  EXPECT_DOUBLE_EQ(log.at("ambient_temperature")[0], 268.15);
}

// 2000 variables, read once each in file order (the old reader looked each up by name from
// the file's start: 28 s); the bench (BM_ReadMatLog) measures the cost.
TEST(MatLog, TwoThousandVariablesReadCorrectly) {
  const std::string path = ::testing::TempDir() + "/mat_log_2000.mat";
  for (const auto compression : {MAT_COMPRESSION_NONE, MAT_COMPRESSION_ZLIB}) {
    std::vector<Var> vars;
    for (int k = 0; k < 2000; ++k) vars.push_back({fmt::format("v{:04d}", k), Ramp(3, 1000 + k)});
    WriteMat(path, vars, {}, "", compression);
    ReadOptions o;
    o.column_map = {{"time", {"v0000", "s"}},
                    {"manifold_pressure", {"v1000", "Pa"}},
                    {"engine_speed", {"v1999", "rpm"}}};
    const DynoLog log = ReadMatLog(path, o);
    ASSERT_EQ(log.rows(), 3u);
    const auto& time = log.at("time");
    const auto& pressure = log.at("manifold_pressure");
    EXPECT_EQ(std::vector<double>(time.begin(), time.end()),
              (std::vector<double>{1000, 1001, 1002}));
    EXPECT_EQ(std::vector<double>(pressure.begin(), pressure.end()),
              (std::vector<double>{2000, 2001, 2002}));
    const double rpm = 3.14159265358979323846 / 30;
    EXPECT_NEAR(log.at("engine_speed")[2], 3001 * rpm, 1e-9);
  }
}

// MATLAB 7.3 (HDF5), written by libmatio: the same columns, text and field paths as level 5,
// read in the child process, with nothing on stderr.
TEST(MatLog, Version73ReadsTheSameAsLevel5) {
  const EngineSpec engine = LoadEngineSpec(kDataset + "/engine.json");
  const auto c = SweepColumns();
  const std::vector<Var> vars = {
      {"EngSpd", c[0]}, {"MAF", c[3]}, {"Baro", c[4]}, {"Tamb", c[5]}, {"Tman", c[6]}};
  const std::vector<Var> fields = {{"Thr", c[1], MAT_C_INT32}, {"MAP", c[2]}};
  const std::string v5 = ::testing::TempDir() + "/mat_log_v5.mat";
  const std::string v73 = ::testing::TempDir() + "/mat_log_v73.mat";
  WriteMat(v5, vars, fields, "cell 4");
  WriteMat(v73, vars, fields, "cell 4", MAT_COMPRESSION_NONE, MAT_FT_MAT73);
  ASSERT_EQ(Bytes(v73).substr(0, 10), "MATLAB 7.3");
  ::testing::internal::CaptureStderr();
  const DynoLog a = ReadMatLog(v5, MatOptions(engine));
  const DynoLog b = ReadMatLog(v73, MatOptions(engine));
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.lines, b.lines);
  EXPECT_EQ(b.metadata, std::vector<std::string>{"comment: cell 4"});
}

// A 7.3 file that crashes HDF5 1.10.8 (through libmatio 1.5.23's Mat_GetDir) in the process
// that reads it: refused with one line naming the file, nothing on stderr. The fixture is a
// file libmatio wrote (MAT_FT_MAT73, uncompressed: EngSpd, MAF, Baro each 20x1 doubles
// 1000:100:2900, a 1x1 struct Data with fields Thr and MAP of the same values, and a char
// comment "test cell 4"), with byte 3893 XORed with 0x6a: found by seeded random flips of
// 1 to 6 bytes past the 512-byte user block (seed 862 flipped 4009^0xfd and 3893^0x6a; the
// second alone segfaults), each read in a forked child.
TEST(MatLog, AVersion73FileThatCrashesHdf5IsAnInputError) {
  const std::string path = std::string(MVEMCAL_TEST_DATA_DIR) + "/data/dynolog/data/hdf5_crash.mat";
  const std::string what = QuietError(path, SpeedAndFlow());
  // Under AddressSanitizer the child may end by its report instead ("ended with status 1").
  EXPECT_NE(what.find(": the HDF5 library "), std::string::npos) << what;
  EXPECT_NE(what.find(" reading this MATLAB 7.3 file: the file is damaged"), std::string::npos)
      << what;
}

// A 7.3 file cut in half: one line saying so, and none of HDF5's diagnostics.
TEST(MatLog, ATruncatedVersion73FileIsOneLineWithoutDiagnostics) {
  const std::string path = ::testing::TempDir() + "/mat_log_v73_cut.mat";
  WriteMat(path, {{"EngSpd", Ramp(100, 1000)}, {"MAF", Ramp(100, 10)}}, {}, "",
           MAT_COMPRESSION_NONE, MAT_FT_MAT73);
  const std::string bytes = Bytes(path);
  WriteBytes(path, bytes.substr(0, bytes.size() / 2));
  const std::string what = QuietError(path, SpeedAndFlow());
  EXPECT_NE(what.find(fmt::format("this MATLAB 7.3 file is cut short: its HDF5 data ends at byte "
                                  "{}, the file after {}",
                                  bytes.size(), bytes.size() / 2)),
            std::string::npos)
      << what;
}

}  // namespace
}  // namespace mvemcal
