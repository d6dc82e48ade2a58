// The bundled campaign is what the generator writes: regenerating it with its seed
// reproduces every committed file byte for byte, and the truth model behaves physically
// (flows balance at the steady manifold pressure, the throttle saturates, eta_v has its ripple).

#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "common/test_util.h"
#include "data/synth/reference_engine.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;
const std::string kDataset = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";

TEST(ReferenceCampaign, RegeneratesByteForByte) {
  const std::string out = ::testing::TempDir() + "/regenerated-reference-engine";
  fs::remove_all(out);
  synth::WriteReferenceCampaign(out, 20261214);
  std::set<std::string> generated;
  for (const auto& entry : fs::directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    generated.insert(name);
    ASSERT_TRUE(fs::exists(kDataset + "/" + name)) << name << " is generated but not committed";
    EXPECT_TRUE(mvemcal::testing::ReadFile(entry.path().string()) ==
                mvemcal::testing::ReadFile(kDataset + "/" + name))
        << name << " differs from the committed file: rerun mvemcal generate-dataset";
  }
  for (const auto& entry : fs::directory_iterator(kDataset)) {
    EXPECT_EQ(generated.count(entry.path().filename().string()), 1u)
        << entry.path() << " is committed but not generated";
  }
  fs::remove_all(out);
}

TEST(BoostedCampaign, RegeneratesByteForByteAndItsTruthIsBoosted) {
  const std::string committed = std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/boosted-engine";
  const std::string out = ::testing::TempDir() + "/regenerated-boosted-engine";
  fs::remove_all(out);
  synth::WriteBoostedCampaign(out, 20261217);
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(out)) {
    const std::string name = entry.path().filename().string();
    ++files;
    ASSERT_TRUE(fs::exists(committed + "/" + name)) << name << " is generated but not committed";
    EXPECT_TRUE(mvemcal::testing::ReadFile(entry.path().string()) ==
                mvemcal::testing::ReadFile(committed + "/" + name))
        << name << " differs: rerun mvemcal generate-dataset --engine boosted";
  }
  EXPECT_EQ(static_cast<size_t>(std::distance(fs::directory_iterator(committed),
                                              fs::directory_iterator())),
            files);
  fs::remove_all(out);
  // The truth: ambient upstream below the boost onset, up to P0 + 150 kPa wide open once
  // spooled, and the steady map reaching 240 kPa with the throttle passing what the engine
  // takes from the boosted inlet.
  const synth::TruthModel t = synth::BoostedTruth();
  const EngineSpec& e = t.engine;
  const double rpm = 3.14159265358979323846 / 30.0;
  EXPECT_DOUBLE_EQ(t.InletPressure(e.throttle.closed_angle, 3000 * rpm), e.ambient_pressure);
  EXPECT_NEAR(t.InletPressure(e.throttle.open_angle, 6000 * rpm), e.ambient_pressure + 150e3, 2e3);
  const double pm = t.SteadyManifoldPressure(e.throttle.open_angle, 5000 * rpm);
  EXPECT_GT(pm, 235e3);
  const double p_in = t.InletPressure(e.throttle.open_angle, 5000 * rpm);
  EXPECT_NEAR(t.ThrottleFlowFrom(e.throttle.open_angle, pm, p_in,
                                 t.InletTemperature(e.throttle.open_angle, 5000 * rpm)),
              t.EngineFlow(5000 * rpm, pm), 1e-6);
}

TEST(ReferenceCampaign, DatasetStaysSmall) {
  uintmax_t bytes = 0;
  for (const auto& entry : fs::directory_iterator(kDataset)) bytes += fs::file_size(entry.path());
  EXPECT_LT(bytes, 4u * 1024 * 1024);
}

TEST(ReferenceCampaign, TruthIsPhysical) {
  synth::TruthModel truth;
  truth.engine = synth::ReferenceEngineSpec();
  const double kRpm = 2.0 * 3.14159265358979323846 / 60.0;
  const double kDeg = 3.14159265358979323846 / 180.0;
  for (double rpm : {1000.0, 3000.0, 6000.0}) {
    for (double deg : {7.0, 20.0, 90.0}) {
      const double pm = truth.SteadyManifoldPressure(deg * kDeg, rpm * kRpm);
      EXPECT_GT(pm, 0.0);
      EXPECT_LT(pm, truth.engine.ambient_pressure);
      EXPECT_TRUE(mvemcal::testing::Near(truth.ThrottleFlow(deg * kDeg, pm),
                                         truth.EngineFlow(rpm * kRpm, pm), 1e-6));
    }
  }
  // The area saturates above arccos(a cos phi0) = 82.9 deg: between 85 and 90 deg the flow
  // changes only with the discharge coefficient.
  EXPECT_TRUE(mvemcal::testing::Near(
      truth.ThrottleFlow(90 * kDeg, 50e3) / truth.ThrottleFlow(85 * kDeg, 50e3),
      truth.DischargeCoefficient(90 * kDeg) / truth.DischargeCoefficient(85 * kDeg), 1e-12));
  // The ripple: eta_v is not monotone between 2 and 5 krpm at wide open.
  int sign_changes = 0;
  double previous_slope = 0.0;
  for (double rpm = 2000; rpm < 5000; rpm += 100) {
    const double slope = truth.VolumetricEfficiency((rpm + 100) * kRpm, 95e3) -
                         truth.VolumetricEfficiency(rpm * kRpm, 95e3);
    if (previous_slope != 0.0 && slope * previous_slope < 0) ++sign_changes;
    previous_slope = slope;
  }
  EXPECT_GE(sign_changes, 2);
}

}  // namespace
}  // namespace mvemcal
