// Physics checks: the seed's own published cos^3 coefficients (eq 6.3) must be flagged as
// not monotone on 7-90 deg; forms with physical coefficients pass; each check fires on a
// deliberately broken parameter set.

#include "model/forms/plausibility.h"

#include <gtest/gtest.h>

#include <string>

namespace mvemcal {
namespace {

bool Has(const PlausibilityReport& r, const std::string& check) {
  for (const Finding& f : r.findings) {
    if (f.check == check) return true;
  }
  return false;
}

std::string All(const PlausibilityReport& r) {
  std::string s;
  for (const Finding& f : r.findings) s += "[" + f.check + "] " + f.message + "\n";
  return s;
}

PlausibilityReport Check(const std::string& id, std::vector<double> params = {}) {
  const FormInfo* f = FindForm(id);
  EXPECT_NE(f, nullptr) << id;
  if (params.empty()) params = f->DefaultParams();
  return CheckPlausibility(*f, params, Constants{});
}

TEST(Plausibility, SeedCos3CoefficientsAreNotMonotone) {
  // g = -1.147 + 3.667 c - 3.594 c^2 + 1.093 c^3: dg/dc = 3.667 - 7.188 c + 3.279 c^2 has a
  // root at c = 0.808 (36.1 deg), so g rises to 36 deg, then falls to -1.147 at 90 deg.
  const PlausibilityReport r = Check("g.cos3", {-1.147, 3.667, -3.594, 1.093});
  EXPECT_TRUE(Has(r, "monotone")) << All(r);
  EXPECT_TRUE(Has(r, "normalised")) << All(r);
  EXPECT_TRUE(Has(r, "range")) << All(r);
  EXPECT_NE(All(r).find("36"), std::string::npos) << All(r);
}

TEST(Plausibility, PhysicalFormsPass) {
  for (const char* id :
       {"g.one_minus_cos", "g.hendricks_cos2", "g.cho_hedrick", "g.poly3", "f.isentropic",
        "f.crossley_cook", "f.hendricks", "f.cho_hedrick", "area.moskwa", "area.harrington_bolt",
        "ve.hendricks_linear", "ve.hendricks_inverse", "ve.taylor", "ve.map", "eta_i.hendricks",
        "eta_i.chang", "eta_i.map", "friction.hendricks", "load.cubic"}) {
    const PlausibilityReport r = Check(id);
    EXPECT_TRUE(r.plausible()) << id << ":\n" << All(r);
  }
}

TEST(Plausibility, CosinePolynomialThatIsMonotonePasses) {
  // 1 - cos(phi) written as a cos^3 polynomial: 1, -1, 0, 0.
  EXPECT_TRUE(Check("g.cos3", {1.0, -1.0, 0.0, 0.0}).plausible());
}

TEST(Plausibility, PressureFunctionChecks) {
  // Hendricks with p1 > p2 has no maximum of r^p1 - r^p2 in (0, 1): p_n is the root of a
  // negative number and f is not finite.
  const PlausibilityReport r = Check("f.hendricks", {2.0, 1.7});
  EXPECT_TRUE(Has(r, "finite")) << All(r);
  // A negative Cho-Hedrick rate makes f negative and increasing.
  const PlausibilityReport c = Check("f.cho_hedrick", {-2.0});
  EXPECT_TRUE(Has(c, "range")) << All(c);
}

TEST(Plausibility, ThermalEfficiencyAboveOttoIsFlagged) {
  // Chang with c1 raised by 40 points: eta_i about 79 %, above the Otto limit 59.9 %.
  std::vector<double> p = FindForm("eta_i.chang")->DefaultParams();
  p[16] += 40.0;
  const PlausibilityReport r = Check("eta_i.chang", p);
  EXPECT_TRUE(Has(r, "otto")) << All(r);
}

TEST(Plausibility, NegativeLossesAreFlagged) {
  // Published pumping coefficients (p4 < 0) give negative pumping power below 4.7 krpm.
  EXPECT_TRUE(Has(Check("pumping.hendricks"), "range"));
  EXPECT_TRUE(Check("pumping.hendricks", {0.3, 0.05}).plausible());
  EXPECT_TRUE(Has(Check("friction.hendricks", {-5.0, 0.0, 0.0}), "range"));
}

TEST(Plausibility, VolumetricEfficiencyOutOfRangeIsFlagged) {
  EXPECT_TRUE(Has(Check("ve.hendricks_inverse", {1.9, 0.0}), "range"));
}

}  // namespace
}  // namespace mvemcal
