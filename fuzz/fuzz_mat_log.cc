// The level-5 .mat reader (in this process: the 7.3 reader's child has its own target),
// then the log's checks, with the bundled engine's defaults and a column map naming a
// top-level variable and a struct field.
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/mat_log.h"
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // A header saying 7.3 (in either byte order) would fork a child per input: those are
  // fuzz_mat73_log's.
  if (size >= 128 && data[124] + data[125] == 2 && (data[124] == 0 || data[125] == 0)) return 0;
  static const mvemcal::EngineSpec engine =
      mvemcal::LoadEngineSpec(MVEMCAL_SOURCE_DIR "/datasets/reference-engine/engine.json");
  const std::string& path = mvemcal::fuzz::InputFile(data, size, ".mat");
  mvemcal::ReadOptions options;
  options.engine = &engine;
  options.column_map = {{"engine_speed", {"EngSpd", "rpm"}},
                        {"manifold_pressure", {"Data.MAP", "kPa"}}};
  if (size % 2 == 1) options.relax.drop_invalid = true;
  try {
    mvemcal::ReadMatLog(path, options);
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
