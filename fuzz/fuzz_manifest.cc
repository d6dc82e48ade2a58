// A dataset's manifest.json (`run DIR`, `fit all --dataset DIR`), in a directory of its own
// that holds an engine.json and one small log, so that a manifest naming them is read as far
// as the logs; paths that lead out of the directory must be refused, never followed.
#include <filesystem>
#include <fstream>
#include <string>

#include "data/dynolog/dataset.h"
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"

namespace {

namespace fs = std::filesystem;

// The dataset directory: the bundled engine.json and the first rows of its throttle sweep.
const fs::path& DatasetDirectory() {
  static const fs::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    const fs::path d = fs::path(tmp != nullptr ? tmp : "/tmp") /
                       ("mvemcal-fuzz-manifest-" + std::to_string(::getpid()));
    const fs::path bundled = fs::path(MVEMCAL_SOURCE_DIR) / "datasets" / "reference-engine";
    fs::create_directories(d);
    fs::copy_file(bundled / "engine.json", d / "engine.json",
                  fs::copy_options::overwrite_existing);
    std::ifstream sweep(bundled / "throttle_sweep.csv");
    std::ofstream head(d / "sweep.csv");
    std::string line;
    for (int i = 0; i < 12 && std::getline(sweep, line); ++i) head << line << '\n';
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fs::path& dir = DatasetDirectory();
  {
    std::ofstream manifest(dir / "manifest.json", std::ios::binary | std::ios::trunc);
    manifest.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    mvemcal::LoadDataset(dir.string());
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
