// Export of the bundled engine's committed parameter set (#16's limits: <= 0.5 s a format,
// <= 20 us an FMU co-simulation step of 1 ms):
// - BM_ExportDcm reads the set, builds the maps and curves from the simulator's model and
//   writes the DCM text (not the file);
// - BM_ExportFmu writes the whole FMU file (the description, the binary, the resources);
// - BM_FmuStep1ms calls fmi2DoStep of the FMU's binary, dlopen'ed as an importer does, for
//   1 ms steps of the chapter-6 loop: steady (the inputs held, 2000 rpm: the stepper's steps
//   grow long, and most communication steps interpolate); with the speed setpoint switched
//   between 2000 and 3000 rpm every 100 steps (each switch restarts the stepper, and the
//   steps after it follow the transient); and with the setpoint changed at every step (a
//   ramp of 2 rpm/s, as a master algorithm feeding another model's output does: every
//   communication step is a restart and at least one Rosenbrock step, the worst case).

#include <benchmark/benchmark.h>
#include <dlfcn.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "export/dcm.h"
#include "export/fmu/fmi2.h"
#include "export/fmu/fmu_archive.h"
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

const std::string kParams =
    std::string(MVEMCAL_SOURCE_DIR) + "/reports/reference-engine/parameters.json";
const std::string kScratch = "/tmp/mvemcal_bench_fmu_" + std::to_string(::getpid());

void BM_ExportFmu(benchmark::State& state) {
  std::filesystem::create_directories(kScratch);
  for (auto _ : state) WriteFmu(kParams, "engine", MVEMCAL_FMU_BINARY, kScratch + "/e.fmu");
}
BENCHMARK(BM_ExportFmu)->Unit(benchmark::kMillisecond);

void BM_FmuStep1ms(benchmark::State& state) {
  const int64_t mode = state.range(0);
  std::filesystem::create_directories(kScratch + "/unpacked");
  const std::string guid =
      WriteFmu(kParams, "engine", MVEMCAL_FMU_BINARY, kScratch + "/step.fmu").guid;
  for (const auto& [name, bytes] : ReadZipEntries(kScratch + "/step.fmu")) {
    if (name.back() == '/') continue;
    const std::filesystem::path p = std::filesystem::path(kScratch) / "unpacked" / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
  }
  void* so = dlopen((kScratch + "/unpacked/binaries/linux64/engine.so").c_str(), RTLD_NOW);
  if (so == nullptr) {
    state.SkipWithError(dlerror());
    return;
  }
  auto instantiate = reinterpret_cast<decltype(&fmi2Instantiate)>(dlsym(so, "fmi2Instantiate"));
  auto enter = reinterpret_cast<decltype(&fmi2EnterInitializationMode)>(
      dlsym(so, "fmi2EnterInitializationMode"));
  auto exit = reinterpret_cast<decltype(&fmi2ExitInitializationMode)>(
      dlsym(so, "fmi2ExitInitializationMode"));
  auto set_real = reinterpret_cast<decltype(&fmi2SetReal)>(dlsym(so, "fmi2SetReal"));
  auto do_step = reinterpret_cast<decltype(&fmi2DoStep)>(dlsym(so, "fmi2DoStep"));
  auto free_instance = reinterpret_cast<decltype(&fmi2FreeInstance)>(dlsym(so, "fmi2FreeInstance"));
  const fmi2CallbackFunctions callbacks = {nullptr, nullptr, nullptr, nullptr, nullptr};
  fmi2Component c = instantiate("bench", fmi2CoSimulation, guid.c_str(),
                                ("file://" + kScratch + "/unpacked/resources").c_str(), &callbacks,
                                fmi2False, fmi2False);
  if (c == nullptr || enter(c) != fmi2OK || exit(c) != fmi2OK) {
    state.SkipWithError("the FMU did not initialise");
    return;
  }
  const fmi2ValueReference setpoint = 1;  // speed_setpoint
  double t = 0.0;
  size_t k = 0;
  for (auto _ : state) {
    if ((mode == 1 && k % 100 == 0) || mode == 2) {
      const double rpm =
          mode == 1 ? ((k / 100) % 2 == 0 ? 3000.0 : 2000.0) : 2000.0 + 2.0 * std::fmod(t, 500.0);
      const double w = rpm * 3.14159265358979323846 / 30.0;
      set_real(c, &setpoint, 1, &w);
    }
    if (do_step(c, t, 1e-3, fmi2True) != fmi2OK) {
      state.SkipWithError("fmi2DoStep failed");
      break;
    }
    t += 1e-3;
    ++k;
  }
  free_instance(c);
  dlclose(so);
}
BENCHMARK(BM_FmuStep1ms)->Arg(0)->Arg(1)->Arg(2)->ArgName("inputs")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mvemcal
