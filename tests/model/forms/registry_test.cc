// The registry: every built-in form present once, with an equation number, a consistent
// parameter table, and the slots the issue and DESIGN.md name.

#include "model/forms/registry.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>
#include <tuple>

#include "model/forms/all_forms.h"

namespace mvemcal {
namespace {

TEST(Registry, HoldsEveryBuiltinFormAndTheMaps) {
  // The built-in forms and the three maps (ve.map, eta_i.map, spark.map).
  EXPECT_EQ(FormRegistry().size(), std::tuple_size_v<BuiltinForms> + 3);
  std::set<std::string> ids;
  for (const FormInfo& f : FormRegistry()) {
    EXPECT_TRUE(ids.insert(f.id).second) << "duplicate id " << f.id;
    EXPECT_FALSE(f.equation.empty()) << f.id;
    EXPECT_FALSE(f.title.empty()) << f.id;
    EXPECT_FALSE(f.outputs.empty()) << f.id;
    EXPECT_EQ(FindForm(f.id), &f);
    for (const Parameter& p : f.params) {
      EXPECT_LE(p.lower, p.value) << f.id << " " << p.name;
      EXPECT_LE(p.value, p.upper) << f.id << " " << p.name;
      EXPECT_FALSE(p.unit.empty()) << f.id << " " << p.name;
    }
    for (const Signal& s : f.inputs) EXPECT_LT(s.lower, s.upper) << f.id << " " << s.name;
  }
  EXPECT_EQ(FindForm("no.such_form"), nullptr);
}

TEST(Registry, EverySlotOfTheIssueIsFilled) {
  const std::set<std::string> expected = {"area.harrington_bolt",
                                          "area.moskwa",
                                          "area.moskwa_corrected",
                                          "cd.constant",
                                          "cd.sin",
                                          "f.isentropic",
                                          "f.crossley_cook",
                                          "f.hendricks",
                                          "f.cho_hedrick",
                                          "g.one_minus_cos",
                                          "g.hendricks",
                                          "g.hendricks_cos2",
                                          "g.cho_hedrick",
                                          "g.poly2",
                                          "g.poly3",
                                          "g.cos3",
                                          "ve.taylor",
                                          "ve.hendricks_linear",
                                          "ve.hendricks_inverse",
                                          "ve.map",
                                          "eta_i.hendricks",
                                          "eta_i.chang",
                                          "eta_i.otto",
                                          "eta_i.map",
                                          "friction.hendricks",
                                          "pumping.hendricks",
                                          "load.cubic",
                                          "power.engine",
                                          "fuel_film.aquino",
                                          "fuel_film.hendricks_sorenson",
                                          "manifold.isothermal",
                                          "manifold.isothermal_egr",
                                          "manifold.adiabatic",
                                          "engine_flow.speed_density",
                                          "rotational.crankshaft"};
  for (const std::string& id : expected) EXPECT_NE(FindForm(id), nullptr) << id;
  for (Slot s : kAllSlots) EXPECT_FALSE(FormsOf(s).empty()) << SlotName(s);
}

// Every family has one default, a registered form of that family.
TEST(Registry, EveryFamilyHasADefaultFormOfItsOwn) {
  for (Slot s : kAllSlots) {
    const FormInfo* f = FindForm(DefaultFormId(s));
    ASSERT_NE(f, nullptr) << SlotName(s);
    EXPECT_EQ(f->slot, s) << SlotName(s);
  }
  EXPECT_EQ(kAllSlots.size(), kNumSlots);
  EXPECT_EQ(kAllSlots.back(), Slot::kSpark);
}

TEST(Registry, SlotNamesRoundTripAndGroupsCoverTheThrottle) {
  for (Slot s : kAllSlots) EXPECT_EQ(SlotFromName(SlotName(s)), s);
  EXPECT_FALSE(SlotFromName("bogus").has_value());
  const std::vector<Slot> throttle = SlotsOfGroup("throttle");
  EXPECT_EQ(throttle.size(), 4u);
  EXPECT_TRUE(SlotsOfGroup("bogus").empty());
}

TEST(Registry, LinearFlagsAreTrue) {
  // A form flagged linear (affine) in its parameters satisfies f(t p + (1-t) q) =
  // t f(p) + (1-t) f(q) everywhere; one with parameters that is not flagged must violate it
  // somewhere, so the flag is neither missing nor wrong. Points: std::mt19937 seed 3.
  const Constants c;
  std::mt19937 rng(3);
  for (const FormInfo& f : FormRegistry()) {
    if (f.params.empty()) continue;
    double worst = 0.0;
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> x(f.inputs.size()), p = f.DefaultParams(), q = f.DefaultParams(),
                                              m(p.size());
      for (size_t i = 0; i < x.size(); ++i) {
        x[i] = std::uniform_real_distribution<double>(f.inputs[i].lower, f.inputs[i].upper)(rng);
      }
      for (size_t j = 0; j < p.size(); ++j) {
        q[j] *= 1.0 + std::uniform_real_distribution<double>(-0.3, 0.3)(rng);
        m[j] = 0.3 * p[j] + 0.7 * q[j];
      }
      const double fp = f.Evaluate1(c, p, x), fq = f.Evaluate1(c, q, x), fm = f.Evaluate1(c, m, x);
      if (!std::isfinite(fp) || !std::isfinite(fq) || !std::isfinite(fm)) continue;
      worst = std::max(
          worst, std::abs(fm - (0.3 * fp + 0.7 * fq)) / (1e-12 + std::abs(fp) + std::abs(fq)));
    }
    if (f.linear_in_params) {
      EXPECT_LT(worst, 1e-12) << f.id << " is flagged linear but is not";
      if (!f.is_map()) {
        EXPECT_TRUE(static_cast<bool>(f.linear_basis)) << f.id;
      }
    } else {
      EXPECT_GT(worst, 1e-9) << f.id << " looks linear in its parameters: flag it";
    }
  }
}

// The fast paths' basis of a linear form (offset + basis . p, evaluated without derivative
// arithmetic on the inputs) is the form itself: against its double evaluation at random
// parameters and inputs (std::mt19937 seed 5), 1e-12 relative.
TEST(Registry, LinearBasisReproducesTheForm) {
  const Constants c;
  std::mt19937 rng(5);
  int checked = 0;
  for (const FormInfo& f : FormRegistry()) {
    if (!f.linear_basis) continue;
    ++checked;
    const size_t k = f.params.size(), ni = f.inputs.size();
    std::vector<double> x(3 * ni);
    for (size_t r = 0; r < 3; ++r) {
      for (size_t i = 0; i < ni; ++i) {
        x[r * ni + i] =
            std::uniform_real_distribution<double>(f.inputs[i].lower, f.inputs[i].upper)(rng);
      }
    }
    std::vector<double> offset(3), basis(3 * k);
    f.linear_basis(c, x.data(), 3, ni, offset.data(), basis.data());
    std::vector<double> p = f.DefaultParams();
    for (double& v : p) v *= std::uniform_real_distribution<double>(0.5, 1.5)(rng);
    for (size_t r = 0; r < 3; ++r) {
      double y = offset[r];
      for (size_t j = 0; j < k; ++j) y += basis[r * k + j] * p[j];
      const double want =
          f.Evaluate1(c, p,
                      std::vector<double>(x.begin() + static_cast<std::ptrdiff_t>(r * ni),
                                          x.begin() + static_cast<std::ptrdiff_t>((r + 1) * ni)));
      EXPECT_NEAR(y, want, 1e-12 * (1.0 + std::abs(want))) << f.id;
    }
  }
  EXPECT_GE(checked, 10);
}

TEST(Registry, MapsDefaultToTheRegressionAtTheirNodes) {
  const FormInfo* map = FindForm("ve.map");
  const FormInfo* regression = FindForm("ve.hendricks_linear");
  ASSERT_NE(map, nullptr);
  const Constants c;
  for (double n : map->axis_x) {
    for (double pm : map->axis_y) {
      EXPECT_NEAR(map->Evaluate1(c, map->DefaultParams(), {n, pm}),
                  regression->Evaluate1(c, regression->DefaultParams(), {n, pm}), 1e-14);
    }
  }
  EXPECT_EQ(map->params.size(), map->axis_x.size() * map->axis_y.size());
}

}  // namespace
}  // namespace mvemcal
