// A scenario file (`simulate --scenario`), with its cases.
#include "data/scenario/scenario_file.h"
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mvemcal::fuzz::InputFile(data, size, ".json");
  try {
    mvemcal::LoadScenarios(path);
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
