// Dyno-log ingestion against a bare fast-cpp-csv-parser read loop over the same generated
// 1,000,000-row, 8-column file (about 90 MB, written once to the temporary directory), and
// steady-state detection on it. tests/bench/numpy_loadtxt.py times numpy.loadtxt on the
// same file for comparison.
//
// BM_LoadVsBareReader times both in the same iteration and reports their ratio
// (mvemcal / bare): the issue asks for at most 1.3.

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-truncation"
#include <libfccp/csv.h>
#pragma GCC diagnostic pop

#include <matio.h>

#include "data/dynolog/dyno_log.h"
#include "data/dynolog/steady_state.h"
#include "data/synth/reference_engine.h"
#include "model/units/quantities.h"
#include "model/units/units.h"

namespace mvemcal {
namespace {

constexpr size_t kRows = 1000000;

// 100 Hz for 10000 s: holds of 10 s at changing speed and throttle, with noise (seed 1).
const std::string& BenchLog() {
  static const std::string path = [] {
    const std::string p =
        (std::filesystem::temp_directory_path() / "mvemcal_bench_1M_rows_v3.csv").string();
    if (std::filesystem::exists(p) && std::filesystem::file_size(p) > 80'000'000) return p;
    std::mt19937_64 rng(1);
    std::normal_distribution<double> noise(0.0, 1.0);
    std::FILE* f = std::fopen(p.c_str(), "wb");
    std::fputs("# generated for the dyno-log benchmark\n", f);
    std::fputs(
        "time[s],engine_speed[rpm],manifold_pressure[kPa],throttle_angle[deg],"
        "air_mass_flow[g/s],manifold_temperature[K],lambda[-],brake_torque[N*m]\n",
        f);
    for (size_t i = 0; i < kRows; ++i) {
      const double t = i * 0.01;
      const int hold = static_cast<int>(t / 10.0);
      const double speed = 1000.0 + 250.0 * (hold % 21);
      const double throttle = 10.0 + 7.0 * (hold % 11);
      const double pm = 20.0 + 0.8 * throttle;
      const double flow = 1e-3 * speed * pm / 40.0;
      std::fputs(
          fmt::format("{:.4f},{:.5f},{:.6f},{:.6f},{:.8f},{:.5f},{:.7f},{:.5f}\n", t,
                      speed + 5.0 * noise(rng), pm + 0.3 * noise(rng), throttle + 0.05 * noise(rng),
                      flow * (1.0 + 0.01 * noise(rng)), 305.0 + 0.3 * noise(rng),
                      1.0 + 0.005 * noise(rng), 100.0 + 0.4 * noise(rng))
              .c_str(),
          f);
    }
    std::fclose(f);
    return p;
  }();
  return path;
}

double BareReaderSeconds(const std::string& path) {
  const auto start = std::chrono::steady_clock::now();
  io::CSVReader<8, io::trim_chars<' ', '\t'>, io::double_quote_escape<',', '"'>,
                io::throw_on_overflow, io::single_line_comment<'#'>>
      in(path);
  in.read_header(io::ignore_extra_column, "time[s]", "engine_speed[rpm]", "manifold_pressure[kPa]",
                 "throttle_angle[deg]", "air_mass_flow[g/s]", "manifold_temperature[K]",
                 "lambda[-]", "brake_torque[N*m]");
  double a, b, c, d, e, f, g, h;
  double sum = 0.0;
  size_t rows = 0;
  while (in.read_row(a, b, c, d, e, f, g, h)) {
    sum += a + b + c + d + e + f + g + h;
    ++rows;
  }
  benchmark::DoNotOptimize(sum);
  if (rows != kRows) std::fprintf(stderr, "bare reader read %zu rows\n", rows);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

double MvemcalSeconds(const std::string& path, size_t* rows) {
  static const EngineSpec engine = synth::ReferenceEngineSpec();
  const auto start = std::chrono::steady_clock::now();
  ReadOptions options;
  options.engine = &engine;
  const DynoLog log = ReadDynoLog(path, options);
  *rows = log.rows();
  benchmark::DoNotOptimize(log.values.size());
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void BM_LoadVsBareReader(benchmark::State& state) {
  const std::string& path = BenchLog();
  double bare = 0.0, ours = 0.0;
  size_t rows = 0;
  for (auto _ : state) {
    bare += BareReaderSeconds(path);
    ours += MvemcalSeconds(path, &rows);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["bare_fccp_s"] = bare / n;
  state.counters["mvemcal_s"] = ours / n;
  state.counters["ratio"] = ours / bare;
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["MB"] = std::filesystem::file_size(path) / 1e6;
}
BENCHMARK(BM_LoadVsBareReader)->Iterations(3)->Unit(benchmark::kMillisecond);

// The same log as a level-5 .mat (one double vector per column, in the CSV's units, written
// once with libmatio from the CSV as read) and the column map that gives those units.
const std::string& BenchMat() {
  static const std::string path = [] {
    const std::string p =
        (std::filesystem::temp_directory_path() / "mvemcal_bench_1M_rows_v1.mat").string();
    if (std::filesystem::exists(p) && std::filesystem::file_size(p) > 60'000'000) return p;
    size_t rows = 0;
    MvemcalSeconds(BenchLog(), &rows);  // warm
    static const EngineSpec engine = synth::ReferenceEngineSpec();
    ReadOptions options;
    options.engine = &engine;
    const DynoLog log = ReadDynoLog(BenchLog(), options);
    mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT5);
    for (const LogColumn& c : log.columns) {
      if (c.defaulted || c.derived) continue;
      const Column& si = log.at(c.quantity);
      const Unit& unit = ParseUnit(c.unit, FindQuantity(c.quantity)->dimension, "bench");
      std::vector<double> v(si.size());
      for (size_t i = 0; i < si.size(); ++i) v[i] = unit.FromSi(si[i]);
      size_t dims[2] = {v.size(), 1};
      matvar_t* m =
          Mat_VarCreate(c.quantity.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, v.data(), 0);
      Mat_VarWrite(mat, m, MAT_COMPRESSION_NONE);
      Mat_VarFree(m);
    }
    Mat_Close(mat);
    return p;
  }();
  return path;
}

void BM_MatLoadVsBareReader(benchmark::State& state) {
  const std::string& mat_path = BenchMat();
  static const EngineSpec engine = synth::ReferenceEngineSpec();
  ReadOptions options;
  options.engine = &engine;
  options.column_map = {{"time", {"time", "s"}},
                        {"engine_speed", {"engine_speed", "rpm"}},
                        {"manifold_pressure", {"manifold_pressure", "kPa"}},
                        {"throttle_angle", {"throttle_angle", "deg"}},
                        {"air_mass_flow", {"air_mass_flow", "g/s"}},
                        {"manifold_temperature", {"manifold_temperature", "K"}},
                        {"lambda", {"lambda", "-"}},
                        {"brake_torque", {"brake_torque", "N*m"}}};
  double bare = 0.0, ours = 0.0;
  size_t rows = 0;
  for (auto _ : state) {
    bare += BareReaderSeconds(BenchLog());
    const auto start = std::chrono::steady_clock::now();
    const DynoLog log = ReadDynoLog(mat_path, options);
    rows = log.rows();
    ours += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["bare_fccp_csv_s"] = bare / n;
  state.counters["mvemcal_mat_s"] = ours / n;
  state.counters["ratio"] = ours / bare;
  state.counters["rows"] = static_cast<double>(rows);
}
BENCHMARK(BM_MatLoadVsBareReader)->Iterations(3)->Unit(benchmark::kMillisecond);

// A .mat log of state.range(0) variables of 100 rows (level 5, or 7.3 read in the child
// process), one of them mapped: the reader's cost per variable is to stay flat from 200
// variables to 2000 (each read once, in file order).
template <mat_ft kVersion>
void BM_ReadMatLog(benchmark::State& state) {
  const auto variables = static_cast<int>(state.range(0));
  const std::string path = (std::filesystem::temp_directory_path() /
                            fmt::format("mvemcal_bench_{}_variables_v{}.mat", variables,
                                        kVersion == MAT_FT_MAT5 ? 5 : 73))
                               .string();
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, kVersion);
  std::vector<double> v(100, 3000.0);
  size_t dims[2] = {v.size(), 1};
  for (int k = 0; k < variables; ++k) {
    matvar_t* m = Mat_VarCreate(fmt::format("v{:04d}", k).c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2,
                                dims, v.data(), 0);
    Mat_VarWrite(mat, m, MAT_COMPRESSION_NONE);
    Mat_VarFree(m);
  }
  Mat_Close(mat);
  ReadOptions options;
  options.column_map = {{"engine_speed", {fmt::format("v{:04d}", variables - 1), "rpm"}}};
  for (auto _ : state) benchmark::DoNotOptimize(ReadDynoLog(path, options).rows());
  state.counters["per_variable"] = benchmark::Counter(
      variables, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  std::filesystem::remove(path);
}
BENCHMARK_TEMPLATE(BM_ReadMatLog, MAT_FT_MAT5)
    ->Arg(200)
    ->Arg(2000)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_ReadMatLog, MAT_FT_MAT73)
    ->Arg(200)
    ->Arg(2000)
    ->UseRealTime()  // the child's time is not this process's CPU time
    ->Unit(benchmark::kMillisecond);

void BM_LoadOnly(benchmark::State& state) {
  size_t rows = 0;
  for (auto _ : state) MvemcalSeconds(BenchLog(), &rows);
  state.counters["rows"] = static_cast<double>(rows);
}
BENCHMARK(BM_LoadOnly)->Iterations(3)->Unit(benchmark::kMillisecond);

void BM_BareOnly(benchmark::State& state) {
  for (auto _ : state) BareReaderSeconds(BenchLog());
}
BENCHMARK(BM_BareOnly)->Iterations(3)->Unit(benchmark::kMillisecond);

void BM_SteadyWindows(benchmark::State& state) {
  static const EngineSpec engine = synth::ReferenceEngineSpec();
  ReadOptions options;
  options.engine = &engine;
  static const DynoLog log = ReadDynoLog(BenchLog(), options);
  size_t windows = 0;
  for (auto _ : state) {
    windows = FindSteadyWindows(log, SteadyStateOptions{}).size();
    benchmark::DoNotOptimize(windows);
  }
  state.counters["windows"] = static_cast<double>(windows);
  state.counters["rows"] = static_cast<double>(log.rows());
}
BENCHMARK(BM_SteadyWindows)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mvemcal
