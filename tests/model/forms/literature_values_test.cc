// A handful of literature values per form, computed by hand from the printed coefficients
// (the arithmetic is in the comments), through the SI boundary of each form: a wrong unit
// conversion (rpm for krpm, Pa for bar, W for kW) fails here by orders of magnitude.

#include <gtest/gtest.h>

#include <cmath>

#include "common/test_util.h"
#include "model/forms/all_forms.h"
#include "model/forms/form_eval.h"

namespace mvemcal {
namespace {

using mvemcal::testing::Eval;
using mvemcal::testing::Near;

double Rpm(double rpm) { return rpm * 2.0 * kPi / 60.0; }
double Kpa(double kpa) { return kpa * 1e3; }
double Deg(double deg) { return deg * kPi / 180.0; }

TEST(ThrottleAngleForms, ValuesAt45Degrees) {
  const double x45 = Deg(45.0);  // cos 45 = 0.7071068
  // 4.13: 1 - 0.7071068 = 0.2928932.
  EXPECT_TRUE(Near(Eval<OneMinusCosAngle>({x45}), 0.2928932188134524, 1e-12));
  // 4.14: 1 - 0.7071068 - 0.825^2/2 = 0.2928932 - 0.3403125 = -0.0474193.
  EXPECT_TRUE(Near(Eval<HendricksAngle>({x45}), -0.047419281186547535, 1e-12));
  // 4.15: 1 - 1.4073*0.7071068 + 0.4087*0.5 = 1 - 0.9951115 + 0.20435 = 0.2092386.
  EXPECT_TRUE(Near(Eval<HendricksCos2Angle>({x45}), 0.20923862683617167, 1e-12));
  // 4.16: 1 - cos(1.14459*45 - 1.06 = 50.44655 deg) = 1 - 0.6367978 = 0.3632022.
  EXPECT_TRUE(Near(Eval<ChoHedrickAngle>({x45}), 0.3632022246315735, 1e-12));
  // 4.16 beyond phi6 = 79.46 deg: 1.
  EXPECT_EQ(Eval<ChoHedrickAngle>({Deg(85.0)}), 1.0);
  // 4.17: 2 + 1.8*45 + 0.2*2025 = 2 + 81 + 405 = 488.
  EXPECT_TRUE(Near(Eval<Poly2Angle>({x45}), 488.0, 1e-12));
  // 4.18: 2.821 - 0.05231*45 + 0.10299*2025 - 0.00063*91125
  //     = 2.821 - 2.35395 + 208.55475 - 57.40875 = 151.61305.
  EXPECT_TRUE(Near(Eval<Poly3Angle>({x45}), 151.61305, 1e-12));
  // 4.19: -1.147 + 3.667*0.7071068 - 3.594*0.5 + 1.093*0.3535534
  //     = -1.147 + 2.5929606 - 1.797 + 0.3864338 = 0.0353944.
  EXPECT_TRUE(Near(Eval<Cos3Angle>({x45}), 0.03539442252951791, 1e-10));
  // 4.13 is normalised: 0 at 0 deg, 1 at 90 deg.
  EXPECT_TRUE(Near(Eval<OneMinusCosAngle>({Deg(90.0)}), 1.0, 1e-15));
}

TEST(VolumetricEfficiencyForms, Hendricks) {
  // 4.40 at 3000 rpm = 3 krpm, 50 kPa = 0.5 bar:
  // 0.696 + 0.16*0.5 - 0.0262*3 - 0.00643*9 = 0.696 + 0.08 - 0.0786 - 0.05787 = 0.63953.
  EXPECT_TRUE(
      Near(Eval<HendricksLinearVolumetricEfficiency>({Rpm(3000), Kpa(50)}), 0.63953, 1e-12));
  // 4.41 at 0.5 bar: 0.952 - 0.0793/0.5 = 0.7934.
  EXPECT_TRUE(Near(Eval<HendricksInverseVolumetricEfficiency>({Kpa(50)}), 0.7934, 1e-12));
  // 4.42: eta_v Pm is linear in Pm with slope e5 and intercept e6.
  const double a = Eval<HendricksInverseVolumetricEfficiency>({Kpa(40)}) * 0.4;
  const double b = Eval<HendricksInverseVolumetricEfficiency>({Kpa(80)}) * 0.8;
  EXPECT_TRUE(Near((b - a) / 0.4, 0.952, 1e-12));
  EXPECT_TRUE(Near(a - 0.952 * 0.4, -0.0793, 1e-12));
}

TEST(VolumetricEfficiencyForms, TaylorIdealCycle) {
  // Pe/Pi = 1: (g-1)/g + (r-1)/(g(r-1)) = 1/g*(g-1+1) = 1 exactly.
  EXPECT_TRUE(Near(Eval<TaylorVolumetricEfficiency>({Kpa(100), Kpa(100)}), 1.0, 1e-15));
  // Pm = P0/2, r = 9.8: 0.285714 + (9.8 - 2)/(1.4*8.8) = 0.285714 + 0.633117 = 0.918831.
  EXPECT_TRUE(Near(Eval<TaylorVolumetricEfficiency>({Kpa(50), Kpa(100)}),
                   0.4 / 1.4 + 7.8 / (1.4 * 8.8), 1e-14));
}

TEST(ThermalEfficiencyForms, OttoLimit) {
  // 1 - 9.8^-0.4 = 1 - 0.401337 = 0.598663.
  EXPECT_TRUE(Near(OttoEfficiency(9.8, 1.4), 0.5986626583256209, 1e-14));
  EXPECT_TRUE(Near(Eval<OttoThermalEfficiency>({}), 0.5986626583256209, 1e-14));
}

TEST(ThermalEfficiencyForms, Hendricks) {
  // 3 krpm, 0.5 bar, lambda 1, spark at MBT:
  // eta_n  = 0.558 (1 - 0.392 * 3^-0.36) = 0.558 (1 - 0.392*0.673300) = 0.410716
  // eta_pm = 0.9301 + 0.2154*0.5 - 0.1657*0.25 = 0.996375
  // eta_l  = -0.0205 + 1.741 - 0.745 = 0.9755   (lambda >= 1 branch)
  // eta_th = 1 at MBT; product 0.399201.
  // MBT: n47 = 4.7*3 = 14.1; theta1 = 47.31*0.5 + 2.6214 + 14.1 = 40.3764,
  //      theta2 = -56.55*0.5 + 57.34 + 14.1 = 43.165; min = 40.3764 deg (< h22 = 45).
  const std::vector<double> h = mvemcal::testing::Defaults<HendricksThermalEfficiency>();
  EXPECT_TRUE(Near(HendricksThermalEfficiency::MbtAdvanceDeg(h.data(), 3.0, 0.5), 40.3764, 1e-12));
  const double at_mbt = Eval<HendricksThermalEfficiency>({Rpm(3000), Kpa(50), 1.0, Deg(40.3764)});
  EXPECT_TRUE(Near(at_mbt, 0.3992007451333159, 1e-12));
  // Spark 30 deg: 10.3764 deg retarded, 1 - 0.00048*107.670 = 0.948319.
  EXPECT_TRUE(Near(Eval<HendricksThermalEfficiency>({Rpm(3000), Kpa(50), 1.0, Deg(30.0)}),
                   0.3992007451333159 * 0.9483185550591999, 1e-12));
  // Rich, lambda 0.9: -1.299 + 3.599*0.9 - 1.332*0.81 = 0.86118.
  EXPECT_TRUE(Near(Eval<HendricksThermalEfficiency>({Rpm(3000), Kpa(50), 0.9, Deg(40.3764)}),
                   0.3992007451333159 / 0.9755 * 0.86118, 1e-12));
  // theta_mbt capped at h22 = 45 deg: at 6 krpm (n47 = 4.7*4.8 = 22.56), 0.53 bar
  // theta1 = 25.074 + 2.6214 + 22.56 = 50.26, theta2 = -29.972 + 57.34 + 22.56 = 49.93.
  EXPECT_TRUE(Near(HendricksThermalEfficiency::MbtAdvanceDeg(h.data(), 6.0, 0.53), 45.0, 1e-14));
}

TEST(ThermalEfficiencyForms, WillansLine) {
  // Defaults e_w 0.36, l 0.3, s -0.00048, theta_mbt = 4.7 n - 17.3 Pm + 22 (deg, krpm, bar).
  // At 3 krpm, 0.5 bar: theta_mbt = 14.1 - 8.65 + 22 = 27.45 deg; there and at lambda 1 the
  // efficiency is e_w itself, at every speed and load (the Willans line's constant slope).
  EXPECT_TRUE(Near(Eval<WillansThermalEfficiency>({Rpm(3000), Kpa(50), 1.0, Deg(27.45)}), 0.36,
                   1e-12));
  // 5 krpm, 0.9 bar: theta_mbt = 23.5 - 15.57 + 22 = 29.93 deg.
  EXPECT_TRUE(Near(Eval<WillansThermalEfficiency>({Rpm(5000), Kpa(90), 1.0, Deg(29.93)}), 0.36,
                   1e-12));
  // Lean 1.1: 1 + 0.3*0.1 = 1.03; rich 0.9: 0.97 (one slope on both sides).
  EXPECT_TRUE(Near(Eval<WillansThermalEfficiency>({Rpm(3000), Kpa(50), 1.1, Deg(27.45)}),
                   0.36 * 1.03, 1e-12));
  EXPECT_TRUE(Near(Eval<WillansThermalEfficiency>({Rpm(3000), Kpa(50), 0.9, Deg(27.45)}),
                   0.36 * 0.97, 1e-12));
  // 10 deg retarded: 1 - 0.00048*100 = 0.952.
  EXPECT_TRUE(Near(Eval<WillansThermalEfficiency>({Rpm(3000), Kpa(50), 1.0, Deg(17.45)}),
                   0.36 * 0.952, 1e-12));
  // Its MBT is the Hendricks family's BestSparkDeg of its expansion: 27.45 deg.
  double h[22];
  const std::vector<double> p = mvemcal::testing::Defaults<WillansThermalEfficiency>();
  WillansThermalEfficiency::Expand(p.data(), h);
  EXPECT_TRUE(Near(HendricksThermalEfficiency::BestSparkDeg(h, 3.0, 0.5), 27.45, 1e-12));
}

TEST(ThermalEfficiencyForms, Chang) {
  // The seed's engine (r 9.8, B/L 0.85, V_d 567.45 cm^3 per cylinder), 3000 rpm, 50 kPa,
  // lambda 1, all in percent:
  //   eta_thi = 59.866; eta_cr = 0.729*59.866 - 0.226*9.8 = 41.4277
  //   eta_l   = 2.230 + 35.166 = 37.396
  //   eta_pm  = 42.1 - 4.36 (50/101.3)^-0.258 = 42.1 - 4.36*1.199806 = 36.8688
  //   eta_n   = 44.6 - 15.1 * 3000^-0.088 = 44.6 - 15.1*0.494325 = 37.1357
  //   eta_bl  = -108.6 + 145.7 * 0.85^-0.02 = 37.5744
  //   eta_vd  = 45.7 - 13.8 * 567.45^-0.083 = 37.5473
  //   eta = -157.5 + 0.962*41.4277 + 1.016*37.396 + 0.854*36.8688 + 0.647*37.1357
  //         + 0.647*37.5744 + 1.037*37.5473 = 39.1077 %.
  EXPECT_TRUE(
      Near(Eval<ChangThermalEfficiency>({Rpm(3000), Kpa(50), 1.0}), 0.3910767325666831, 1e-12));
  // 4.64: lambda = 1 up to 85 kPa, then 1/(1 + (0.0419*(95-85))^2) = 1/1.175561 = 0.850658.
  EXPECT_EQ(ChangLambdaSchedule(Kpa(80)), 1.0);
  EXPECT_TRUE(Near(ChangLambdaSchedule(Kpa(95)), 1.0 / (1.0 + 0.419 * 0.419), 1e-14));
}

TEST(LossForms, HendricksFrictionPumpingAndLoad) {
  // 4.81 at 3 krpm: 3 (1.673 + 0.272*3 + 0.0135*9) = 3 * 2.6105 = 7.8315 kW.
  EXPECT_TRUE(Near(Eval<HendricksFriction>({Rpm(3000)}), 7831.5, 1e-12));
  // 4.82 at 3 krpm, 0.5 bar: 3 (-0.969 + 0.206*3) 0.5 = 3 * -0.351 * 0.5 = -0.5265 kW.
  EXPECT_TRUE(Near(Eval<HendricksPumping>({Rpm(3000), Kpa(50)}), -526.5, 1e-12));
  // 4.83 at 3 krpm with p6 = 0.5: 0.5 * 27 = 13.5 kW.
  EXPECT_TRUE(Near(Eval<CubicLoad>({Rpm(3000)}), 13500.0, 1e-12));
}

TEST(EnginePowerForm, PowerChain) {
  // m_e 0.04 kg/s, lambda 1: m_f = 0.04/14.67 = 2.72665e-3 kg/s; P_f = 43e6 m_f = 117.246 kW;
  // eta_i 0.4: P_ind = 46.898 kW; P_b = 46.898 - (8 + 1) = 37.898 kW; eta_m = 0.80810.
  const std::vector<double> x = {0.04, 1.0, 0.4, 8000.0, 1000.0};
  const double mf = 0.04 / 14.67;
  EXPECT_TRUE(Near(Eval<EnginePower>(x, {}, {}, 0), mf, 1e-14));
  EXPECT_TRUE(Near(Eval<EnginePower>(x, {}, {}, 1), mf * 43e6, 1e-14));
  EXPECT_TRUE(Near(Eval<EnginePower>(x, {}, {}, 2), 0.4 * mf * 43e6, 1e-14));
  EXPECT_TRUE(Near(Eval<EnginePower>(x, {}, {}, 3), 0.4 * mf * 43e6 - 9000.0, 1e-14));
  EXPECT_TRUE(
      Near(Eval<EnginePower>(x, {}, {}, 4), (0.4 * mf * 43e6 - 9000.0) / (0.4 * mf * 43e6), 1e-14));
}

TEST(ManifoldForms, SpeedDensityAndFilling) {
  // 4.37: 0.8 * 4 * (pi/4 * 0.085^2 * 0.1 = 5.67450e-4 m^3) * 3000 * 5e4 / (120 * 287 * 300)
  //     = 0.8 * 2.26980e-3 * 1.5e8 / 1.03320e7 = 0.0263624 kg/s.
  EXPECT_TRUE(Near(Eval<SpeedDensityEngineFlow>({0.8, Rpm(3000), Kpa(50), 300.0}),
                   0.026362377377684397, 1e-12));
  // The Modelica listing's form: etaV Ncyl S pi B^2 n Pm / NEng / R / Tm / 240 with NEng = 2.
  const double modelica = 0.8 * 4 * 0.1 * kPi * 0.085 * 0.085 * 3000 * 5e4 / 2 / 287 / 300 / 240;
  EXPECT_TRUE(
      Near(Eval<SpeedDensityEngineFlow>({0.8, Rpm(3000), Kpa(50), 300.0}), modelica, 1e-12));
  // 4.36: 287 * 300 / 0.004 * (0.03 - 0.02) = 215250 Pa/s.
  EXPECT_TRUE(Near(Eval<IsothermalManifold>({0.03, 0.02, 300.0}), 215250.0, 1e-12));
  // 4.34 with 2 g/s of EGR: 287 * 300 / 0.004 * 0.012 = 258300 Pa/s.
  EXPECT_TRUE(Near(Eval<IsothermalEgrManifold>({0.03, 0.002, 0.02, 300.0}), 258300.0, 1e-12));
  // 4.32-4.33, no EGR, inflow at manifold temperature: dP = gamma * isothermal rate,
  // dT = R T/(P V) (gamma - 1) T (m_thr - m_e) = 287*300/(5e4*0.004) * 0.4*300 * 0.01 = 516.6 K/s.
  const std::vector<double> x = {0.03, 0.0, 0.02, 5e4, 300.0, 300.0, 500.0};
  EXPECT_TRUE(Near(Eval<AdiabaticManifold>(x, {}, {}, 0), 1.4 * 215250.0, 1e-12));
  EXPECT_TRUE(Near(Eval<AdiabaticManifold>(x, {}, {}, 1), 516.6, 1e-12));
}

TEST(FuelFilmForms, LiteratureTimeConstantsAndFractions) {
  // Aquino 4.48 at 300 K: 5e6 exp(-0.0473*300) = 5e6 * 6.8764e-7 = 3.43820 s;
  // 4.49 at 20 deg: 20/46 - 0.106 = 0.328783.
  const std::vector<double> xa = {1e-4, 2e-3, 300.0, Deg(20.0)};
  EXPECT_TRUE(Near(Eval<AquinoFuelFilm>(xa, {}, {}, 3), 3.438201346994595, 1e-12));
  EXPECT_TRUE(Near(Eval<AquinoFuelFilm>(xa, {}, {}, 2), 0.3287826086956522, 1e-12));
  // 4.44: dm/dt = -1e-4/3.4382 + 0.328783*2e-3; 4.47: m_f = (1-x) 2e-3 + 1e-4/3.4382.
  EXPECT_TRUE(Near(Eval<AquinoFuelFilm>(xa, {}, {}, 0),
                   -1e-4 / 3.438201346994595 + 0.3287826086956522 * 2e-3, 1e-12));
  EXPECT_TRUE(Near(Eval<AquinoFuelFilm>(xa, {}, {}, 1),
                   (1 - 0.3287826086956522) * 2e-3 + 1e-4 / 3.438201346994595, 1e-12));
  // Hendricks-Sorenson 4.53 at 3 krpm, 0.5 bar:
  // 1.35 (-0.672*3 + 1.68)(0.5 - 0.852)^2 + (-0.06*3 + 0.15) + 0.56
  //   = 1.35 * -0.336 * 0.123904 - 0.03 + 0.56 = 0.473797 s; 4.54: -0.1385 - 0.165 + 0.68 = 0.3765.
  const std::vector<double> xh = {5e-4, 2e-3, Rpm(3000), Kpa(50)};
  EXPECT_TRUE(Near(Eval<HendricksSorensonFuelFilm>(xh, {}, {}, 3), 0.4737971456, 1e-10));
  EXPECT_TRUE(Near(Eval<HendricksSorensonFuelFilm>(xh, {}, {}, 2), 0.3765, 1e-12));
  // Steady state: the film flow equals x * injected flow, and all injected fuel arrives.
  const std::vector<double> steady = {0.3765 * 2e-3, 2e-3, Rpm(3000), Kpa(50)};
  EXPECT_NEAR(Eval<HendricksSorensonFuelFilm>(steady, {}, {}, 0), 0.0, 1e-15);
  EXPECT_TRUE(Near(Eval<HendricksSorensonFuelFilm>(steady, {}, {}, 1), 2e-3, 1e-12));
}

TEST(RotationalForm, PowerBalance) {
  // 4.76: I w dw/dt = P_b - P_load: (20000 - 15000) / (0.2 * 314.159) = 79.5775 rad/s^2;
  // 4.80: T = P/w = 20000 / 314.159 = 63.662 N*m.
  const std::vector<double> x = {Rpm(3000), 20000.0, 15000.0};
  EXPECT_TRUE(Near(Eval<CrankshaftDynamics>(x, {}, {}, 0), 5000.0 / (0.2 * 100.0 * kPi), 1e-12));
  EXPECT_TRUE(Near(Eval<CrankshaftDynamics>(x, {}, {}, 1), 20000.0 / (100.0 * kPi), 1e-12));
  // A stalled engine stays finite.
  EXPECT_TRUE(std::isfinite(Eval<CrankshaftDynamics>({0.0, 100.0, 0.0}, {}, {}, 0)));
}

TEST(DischargeForms, ConstantAndSine) {
  EXPECT_EQ(Eval<ConstantDischarge>({Deg(30.0)}), 0.8);
  // 3.36 at 30 deg: sin(pi/180 * 30) = 0.5.
  EXPECT_TRUE(Near(Eval<SineDischarge>({Deg(30.0)}), 0.5, 1e-15));
}

}  // namespace
}  // namespace mvemcal
