// The report's first section says, in words, what the selection rule found: a slot whose
// every candidate fails a physics check is "NOT VALIDATED" there (not only in a warning list
// further down), a plausible pick with undetermined parameters says its parameter values do
// not hold, and only when every slot passes does it say so. The rule is fitters/select's
// ChooseCandidate, run here on candidates with known findings and standard errors.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/pipeline/pipeline.h"

namespace mvemcal {
namespace {

CandidateScore Candidate(const std::string& id, bool plausible, bool full_rank) {
  CandidateScore s;
  s.id = id;
  s.ok = true;
  if (!plausible) s.findings.push_back(id + ": g = 1.8 is outside its plausible range [0, 1]");
  ParameterEstimate p;
  p.name = "a";
  p.std_error = full_rank ? 0.1 : NAN;
  s.fit.params = {p};
  return s;
}

SlotChoice Choose(const std::string& slot, std::vector<CandidateScore> ranked) {
  SlotChoice c;
  c.slot = slot;
  c.result.rank_by = "cv_rmse";
  c.result.ranked = std::move(ranked);
  ChooseCandidate(&c);
  return c;
}

bool Says(const std::vector<std::string>& lines, const std::string& what) {
  for (const std::string& l : lines) {
    if (l.find(what) != std::string::npos) return true;
  }
  return false;
}

TEST(TrustStatement, NamesEverySlotTheRuleCouldNotValidate) {
  Calibration cal;
  cal.slots.push_back(Choose("throttle", {Candidate("g.a*f.b", true, true)}));
  cal.slots.push_back(
      Choose("thermal", {Candidate("eta_i.x", false, true), Candidate("eta_i.y", false, false)}));
  cal.slots.push_back(Choose("ve", {Candidate("ve.z", true, false)}));
  const std::vector<std::string> lines = TrustStatement(cal, ValidationResult{});
  EXPECT_TRUE(Says(lines, "thermal: NOT VALIDATED")) << ::testing::PrintToString(lines);
  EXPECT_TRUE(Says(lines, "eta_i.x is used"));
  EXPECT_TRUE(Says(lines, "ve: ve.z is plausible but rank deficient"));
  EXPECT_FALSE(Says(lines, "throttle"));
  EXPECT_FALSE(Says(lines, "Every compared slot is validated"));

  Calibration good;
  good.slots.push_back(cal.slots.front());
  EXPECT_TRUE(Says(TrustStatement(good, ValidationResult{}), "Every compared slot is validated"));
}

TEST(TrustStatement, GivesTheLargestErrorAgainstAMeasuredRunOrSaysThereIsNone) {
  Calibration cal;
  ValidationResult v;
  Table61Row a, b, c;
  a.quantity = "manifold pressure", a.scenario = "3000 rpm", a.phase = "3000 rpm";
  a.error_pct = -1.5, a.experimental_source = "measured run";
  b = a, b.quantity = "throttle angle", b.error_pct = 0.4;
  c = a, c.quantity = "eta_i", c.error_pct = NAN;  // not measured
  v.table61 = {a, b, c};
  EXPECT_TRUE(Says(TrustStatement(cal, v), "largest error is -1.50 % (manifold pressure"));
  for (Table61Row& r : v.table61) r.experimental_source = "lookup-table model";
  EXPECT_TRUE(Says(TrustStatement(cal, v), "no measured chapter-6 run"));
  ReplayResult replay;
  replay.name = "drive_cycle";
  replay.errors = {{"drive_cycle", "manifold pressure", "kPa", 1591, 0.68, 2.09, 1.45}};
  v.replays = {replay};
  EXPECT_TRUE(Says(TrustStatement(cal, v),
                   "Replaying drive_cycle (RMS error in % of the "
                   "measured mean): manifold pressure 1.45 %."));
}

// The points a kept fit flags are named where the report starts, with where they come from
// and the way to refit without them.
TEST(TrustStatement, NamesTheFlaggedPoints) {
  Calibration cal;
  cal.slots.push_back(Choose("ve", {Candidate("ve.z", true, true)}));
  FitResult& fit = cal.slots.front().result.ranked.front().fit;
  fit.points.studentized = {0.3, -4.6, 1.1};
  fit.points.leverage = {0.1, 0.2, 0.1};
  fit.points.where = {"map.csv:4", "map.csv:5", "map.csv:6"};
  fit.points.flagged = {1};
  const std::vector<std::string> lines = TrustStatement(cal, ValidationResult{});
  EXPECT_TRUE(Says(lines, "ve: 1 of 3 fitted points flagged as outliers"))
      << ::testing::PrintToString(lines);
  EXPECT_TRUE(Says(lines, "map.csv:5 (-4.6)"));
  EXPECT_TRUE(Says(lines, "mvemcal fit ve --exclude-flagged"));
  fit.points.flagged.clear();
  EXPECT_FALSE(Says(TrustStatement(cal, ValidationResult{}), "flagged"));
}

}  // namespace
}  // namespace mvemcal
