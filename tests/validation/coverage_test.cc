// The table-6.1 +/- against replicated campaigns: the bundled truth engine's campaign
// regenerated with other noise (synth::WriteCampaign, seeds 20261300 + r), refitted each time
// with the forms the full run chooses (Calibrate with those forms alone: the same fitters,
// no ranking), and at every chapter-6 phase end each steady quantity with its 95 % band from
// that replica's own covariance (SteadyDeltaMethod, exact derivatives). Every replica must
// fit, and every band must be determined. Each band covers both the quantity's own centre
// (the mean over the replicas) and the truth engine in at least 90 % of the replicas.
//
// Measured over 200 replicas (the truth): air flow 97.0 %, eta_v 98.8, eta_i 96.8, brake
// power 93.0, Pm 99.0, throttle angle 97.5, torque 93.0; with 100 replicas or more the test
// also holds each at or below 99 %. What it took (fitters/core/penalised.h): ve.map on the
// data's grid, one REML smoothing weight per axis and the Bayesian covariance. With the
// registry's fixed 20-kPa grid the truth coverage of eta_v and Pm was 49 %, with the data's
// grid and the sandwich covariance 64 and 71 %, with one weight for both axes 99.8 and 99.9 %
// (the band wider than the bias where a phase end lies between logged Pm levels).
// The count is MVEMCAL_COVERAGE_REPLICAS (200; the sanitizer preset runs 20), fitted two at a
// time; each phase end prints its mean bias and mean band.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "data/dynolog/dataset.h"
#include "data/synth/reference_engine.h"
#include "fitters/select/calibrate.h"
#include "model/common/error.h"
#include "validation/validation.h"

namespace mvemcal {
namespace {

namespace fs = std::filesystem;

struct End {
  Scenario scenario;
  double time, segment_start;
  std::string name;
};

// The distinct phase ends of the chapter-6 cases (the common 2000 rpm phase once).
std::vector<End> PhaseEnds() {
  std::vector<End> ends;
  for (const Scenario& s : DefaultScenarios()) {
    for (const auto& [begin, end] : s.Phases()) {
      if (begin == 0.0 && !ends.empty()) continue;
      ends.push_back({s, end, begin, s.name + " @ " + std::to_string(static_cast<int>(end)) + " s"});
    }
  }
  return ends;
}

std::vector<SteadyQuery> SteadyAtEnds(const Mvem& m, const std::vector<End>& ends) {
  std::vector<SteadyQuery> out;
  for (const End& e : ends) {
    SteadyQuery q;
    q.inputs = ScenarioInputs(m, e.scenario, e.time, e.segment_start);
    q.speed = q.inputs.speed_reference;
    out.push_back(q);
  }
  return out;
}

TEST(Coverage, Table61BandsOverReplicatedCampaigns) {
  const char* env = std::getenv("MVEMCAL_COVERAGE_REPLICAS");
  const int replicas = env != nullptr ? std::atoi(env) : 200;
  ASSERT_GE(replicas, 20);
  synth::TruthModel truth;
  truth.engine = synth::ReferenceEngineSpec();
  const std::vector<End> ends = PhaseEnds();
  const size_t nq = Table61Quantities().size();

  // The forms: the full calibration's choice on the bundled campaign.
  const Dataset bundled =
      LoadDataset(std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine");
  CalibrationOptions full;
  full.dynamics = false;
  CalibrationOptions refit;
  refit.only_chosen = true;
  refit.dynamics = false;
  refit.folds = 2;
  for (const SlotChoice& c : Calibrate(bundled, full).slots) {
    if (c.picked() != nullptr) refit.chosen[c.slot] = c.picked()->id;
  }

  // The truth at each end: its steady state at the setpoint speed and its own road load.
  std::vector<double> truth_values;
  for (const End& e : ends) {
    const double w = e.scenario.SpeedReference(e.time, e.segment_start);
    const double load = truth.RoadLoad(w) + e.scenario.LoadStepPower(e.time, e.segment_start);
    const synth::TruthModel::Steady t = truth.SteadyAtLoad(w, load);
    truth_values.insert(truth_values.end(),
                        {t.flow, t.eta_v, t.eta_i, t.brake_power * 1e-3,
                         t.manifold_pressure * 1e-3, t.angle * 180.0 / 3.14159265358979323846,
                         t.torque});
  }

  // The replicas, two at a time (each independent of the others; kept in seed order, so the
  // means below sum in the same order however they ran). One directory per replica and
  // process: two test runs at once (a sanitizer build beside a release one) must not delete
  // each other's replica. Only the steady logs are generated: the fit takes no others.
  std::vector<std::vector<double>> values(static_cast<size_t>(replicas)), u95(values.size());
  std::vector<char> fitted(values.size(), 0);
  std::atomic<int> next{0};
  auto work = [&] {
    for (int r = next++; r < replicas; r = next++) {
      const uint64_t seed = 20261300 + static_cast<uint64_t>(r);
      const fs::path dir = fs::path(::testing::TempDir()) /
                           ("coverage_replica_" + std::to_string(::getpid()) + "_" +
                            std::to_string(r));
      fs::remove_all(dir);
      synth::WriteCampaign(dir.string(), seed, truth, synth::CampaignParts::kSteadyOnly);
      const Dataset d = LoadDataset(dir.string());
      Calibration cal;
      try {
        cal = Calibrate(d, refit);
      } catch (const InputError& e) {
        ADD_FAILURE() << "replica seed " << seed << ": " << e.what();
        fs::remove_all(dir);
        continue;
      }
      const ParameterSet p = cal.ToParameterSet(d.engine, dir.string());
      fs::remove_all(dir);
      std::vector<double>& v = values[static_cast<size_t>(r)];
      std::vector<double> u =
          SteadyDeltaMethod(p, SteadyAtEnds(Mvem::FromParameterSet(p), ends),
                            Table61QuantitiesJet, &v)
              .std;
      for (double& x : u) x *= 1.96;
      u95[static_cast<size_t>(r)] = std::move(u);
      fitted[static_cast<size_t>(r)] = 1;
    }
  };
  std::thread helper(work);
  work();
  helper.join();
  for (size_t r = values.size(); r-- > 0;) {  // a replica that failed (reported) is left out
    if (fitted[r]) continue;
    values.erase(values.begin() + static_cast<std::ptrdiff_t>(r));
    u95.erase(u95.begin() + static_cast<std::ptrdiff_t>(r));
  }

  for (size_t q = 0; q < nq; ++q) {
    size_t trials = 0, around_mean = 0, around_truth = 0;
    double worst_cell = 1.0;
    for (size_t e = 0; e < ends.size(); ++e) {
      const size_t i = e * nq + q;
      double mean = 0.0;
      for (const auto& v : values) mean += v[i] / static_cast<double>(values.size());
      size_t cell = 0;
      for (size_t r = 0; r < values.size(); ++r) {
        ASSERT_TRUE(std::isfinite(u95[r][i])) << Table61Quantities()[q].first << " at "
                                              << ends[e].name << ", replica " << r;
        const bool in = std::abs(values[r][i] - mean) <= u95[r][i];
        cell += in;
        around_mean += in;
        around_truth += std::abs(values[r][i] - truth_values[i]) <= u95[r][i];
        ++trials;
      }
      worst_cell = std::min(worst_cell, static_cast<double>(cell) / values.size());
      double band = 0.0;
      for (const auto& u : u95) band += u[i] / static_cast<double>(u95.size());
      std::printf("  %-24s %-28s truth %10.4g, mean-truth %+8.3f %%, band +/-%7.3f %%\n",
                  Table61Quantities()[q].first.c_str(), ends[e].name.c_str(), truth_values[i],
                  100.0 * (mean - truth_values[i]) / truth_values[i],
                  100.0 * band / std::abs(truth_values[i]));
    }
    const double coverage = static_cast<double>(around_mean) / trials;
    const double truth_coverage = static_cast<double>(around_truth) / trials;
    std::printf("%-24s 95 %% band covers its centre %5.1f %% (worst phase end %5.1f %%), the "
                "truth %5.1f %% (%zu of %zu)\n",
                Table61Quantities()[q].first.c_str(), 100.0 * coverage, 100.0 * worst_cell,
                100.0 * truth_coverage, around_truth, trials);
    const std::string& name = Table61Quantities()[q].first;
    EXPECT_GE(coverage, 0.90) << name;
    EXPECT_GE(truth_coverage, 0.90) << name;
    // Not wider than the bias and the noise need (with enough replicas to tell).
    if (replicas >= 100) {
      EXPECT_LE(truth_coverage, 0.99) << name;
    }
  }
}

}  // namespace
}  // namespace mvemcal
