// engine.json, and the same text read as a separate column map.
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = mvemcal::fuzz::Text(data, size);
  try {
    const mvemcal::EngineSpec engine = mvemcal::ParseEngineSpec(text, "engine.json");
    mvemcal::ParseEngineSpec(mvemcal::EngineSpecToJson(engine).dump(), "round-trip");
  } catch (const mvemcal::InputError&) {
  }
  try {
    mvemcal::ParseColumnMap(text, "columns.json");
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
