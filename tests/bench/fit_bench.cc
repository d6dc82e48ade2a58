// The throttle fit of the figure: cos^3 g x Crossley-Cook f, N = 1e3, 1e4, 1e5
// synthetic points (1 % noise, std::mt19937 seed 7), through the QR fast path (with all
// statistics) and, for comparison in the same process, through the general iterative path
// (Ceres LM on batched residual blocks, autodiff through the forms).

#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include "data/dynolog/dyno_log.h"
#include "fitters/custom/custom_fit.h"
#include "fitters/select/calibrate.h"
#include "fitters/select/candidates.h"
#include "fitters/select/compare.h"
#include "fitters/slots/form_fit.h"
#include "fitters/slots/throttle_fit.h"
#include "model/engine/engine_spec.h"
#include "model/forms/registry.h"

namespace mvemcal {
namespace {

ThrottlePoints Points(size_t n) {
  const Constants c;
  const FormInfo* g = FindForm("g.cos3");
  const FormInfo* f = FindForm("f.crossley_cook");
  const std::vector<double> truth = {1.0, -1.3, 0.4, -0.1};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::uniform_real_distribution<double> angle(c.closed_angle, c.open_angle);
  std::uniform_real_distribution<double> pr(0.1, 0.97);
  ThrottlePoints p;
  for (size_t i = 0; i < n; ++i) {
    const double a = angle(rng), r = pr(rng);
    p.angle.push_back(a);
    p.pressure_ratio.push_back(r);
    p.ambient_factor.push_back(1.0);
    p.flow.push_back(0.128 * g->Evaluate1(c, truth, {a}) * f->Evaluate1(c, {}, {r}) *
                     (1.0 + noise(rng)));
  }
  return p;
}

void BM_ThrottleFitFast(benchmark::State& state) {
  const ThrottlePoints points = Points(static_cast<size_t>(state.range(0)));
  double m = 0.0;
  for (auto _ : state) {
    m = FitThrottle(points, Constants{}, {}).params[0].value;
    benchmark::DoNotOptimize(m);
  }
  state.counters["M_thr"] = m;
}
BENCHMARK(BM_ThrottleFitFast)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

// The per-point diagnostics (leverage, studentized residuals, Cook's distance; a second
// pass over the points in the streamed solve): arg 2 = 1 with them (the default), 0 without,
// the baseline in the same process. Arg 3 = 1: the default fit, the cut chosen by
// cross-validation (whose fold fits carry no diagnostics); 0: at a given cut, the streamed
// solve alone.
void BM_ThrottleFitFastDiagnostics(benchmark::State& state) {
  const ThrottlePoints points = Points(static_cast<size_t>(state.range(0)));
  ThrottleFitOptions o;
  if (state.range(2) == 0) o.max_pressure_ratio = 0.98;
  o.point_diagnostics = state.range(1) == 1;
  double m = 0.0;
  for (auto _ : state) {
    m = FitThrottle(points, Constants{}, o).params[0].value;
    benchmark::DoNotOptimize(m);
  }
  state.counters["M_thr"] = m;
}
BENCHMARK(BM_ThrottleFitFastDiagnostics)
    ->Args({100000, 1, 1})
    ->Args({100000, 0, 1})
    ->Args({100000, 1, 0})
    ->Args({100000, 0, 0})
    ->Unit(benchmark::kMillisecond);

void BM_ThrottleFitIterative(benchmark::State& state) {
  const ThrottlePoints points = Points(static_cast<size_t>(state.range(0)));
  ThrottleFitOptions o;
  o.max_pressure_ratio = 0.98;  // fixed: the fit alone, not the cut's choice
  o.fast_path = false;
  double m = 0.0;
  for (auto _ : state) {
    m = FitThrottle(points, Constants{}, o).params[0].value;
    benchmark::DoNotOptimize(m);
  }
  state.counters["M_thr"] = m;
}
BENCHMARK(BM_ThrottleFitIterative)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);

// A separable fit: cos^3 g x Cho-Hedrick f (k free) on the same points. Arg 2 = 1: variable
// projection over k, then the joint polish (the default); 0: the joint Ceres fit alone, the
// baseline in the same process.
void BM_ThrottleFitSeparable(benchmark::State& state) {
  const ThrottlePoints points = Points(static_cast<size_t>(state.range(0)));
  ThrottleFitOptions o;
  o.max_pressure_ratio = 0.98;  // fixed: the fit alone, not the cut's choice
  o.f_form = "f.cho_hedrick";
  o.fast_path = state.range(1) == 1;
  double m = 0.0;
  for (auto _ : state) {
    m = FitThrottle(points, Constants{}, o).params[0].value;
    benchmark::DoNotOptimize(m);
  }
  state.counters["M_thr"] = m;
}
BENCHMARK(BM_ThrottleFitSeparable)
    ->Args({1000, 1})
    ->Args({1000, 0})
    ->Args({10000, 1})
    ->Args({10000, 0})
    ->Unit(benchmark::kMillisecond);

// The Hendricks thermal model (22 parameters) with the Hendricks losses on the bundled speed x
// load map's 78 steady points (the second figure).
void BM_HendricksThermalOnBundledMap(benchmark::State& state) {
  static const EngineSpec engine =
      LoadEngineSpec(std::string(MVEMCAL_SOURCE_DIR) + "/datasets/reference-engine/engine.json");
  ReadOptions read;
  read.engine = &engine;
  static const std::vector<OperatingPoint> points = OperatingPoints(
      ReadDynoLog(std::string(MVEMCAL_SOURCE_DIR) + "/datasets/reference-engine/speed_load_map.csv",
                  read),
      {});
  SlotFitRequest r;
  r.slot = "thermal";
  r.form = "eta_i.hendricks";
  double rmse = 0.0;
  for (auto _ : state) {
    rmse = FitSlot(points, engine, r).stats.rmse;
    benchmark::DoNotOptimize(rmse);
  }
  state.counters["rmse_W"] = rmse;
  state.counters["points"] = static_cast<double>(points.size());
}
BENCHMARK(BM_HendricksThermalOnBundledMap)->Unit(benchmark::kMillisecond);

// `mvemcal compare throttle` on the bundled sweep: every g x f pair and the physical forms,
// each fitted on all points, on 5 folds and on the interior of the angle range (the issue's
// figure: under a second). Arg = worker threads.
void BM_CompareThrottleBundled(benchmark::State& state) {
  static const EngineSpec engine =
      LoadEngineSpec(std::string(MVEMCAL_SOURCE_DIR) + "/datasets/reference-engine/engine.json");
  ReadOptions read;
  read.engine = &engine;
  static const DynoLog log = ReadDynoLog(
      std::string(MVEMCAL_SOURCE_DIR) + "/datasets/reference-engine/throttle_sweep.csv", read);
  const ComparisonProblem problem =
      ProblemFromLogs("throttle", {log}, engine, {}, ThrottleFitOptions{});
  CompareOptions options;
  options.threads = static_cast<int>(state.range(0));
  size_t ranked = 0;
  for (auto _ : state) {
    ranked = Compare(problem, options).ranked.size();
    benchmark::DoNotOptimize(ranked);
  }
  state.counters["candidates"] = static_cast<double>(problem.candidates.size());
  state.counters["ranked"] = static_cast<double>(ranked);
}
BENCHMARK(BM_CompareThrottleBundled)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The estimation of `mvemcal run` (and `fit all`) on the bundled campaign: every slot
// compared with 5-fold cross-validation, the picks refitted, the spark map and the dynamics
// (the run's budget is 2 s with its validation and report; this is most of it). Its steady
// points found once, outside the loop, as the run finds them before calibrating.
void BM_CalibrateBundled(benchmark::State& state) {
  static const Campaign campaign =
      BuildCampaign(LoadDataset(std::string(MVEMCAL_SOURCE_DIR) + "/datasets/reference-engine"));
  size_t fits = 0;
  for (auto _ : state) {
    fits = Calibrate(campaign, CalibrationOptions{}).fits.size();
    benchmark::DoNotOptimize(fits);
  }
  state.counters["fits"] = static_cast<double>(fits);
}
BENCHMARK(BM_CalibrateBundled)->Unit(benchmark::kMillisecond)->Iterations(3);

// --multistart N on a six-point fit (the adversarial review's: 400 starts took over 60 s with
// NLopt's MLSL, ~N^3): the cost must grow linearly in N, about 200 evaluations a start.
void BM_MultistartCustomFit(benchmark::State& state) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "mvemcal_bench_multistart.csv").string();
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("y,x\n1.1,1\n1.9,2\n2.4,3\n2.8,4\n3.0,5\n3.2,6\n", f);
    std::fclose(f);
  }
  CustomFitRequest request;
  request.data = path;
  request.expression = "y = b1*(1-exp(-b2*x))";
  request.start = {{"b1", 1.0}, {"b2", 1.0}};
  request.bounds = {{"b1", {0.0, 10.0}}, {"b2", {0.0, 5.0}}};
  request.options.multistart = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(FitCustom(request));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_MultistartCustomFit)->Arg(10)->Arg(40)->Unit(benchmark::kMillisecond)->Complexity();

}  // namespace
}  // namespace mvemcal
