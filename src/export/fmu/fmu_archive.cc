#include "export/fmu/fmu_archive.h"

#include <fmt/format.h>
#include <zip.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "export/fmu/fmu_description.h"
#include "export/fmu/fmu_model.h"
#include "fitters/core/fit_result.h"
#include "model/common/atomic_file.h"
#include "model/common/error.h"
#include "model/common/read_file.h"
#include "model/params/parameter_set.h"
#include "mvemcal/version.h"

namespace mvemcal {
namespace {

// The parameter set and the FMU binary: regular files under the cap of a log's size.
std::string ReadBytes(const std::string& path, const char* what) {
  return ReadInputFile(path, what, kMaxLogFileBytes);
}

bool IsIdentifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

struct SourceFree {
  void operator()(zip_source_t* s) const { zip_source_free(s); }
};

// The bytes of a zip archive of `entries` (and the FMU's directories), built in memory.
std::string ZipArchive(const std::string& out, const std::map<std::string, std::string>& entries) {
  auto fail = [&](const std::string& what, const std::string& why) {
    throw InputError(out, 0, 0, fmt::format("cannot write the FMU ({}): {}", what, why));
  };
  zip_error_t error;
  zip_error_init(&error);
  const std::unique_ptr<zip_source_t, SourceFree> memory(
      zip_source_buffer_create(nullptr, 0, 0, &error));
  if (memory == nullptr) fail("memory", zip_error_strerror(&error));
  zip_source_keep(memory.get());  // zip_close writes into it; it stays ours
  zip_t* zip = zip_open_from_source(memory.get(), ZIP_TRUNCATE, &error);
  if (zip == nullptr) {
    zip_source_free(memory.get());  // the reference zip_open_from_source did not take
    fail("opening", zip_error_strerror(&error));
  }
  auto fail_zip = [&](const std::string& what) {
    const std::string why = zip_strerror(zip);
    zip_discard(zip);
    fail(what, why);
  };
  for (const char* dir : {"binaries/", "binaries/linux64/", "resources/"}) {
    if (zip_dir_add(zip, dir, ZIP_FL_ENC_UTF_8) < 0) fail_zip(dir);
  }
  for (const auto& [name, bytes] : entries) {
    zip_source_t* source = zip_source_buffer(zip, bytes.data(), bytes.size(), 0);
    if (source == nullptr) fail_zip(name);
    if (zip_file_add(zip, name.c_str(), source, ZIP_FL_ENC_UTF_8) < 0) {
      zip_source_free(source);
      fail_zip(name);
    }
  }
  if (zip_close(zip) != 0) fail_zip("closing");  // the entries' bytes are read here
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_source_stat(memory.get(), &st) != 0 || zip_source_open(memory.get()) != 0) {
    fail("reading back", zip_error_strerror(zip_source_error(memory.get())));
  }
  std::string bytes(static_cast<size_t>(st.size), '\0');
  const zip_int64_t n = zip_source_read(memory.get(), bytes.data(), st.size);
  zip_source_close(memory.get());
  if (n != static_cast<zip_int64_t>(st.size)) fail("reading back", "short read");
  zip_error_fini(&error);
  return bytes;
}

}  // namespace

std::string FmuIdentifierOf(const std::string& name) {
  std::string out;
  for (char c : name) {
    const bool ok =
        std::isalnum(static_cast<unsigned char>(c)) != 0 && static_cast<unsigned char>(c) < 0x80;
    out += ok ? c : '_';
  }
  if (out.empty() || std::isdigit(static_cast<unsigned char>(out[0]))) out = "mvem_" + out;
  return out;
}

FmuSummary WriteFmu(const std::string& params_path, const std::string& model_identifier,
                    const std::string& binary, const std::string& out) {
  if (!IsIdentifier(model_identifier)) {
    throw InputError(fmt::format(
        "--name: '{}' is not a model identifier (letters, digits and '_', not starting with a "
        "digit): it names the FMU's binary and its C functions' library",
        model_identifier));
  }
  const std::string params_text = ReadBytes(params_path, "parameter set");
  const ParameterSet set = LoadParameterSet(params_path);
  const FmuLayout layout = FmuLayoutOf(set);
  FmuModel check(set);  // the model the binary will build: refused here, not in the importer
  (void)check;

  const std::string hash =
      Sha256OfBytes(fmt::format("mvemcal-fmu\n{}\n{}\n", model_identifier, kVersion) + params_text);
  const std::string guid = fmt::format("{{{}-{}-{}-{}-{}}}", hash.substr(0, 8), hash.substr(8, 4),
                                       hash.substr(12, 4), hash.substr(16, 4), hash.substr(20, 12));
  const std::string generator = fmt::format("mvemcal {}", kVersion);
  std::map<std::string, std::string> entries;
  entries["modelDescription.xml"] =
      FmuModelDescription(set, layout, model_identifier, guid, generator);
  entries["binaries/linux64/" + model_identifier + ".so"] = ReadBytes(binary, "FMU binary");
  entries["resources/parameters.json"] = params_text;
  entries["resources/mvemcal-fmu.json"] =
      nlohmann::json{{"guid", guid},
                     {"generated_by", generator},
                     {"parameters", std::filesystem::path(params_path).filename().string()}}
          .dump(2) +
      "\n";

  // Zipped in memory and written as one file (atomic_file.h: synced, renamed into place, no
  // temporaries of libzip's own beside it).
  WriteFileAtomically(out, ZipArchive(out, entries));
  return {guid, layout.reals.size() + layout.booleans.size(), layout.states.size()};
}

std::map<std::string, std::string> ReadZipEntries(const std::string& path) {
  int error = 0;
  zip_t* zip = zip_open(path.c_str(), ZIP_RDONLY, &error);
  if (zip == nullptr) {
    zip_error_t e;
    zip_error_init_with_code(&e, error);
    const std::string why = zip_error_strerror(&e);
    zip_error_fini(&e);
    throw InputError(path, 0, 0, "cannot read the zip: " + why);
  }
  std::unique_ptr<zip_t, decltype(&zip_discard)> guard(zip, zip_discard);
  std::map<std::string, std::string> out;
  const zip_int64_t n = zip_get_num_entries(zip, 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    if (zip_stat_index(zip, static_cast<zip_uint64_t>(i), 0, &st) != 0) continue;
    std::string bytes(static_cast<size_t>(st.size), '\0');
    zip_file_t* f = zip_fopen_index(zip, static_cast<zip_uint64_t>(i), 0);
    if (f == nullptr) throw InputError(path, 0, 0, fmt::format("cannot read entry {}", st.name));
    const zip_int64_t got = zip_fread(f, bytes.data(), bytes.size());
    zip_fclose(f);
    if (got != static_cast<zip_int64_t>(bytes.size())) {
      throw InputError(path, 0, 0, fmt::format("entry {} is cut short", st.name));
    }
    out[st.name] = std::move(bytes);
  }
  return out;
}

}  // namespace mvemcal
