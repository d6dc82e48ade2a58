// The MATLAB 7.3 (HDF5) reader: libmatio in a child process per input (slow, a fork each),
// under limits below libFuzzer's 10 s timeout. Whatever HDF5 does with the input, this
// process sees columns or an InputError.
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/mat73_reader.h"
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mvemcal::fuzz::InputFile(data, size, ".mat");
  mvemcal::dynolog::ChildLimits limits = mvemcal::dynolog::Mat73Limits();
  limits.cpu_seconds = 3;
  limits.wall_seconds = 5;
  mvemcal::ReadOptions options;
  options.column_map = {{"engine_speed", {"EngSpd", "rpm"}}};
  try {
    const mvemcal::dynolog::MatColumns c = mvemcal::dynolog::ReadMat73(path, limits);
    mvemcal::LogFromColumns(path, c.columns, options);
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
