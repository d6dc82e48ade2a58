// The manifold volume from throttle steps: recovery from a synthetic log simulated with a
// known volume (6 L) and 0.2 kPa noise (Random seed 31), and the bundled throttle-step log
// against its truth (4 L, datasets/reference-engine/truth.json) with the fitted sub-models.

#include "fitters/dynamic/manifold_fit.h"

#include <gtest/gtest.h>

#include "dynolog/dataset.h"
#include "fitters/slots/fit_all.h"
#include "synth/reference_engine.h"

namespace mvemcal {
namespace {

const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

TEST(ManifoldFit, RecoversAKnownVolumeAndTheBundledTruth) {
  const Dataset d = LoadDataset(kDataset);
  const nlohmann::json set = FitAll(d).parameter_set;
  const Mvem model = Mvem::FromPartialParameterSet(ParseParameterSet(set, "fit all"));
  // The bundled log's fit is in the parameter set: within 5 % of the truth.
  const double bundled = set["slots"]["manifold"]["parameters"][0]["value"].get<double>();
  EXPECT_NEAR(bundled, 0.004, 0.05 * 0.004);

  // A synthetic log: the bundled steps' angle and speed, Pm simulated with 6 L plus noise.
  DynoLog log = d.LogsFor("manifold").front();
  log.path = "synthetic";
  const std::vector<double> pm = SimulateManifoldPressure(log, model, 0.006);
  synth::Random rng(31);
  Column& column = log.values.at("manifold_pressure");
  for (size_t i = 0; i < pm.size(); ++i) column[i] = pm[i] + 200.0 * rng.Normal();
  const FitResult fit = FitManifoldVolume(log, model);
  const ParameterEstimate& v = fit.param("manifold_volume");
  EXPECT_NEAR(v.value, 0.006, 3.0 * v.std_error);
  EXPECT_LT(v.ci_low, 0.006);
  EXPECT_GT(v.ci_high, 0.006);
  EXPECT_NEAR(fit.stats.rmse, 0.2, 0.02);  // kPa: the noise
}

}  // namespace
}  // namespace mvemcal

namespace mvemcal {
namespace {

// The crankshaft inertia from the bundled load steps against its truth (0.2 kg m^2).
TEST(CrankshaftFit, RecoversTheBundledInertia) {
  const Dataset d = LoadDataset(kDataset);
  const FitResult fit = FitCrankshaftInertia(d.LogsFor("rotational").front());
  const ParameterEstimate& i = fit.param("inertia");
  EXPECT_NEAR(i.value, 0.2, 0.01);
  EXPECT_LT(i.ci_low, 0.2);
  EXPECT_GT(i.ci_high, 0.2);
  EXPECT_LT(std::abs(fit.param("torque_bias").value), 0.5);
}

}  // namespace
}  // namespace mvemcal
