// The dyno-log CSV reader with the bundled engine's defaults, then steady-state detection
// and the slots the log can feed, as `inspect` runs them.
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/log_uses.h"
#include "data/dynolog/steady_state.h"
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const mvemcal::EngineSpec engine =
      mvemcal::LoadEngineSpec(MVEMCAL_SOURCE_DIR "/datasets/reference-engine/engine.json");
  const std::string& path = mvemcal::fuzz::InputFile(data, size, ".csv");
  mvemcal::ReadOptions options;
  options.engine = &engine;
  // One read per input (the CSV library's 48 MB line buffer is slow to poison under ASan):
  // strict, or with --drop-invalid, by the input's length.
  // Strict, rows dropped, or every check relaxed (kept implausible values included).
  if (size % 3 == 1) options.relax.drop_invalid = true;
  if (size % 3 == 2) ParseRelaxations("all", &options.relax);
  try {
    const mvemcal::DynoLog log = mvemcal::ReadDynoLog(path, options);
    mvemcal::OperatingPoints(log, mvemcal::SteadyStateOptions{});
    mvemcal::LogUses(log);
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
