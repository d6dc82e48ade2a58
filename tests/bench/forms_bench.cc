// ns per evaluation of every built-in form, in double and under the ceres::Jet a fitter's
// AutoDiffCostFunction would use (sized to all parameters and inputs of the form), and of the
// map forms through the registry. Inputs are spread over each form's envelope so branches are
// exercised as in a fit.

#include <benchmark/benchmark.h>

#include <array>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "model/common/allocator.h"
#include "model/forms/all_forms.h"
#include "model/forms/registry.h"

namespace mvemcal {
namespace {

constexpr int kPoints = 64;

template <typename Form>
std::vector<std::array<double, std::max<size_t>(1, Form::kInputs.size())>> Points() {
  std::mt19937 rng(7);
  std::vector<std::array<double, std::max<size_t>(1, Form::kInputs.size())>> points(kPoints);
  for (auto& x : points) {
    for (size_t i = 0; i < Form::kInputs.size(); ++i) {
      x[i] = std::uniform_real_distribution<double>(Form::kInputs[i].lower,
                                                    Form::kInputs[i].upper)(rng);
    }
  }
  return points;
}

template <typename Form>
void BM_Double(benchmark::State& state) {
  const Constants c;
  std::array<double, std::max<size_t>(1, Form::kParams.size())> p{};
  for (size_t i = 0; i < Form::kParams.size(); ++i) p[i] = Form::kParams[i].value;
  const auto points = Points<Form>();
  std::array<double, Form::kOutputs.size()> y{};
  size_t k = 0;
  for (auto _ : state) {
    Form::Evaluate(c, p.data(), points[k].data(), y.data());
    benchmark::DoNotOptimize(y);
    k = (k + 1) % kPoints;
  }
  state.SetItemsProcessed(state.iterations());
}

template <typename Form>
void BM_Jet(benchmark::State& state) {
  constexpr int kP = static_cast<int>(Form::kParams.size());
  constexpr int kI = static_cast<int>(Form::kInputs.size());
  using J = ceres::Jet<double, std::max(1, kP + kI)>;
  const Constants c;
  std::array<J, std::max(1, kP)> p;
  for (int i = 0; i < kP; ++i) p[i] = J(Form::kParams[i].value, i);
  const auto points = Points<Form>();
  std::vector<std::array<J, std::max(1, kI)>> xs(kPoints);
  for (int k = 0; k < kPoints; ++k) {
    for (int i = 0; i < kI; ++i) xs[k][i] = J(points[k][i], kP + i);
  }
  std::array<J, Form::kOutputs.size()> y;
  size_t k = 0;
  for (auto _ : state) {
    Form::Evaluate(c, p.data(), xs[k].data(), y.data());
    benchmark::DoNotOptimize(y);
    k = (k + 1) % kPoints;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_RegistryDouble(benchmark::State& state, const FormInfo* f) {
  const Constants c;
  const std::vector<double> p = f->DefaultParams();
  std::vector<double> x(f->inputs.size()), y(f->outputs.size());
  std::mt19937 rng(7);
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = std::uniform_real_distribution<double>(f->inputs[i].lower, f->inputs[i].upper)(rng);
  }
  for (auto _ : state) {
    f->evaluate(c, p.data(), x.data(), y.data());
    benchmark::DoNotOptimize(y.data());
  }
}

void BM_RegistryJacobian(benchmark::State& state, const FormInfo* f) {
  const Constants c;
  const std::vector<double> p = f->DefaultParams();
  std::vector<double> x(f->inputs.size()), y(f->outputs.size());
  std::vector<double> dp(p.size() * y.size()), dx(x.size() * y.size());
  std::mt19937 rng(7);
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = std::uniform_real_distribution<double>(f->inputs[i].lower, f->inputs[i].upper)(rng);
  }
  for (auto _ : state) {
    f->evaluate_with_jacobian(c, p.data(), x.data(), y.data(), dp.data(), dx.data());
    benchmark::DoNotOptimize(dp.data());
  }
}

template <typename Tuple, size_t... I>
void RegisterAll(std::index_sequence<I...>) {
  (benchmark::RegisterBenchmark(
       (std::string("double/") + std::tuple_element_t<I, Tuple>::kId).c_str(),
       &BM_Double<std::tuple_element_t<I, Tuple>>),
   ...);
  (benchmark::RegisterBenchmark((std::string("jet/") + std::tuple_element_t<I, Tuple>::kId).c_str(),
                                &BM_Jet<std::tuple_element_t<I, Tuple>>),
   ...);
}

}  // namespace
}  // namespace mvemcal

int main(int argc, char** argv) {
  using namespace mvemcal;
  KeepFreedMemoryForReuse();  // as the command line runs (model/common/allocator.h)
  RegisterAll<BuiltinForms>(std::make_index_sequence<std::tuple_size_v<BuiltinForms>>());
  for (const FormInfo& f : FormRegistry()) {
    if (!f.is_map()) continue;
    benchmark::RegisterBenchmark(("double/" + f.id).c_str(), BM_RegistryDouble, &f);
    benchmark::RegisterBenchmark(("jet/" + f.id).c_str(), BM_RegistryJacobian, &f);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
