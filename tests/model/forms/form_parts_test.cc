#include "model/forms/form_parts.h"

#include <gtest/gtest.h>

#include "model/forms/registry.h"

namespace mvemcal {
namespace {

using Kind = FormParts::Kind;

TEST(FormParts, EveryRegisteredCompositeParsesToItsPartsAndBack) {
  // Every composite the fitters write, built from the registry's own forms.
  for (const FormInfo* g : FormsOf(Slot::kThrottleAngle)) {
    for (const FormInfo* f : FormsOf(Slot::kPressure)) {
      const std::string id = g->id + "*" + f->id;
      const FormParts p = FormParts::Parse(id);
      EXPECT_EQ(p.kind, Kind::kThrottleProduct) << id;
      EXPECT_EQ(p.ids, (std::vector<std::string>{g->id, f->id})) << id;
      EXPECT_EQ(p.id(), id);
    }
  }
  for (const FormInfo* cd : FormsOf(Slot::kDischarge)) {
    const FormParts p = FormParts::Parse(cd->id + "*area.moskwa");
    EXPECT_EQ(p.kind, Kind::kThrottlePhysical) << cd->id;
  }
  for (const FormInfo* eta : FormsOf(Slot::kThermalEfficiency)) {
    const std::string id = eta->id + "-friction.hendricks-pumping.gas_exchange";
    const FormParts p = FormParts::Parse(id);
    EXPECT_EQ(p.kind, Kind::kThermalWithLosses) << id;
    EXPECT_EQ(p.ids.size(), 3u);
    EXPECT_EQ(p.first(), eta->id);
    EXPECT_EQ(p.id(), id);
    // A registered form alone is one part, whatever its family.
    EXPECT_EQ(FormParts::Parse(eta->id).kind, Kind::kSingle);
  }
  const FormParts losses = FormParts::Parse("friction.hendricks+pumping.hendricks");
  EXPECT_EQ(losses.kind, Kind::kLosses);
  EXPECT_EQ(losses.ids[1], "pumping.hendricks");
}

TEST(FormParts, SeparatorsInsideAUserFormDoNotCut) {
  const std::string g = "expr{g = 1 - cos(a*phi + b)}";
  const FormParts p = FormParts::Parse(g + "*f.crossley_cook");
  EXPECT_EQ(p.kind, Kind::kThrottleProduct);
  EXPECT_EQ(p.first(), g);
  EXPECT_EQ(FormParts::Parse("expr{eta_v = e0 + e1*n - e2*pm}").kind, Kind::kSingle);
  const FormParts t = FormParts::Parse(
      "expr{eta_i = a - b*n}-friction.hendricks-expr{"
      "pumping_power = c*pm + d}");
  EXPECT_EQ(t.kind, Kind::kThermalWithLosses);
  EXPECT_EQ(t.ids[2], "expr{pumping_power = c*pm + d}");
}

TEST(FormParts, BuiltPartsJoinWithTheirKindsSeparator) {
  EXPECT_EQ(FormParts::Throttle("g.cos3", "f.hendricks").id(), "g.cos3*f.hendricks");
  EXPECT_EQ(FormParts::Throttle("cd.sin", "area.moskwa").kind, Kind::kThrottlePhysical);
  EXPECT_EQ(FormParts::Losses("friction.a", "pumping.b").id(), "friction.a+pumping.b");
  EXPECT_EQ(FormParts::ThermalWithLosses("eta_i.chang", "friction.a", "pumping.b").id(),
            "eta_i.chang-friction.a-pumping.b");
}

}  // namespace
}  // namespace mvemcal
