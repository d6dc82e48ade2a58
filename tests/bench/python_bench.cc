// #16's limit: a Python `mvemcal.fit` has <= 10 % overhead over the C++ call at 1e5 points.
// One process: the interpreter is embedded here (pybind11/embed.h) and imports the module
// from <build>/python, so both run on the same machine state; compare within one run.
// - BM_FitThrottle1e5/cpp: what mvemcal.fit('throttle', columns, engine) does in C++:
//   LogFromColumns of the SI columns, ThrottlePointsFromLogs, FitThrottle, ToJson.
// - BM_FitThrottle1e5/python: mvemcal.fit on a dict of numpy arrays of the same columns
//   (their conversion, the same calls, the result object).
// The points: a uniform draw (std::mt19937_64, seed 20261220) of angle (8-80 deg) and Pm/P0
// (0.15-0.85) at the bundled engine's ambient, the flow of M_thr (1 - cos phi) f(Pm/P0) with
// Crossley-Cook's f and 1 % Gaussian noise.

#include <benchmark/benchmark.h>
#include <pybind11/embed.h>
#include <pybind11/numpy.h>

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "fitters/core/fit_result.h"
#include "fitters/slots/throttle_fit.h"
#include "model/engine/engine_spec.h"

namespace py = pybind11;

namespace mvemcal {
namespace {

const std::string kEngine =
    std::string(MVEMCAL_SOURCE_DIR) + "/datasets/reference-engine/engine.json";

struct Points {
  std::map<std::string, std::vector<double>> columns;  // SI, by quantity
};

const Points& Data() {
  static const Points points = [] {
    const EngineSpec engine = LoadEngineSpec(kEngine);
    Points p;
    std::mt19937_64 rng(20261220);
    std::uniform_real_distribution<double> angle(8.0, 80.0), ratio(0.15, 0.85);
    std::normal_distribution<double> noise(0.0, 0.01);
    const size_t n = 100000;
    for (size_t i = 0; i < n; ++i) {
      const double phi = angle(rng) * 3.14159265358979323846 / 180.0;
      const double r = ratio(rng);
      const double f = std::sqrt(std::max(0.0, 1.0 - std::pow((r - 0.4) / 0.6, 2)));
      const double flow = 0.12 * (1.0 - std::cos(phi)) * (r < 0.4 ? 1.0 : f);
      p.columns["throttle_angle"].push_back(phi);
      p.columns["manifold_pressure"].push_back(r * engine.ambient_pressure);
      p.columns["air_mass_flow"].push_back(flow * (1.0 + noise(rng)));
    }
    return p;
  }();
  return points;
}

void BM_FitThrottle1e5Cpp(benchmark::State& state) {
  const EngineSpec engine = LoadEngineSpec(kEngine);
  const Points& data = Data();
  const ThrottleFitOptions options = ThrottleFitOptionsOf("g.cos3*f.crossley_cook", "form");
  for (auto _ : state) {
    ReadOptions read;
    read.engine = &engine;
    read.required = {"throttle_angle", "manifold_pressure", "air_mass_flow"};
    const std::vector<NamedColumn> columns = {
        {"throttle_angle[rad]", data.columns.at("throttle_angle")},
        {"manifold_pressure[Pa]", data.columns.at("manifold_pressure")},
        {"air_mass_flow[kg/s]", data.columns.at("air_mass_flow")}};
    const std::vector<DynoLog> logs = {LogFromColumns("<data>", columns, read)};
    const ThrottlePoints points =
        ThrottlePointsFromLogs(logs, engine.ambient_pressure, engine.ambient_temperature, {});
    const FitResult fit = FitThrottle(points, engine.FormConstants(), options);
    benchmark::DoNotOptimize(ToJson(fit).size());
  }
}
BENCHMARK(BM_FitThrottle1e5Cpp)->Name("BM_FitThrottle1e5/cpp")->Unit(benchmark::kMillisecond);

void BM_FitThrottle1e5Python(benchmark::State& state) {
  static py::scoped_interpreter interpreter;
  py::module_::import("sys").attr("path").attr("insert")(0, MVEMCAL_PYTHON_DIR);
  py::module_ mvemcal;
  try {
    mvemcal = py::module_::import("mvemcal");
  } catch (const py::error_already_set& e) {
    state.SkipWithError(e.what());
    return;
  }
  py::dict columns;
  for (const auto& [name, values] : Data().columns) {
    columns[py::str(name)] =
        py::array_t<double>(static_cast<py::ssize_t>(values.size()), values.data());
  }
  py::object fit = mvemcal.attr("fit");
  for (auto _ : state) {
    py::object result = fit("throttle", columns, kEngine, "g.cos3*f.crossley_cook");
    benchmark::DoNotOptimize(result.ptr());
  }
}
BENCHMARK(BM_FitThrottle1e5Python)->Name("BM_FitThrottle1e5/python")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mvemcal
