// Export of the bundled engine's committed parameter set (#16's limit: <= 0.5 s a format):
// BM_ExportDcm reads the set, builds the maps and curves from the simulator's model and
// writes the DCM text (not the file).

#include <benchmark/benchmark.h>

#include <string>

#include "export/dcm.h"
#include "model/params/parameter_set.h"

namespace mvemcal {
namespace {

void BM_ExportDcm(benchmark::State& state) {
  const std::string path =
      std::string(MVEMCAL_SOURCE_DIR) + "/reports/reference-engine/parameters.json";
  size_t bytes = 0;
  for (auto _ : state) {
    const ParameterSet set = LoadParameterSet(path);
    const std::string text = WriteDcm(DcmOfParameterSet(set, DcmGrid::kData), {});
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_ExportDcm)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mvemcal
