#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "data/synth/reference_engine.h"
#include "data/synth/test_cell.h"
#include "model/common/atomic_file.h"
#include "model/common/staged_directory.h"

namespace mvemcal::synth {
namespace {

// The injection time [s] that passes `fuel` [kg/s] at speed w through the engine's injectors.
double InjectionTime(const EngineSpec& e, double fuel, double w) {
  const double cycles_per_second = w / (4.0 * kPi);
  return fuel / (e.cylinders * e.injector.pulses_per_cycle * e.injector.static_flow *
                 cycles_per_second) +
         e.injector.dead_time;
}

// 1. The steady map a turbocharged engine's test cell delivers: 1500-5500 rpm by 500 x 14
// throttle positions at lambda 1 and MBT, and lambda 0.9 / 1.1 and spark -6 / +3 deg from MBT
// at 12 points; each point averaged by the cell (0.3 % on flow, 0.1 kPa). Throttle position
// in %, the throttle inlet, the exhaust and the injection time logged; two +8 % flow outliers
// (data rows 40 and 101).
std::string BoostedMap(const TruthModel& truth, Random& rng) {
  const EngineSpec& e = truth.engine;
  std::string text =
      Header({"synthetic steady map of a turbocharged engine, points averaged by the test cell",
              kBoostedGenerator},
             "engine_speed[rpm],throttle_position[%],manifold_pressure[kPa],air_mass_flow[kg/h],"
             "ambient_pressure[kPa],ambient_temperature[degC],intake_air_temperature[degC],"
             "throttle_inlet_pressure[kPa],throttle_inlet_temperature[degC],exhaust_pressure[kPa],"
             "exhaust_temperature[degC],manifold_temperature[degC],lambda[-],spark_advance[deg],"
             "brake_torque[N*m],injection_time[ms]");
  struct Point {
    double rpm, position, lambda, spark_offset;
  };
  std::vector<Point> points;
  const double positions[] = {0.03, 0.05, 0.08, 0.12, 0.17, 0.23, 0.30,
                              0.40, 0.50, 0.60, 0.70, 0.80, 0.90, 1.0};
  for (int rpm = 1500; rpm <= 5500; rpm += 500) {
    for (double u : positions) points.push_back({static_cast<double>(rpm), u, 1.0, 0.0});
  }
  for (double rpm : {2000.0, 3500.0, 5000.0}) {
    for (double u : {0.12, 0.80}) {
      points.push_back({rpm, u, 0.9, 0.0});
      points.push_back({rpm, u, 1.1, 0.0});
      points.push_back({rpm, u, 1.0, -6.0 * kDeg});
      points.push_back({rpm, u, 1.0, 3.0 * kDeg});
    }
  }
  const size_t outliers[] = {39, 100};
  for (size_t row = 0; row < points.size(); ++row) {
    const Point& p = points[row];
    const double w = p.rpm * kRpm + 2.0 * kRpm * rng.Normal();
    const double angle = AngleAt(e, p.position);
    const double pm = truth.SteadyManifoldPressure(angle, w);
    const double p_in = truth.InletPressure(angle, w);
    const double t_in = truth.InletTemperature(angle, w);
    double flow = truth.ThrottleFlowFrom(angle, pm, p_in, t_in) * (1.0 + 0.003 * rng.Normal());
    if (row == outliers[0] || row == outliers[1]) flow *= 1.08;
    const double spark = truth.MbtAdvance(w, pm) + p.spark_offset;
    const double torque = truth.BrakePower(w, pm, p.lambda, spark, true) / w;
    const double fuel = truth.FuelFlow(w, pm, p.lambda);
    const double exhaust_t = 900.0 + 120.0 * (pm - 50e3) / 200e3;  // K, logged only
    const auto z = RowNoise<14>(rng);
    text += fmt::format(
        "{:.1f},{:.2f},{:.3f},{:.3f},{:.3f},{:.2f},{:.2f},{:.3f},{:.2f},{:.2f},{:.1f},{:.2f},"
        "{:.4f},{:.2f},{:.2f},{:.4f}\n",
        w / kRpm, 100.0 * p.position + 0.05 * z[0], (pm + 100.0 * z[1]) * 1e-3, flow * 3600.0,
        (e.ambient_pressure + 50.0 * z[2]) * 1e-3, e.ambient_temperature + 0.1 * z[3] - 273.15,
        e.ambient_temperature + 0.2 * z[4] - 273.15, (p_in + 100.0 * z[5]) * 1e-3,
        t_in + 0.2 * z[6] - 273.15, (truth.ExhaustPressure(w, pm) + 300.0 * z[7]) * 1e-3,
        exhaust_t + 2.0 * z[8] - 273.15, truth.manifold_temperature + 0.2 * z[9] - 273.15,
        p.lambda + 0.002 * z[10], spark / kDeg + 0.1 * z[11], torque + 0.2 * z[12],
        InjectionTime(e, fuel * (1.0 + 0.002 * z[13]), w) * 1e3);
  }
  return text;
}

// 2. Motoring (fuel cut) points, 1000-6000 rpm by 500 at three positions below boost.
std::string BoostedMotoring(const TruthModel& truth, Random& rng) {
  const EngineSpec& e = truth.engine;
  std::string text = Header(
      {"mode: motoring (fuel cut); steady points averaged by the test cell", kBoostedGenerator},
      "engine_speed[rpm],throttle_position[%],manifold_pressure[kPa],air_mass_flow[kg/h],"
      "exhaust_pressure[kPa],brake_torque[N*m],injection_time[ms]");
  for (int rpm = 1000; rpm <= 6000; rpm += 500) {
    for (double u : {0.05, 0.20, 0.45}) {
      const double w = rpm * kRpm + 2.0 * kRpm * rng.Normal();
      const double angle = AngleAt(e, u);
      const double pm = truth.SteadyManifoldPressure(angle, w);
      const double torque = truth.BrakePower(w, pm, 1.0, 0.0, false) / w;
      const auto z = RowNoise<4>(rng);
      text += fmt::format("{:.1f},{:.2f},{:.3f},{:.3f},{:.2f},{:.2f},0\n", w / kRpm, 100.0 * u,
                          (pm + 100.0 * z[0]) * 1e-3,
                          truth.ThrottleFlow(angle, pm) * (1.0 + 0.003 * z[1]) * 3600.0,
                          (truth.ExhaustPressure(w, pm) + 300.0 * z[2]) * 1e-3, torque + 0.2 * z[3]);
    }
  }
  return text;
}

// 3. The road-load curve: where the speed settles against p6 n^3 at 10 positions.
std::string BoostedLoadCurve(const TruthModel& truth, Random& rng) {
  const EngineSpec& e = truth.engine;
  std::string text =
      Header({"synthetic road-load curve: dyno absorbing p6 n^3, steady points", kBoostedGenerator},
             "engine_speed[rpm],throttle_position[%],manifold_pressure[kPa],brake_torque[N*m],"
             "load_power[kW]");
  for (double u : {0.06, 0.09, 0.12, 0.16, 0.21, 0.27, 0.35, 0.45, 0.60, 0.80}) {
    const double angle = AngleAt(e, u);
    const double w = RoadLoadSpeed(truth, angle);
    const double p = truth.SteadyManifoldPressure(angle, w);
    const double power = truth.RoadLoad(w);
    const auto z = RowNoise<4>(rng);
    text += fmt::format("{:.1f},{:.2f},{:.3f},{:.2f},{:.4f}\n", (w + kRpm * z[0]) / kRpm,
                        100.0 * u, (p + 100.0 * z[1]) * 1e-3, power / w + 0.2 * z[2],
                        power * (1.0 + 0.003 * z[3]) * 1e-3);
  }
  return text;
}

// 4. A boosted transient run on a speed-controlled dyno, 100 Hz, 90 s: at each of 2000,
// 3000 and 4000 rpm (held by the dyno) the throttle steps and ramps between part load and
// wide open, into boost and out; the inlet and exhaust logged as they vary. It names no
// scenario: it is replayed with the dyno's speed and the throttle as logged (# replay: dyno),
// and its throttle transients with the varying inlet feed the manifold fit.
std::string BoostedTransients(const TruthModel& truth, Random& rng) {
  const EngineSpec& e = truth.engine;
  auto position = [](double t) {
    const double local = std::fmod(t, 30.0);
    const double steps[] = {0.15, 0.35, 0.70, 1.0, 0.25, 0.55};
    const double hold = steps[std::min<size_t>(5, static_cast<size_t>(local / 5.0))];
    return hold;
  };
  auto profile = [&](double t) {
    Command c;
    c.speed = (2000.0 + 1000.0 * std::min(2.0, std::floor(t / 30.0))) * kRpm;
    c.throttle = AngleAt(e, position(t));
    return c;
  };
  const std::vector<Sample> samples =
      Simulate(truth, 89.99, 100.0, profile, false, true, Noise{}, &rng);
  std::string text = Header(
      {"synthetic throttle transients of the turbocharged engine on a speed-controlled dyno: "
       "2000, 3000 and 4000 rpm held 30 s each, the throttle stepping 15-35-70-100-25-55 % "
       "every 5 s, into boost and out; 100 Hz",
       "replay: dyno", kBoostedGenerator},
      "time[s],engine_speed[rpm],throttle_position[%],manifold_pressure[kPa],air_mass_flow[g/s],"
      "throttle_inlet_pressure[kPa],throttle_inlet_temperature[K],exhaust_pressure[kPa],"
      "manifold_temperature[K],lambda[-],spark_advance[deg],brake_torque[N*m],"
      "injection_time[ms]");
  for (const Sample& x : samples) {
    text += fmt::format(
        "{:.2f},{:.1f},{:.3f},{:.3f},{:.4f},{:.3f},{:.2f},{:.3f},{:.2f},{:.4f},{:.2f},{:.2f},"
        "{:.4f}\n",
        x.t, x.speed / kRpm, 100.0 * Position(e, x.throttle), x.pm * 1e-3, x.flow * 1e3,
        x.inlet_pressure * 1e-3, x.inlet_temperature, x.exhaust_pressure * 1e-3, x.tm, x.lambda,
        x.spark / kDeg, x.torque, InjectionTime(e, x.fuel, std::max(x.speed, 1.0)) * 1e3);
  }
  return text;
}

}  // namespace

TruthModel BoostedTruth() {
  TruthModel truth;
  EngineSpec& e = truth.engine;
  e.name = "boosted-engine";
  e.provenance =
      "synthetic: generated by `mvemcal generate-dataset --engine boosted` from a known truth "
      "model (see README.md and truth.json); not measured on any engine";
  e.cylinders = 4;
  e.bore = 0.086;
  e.stroke = 0.086;
  e.compression_ratio = 9.5;
  e.manifold_volume = 0.002;
  e.manifold_temperature = 310.0;
  e.ambient_pressure = 98e3;
  e.ambient_temperature = 295.0;
  e.gas_constant = 287.0;
  e.gamma = 1.4;
  e.inertia = 0.15;
  e.throttle = {0.056, 0.007, 6.0 * kDeg, 90.0 * kDeg, true};
  e.fuel = {43e6, 14.67};
  e.injector = {3.2e-3, 0.45e-3, 1.0};
  truth.leak_area = 8e-6;
  truth.cd_closed = 0.60;
  truth.cd_gain = 0.24;
  truth.cd_scale_deg = 12.0;
  truth.ve_peak = 0.95;
  truth.ve_peak_krpm = 3.5;
  truth.ve_curvature = 0.012;
  truth.ve_residual = 0.10;
  truth.ve_residual_bar = 0.3;
  truth.ve_ripple = 0.015;
  truth.ve_ripple_krpm = 2.1;
  truth.eta_max = 0.40;
  truth.fmep0_bar = 0.50, truth.fmep1_bar = 0.12, truth.fmep2_bar = 0.030;
  truth.backpressure_pa = 15e3;
  truth.manifold_temperature = 310.0;
  truth.inertia = 0.15;
  truth.p6 = 0.30;
  truth.boost_pa = 150e3;
  truth.boost_onset = 0.45;
  truth.spool_krpm = 1.0;
  truth.intercooler_k_per_bar = 12.0;
  return truth;
}

namespace {

// manifest.json: which log feeds which slots.
nlohmann::json BoostedManifest() {
  return {
      {"engine", "engine.json"},
      {"logs",
       {{{"file", "throttle_map.csv"},
         {"kind", "steady points, boosted"},
         {"feeds", {"throttle", "pressure", "ve", "thermal", "spark"}}},
        {{"file", "motoring.csv"},
         {"kind", "steady points, fuel cut"},
         {"feeds", {"friction", "pumping"}}},
        {{"file", "load_curve.csv"}, {"kind", "steady points"}, {"feeds", {"load"}}},
        {{"file", "transients.csv"},
         {"kind", "time series, speed-controlled dyno, boosted"},
         {"feeds", {"manifold", "validation"}}}}}};
}

// truth.json: the truth model's coefficients, with the seed the data were drawn with.
nlohmann::json BoostedTruthJson(const TruthModel& truth, uint64_t seed) {
  const EngineSpec& e = truth.engine;
  return {
      {"seed", seed},
      {"throttle",
       {{"bore_m", e.throttle.bore},
        {"pin_diameter_m", e.throttle.pin_diameter},
        {"closed_angle_deg", e.throttle.closed_angle / kDeg},
        {"open_angle_deg", e.throttle.open_angle / kDeg},
        {"leak_area_m2", truth.leak_area},
        {"cd_closed", truth.cd_closed},
        {"cd_gain", truth.cd_gain},
        {"cd_scale_deg", truth.cd_scale_deg},
        {"flow", "isentropic orifice from the throttle inlet state, gamma 1.4"}}},
      {"boost",
       {{"form",
         "P_in = P0 + boost_pa clamp((u - onset) / (1 - onset), 0, 1) (1 - exp(-max(n - 1, "
         "0) / spool_krpm)), u the throttle position; T_in = T0 + k (P_in - P0) / 1 bar"},
        {"boost_pa", truth.boost_pa},
        {"onset", truth.boost_onset},
        {"spool_krpm", truth.spool_krpm},
        {"intercooler_k_per_bar", truth.intercooler_k_per_bar}}},
      {"volumetric_efficiency",
       {{"peak", truth.ve_peak},
        {"n_peak_krpm", truth.ve_peak_krpm},
        {"curv", truth.ve_curvature},
        {"residual", truth.ve_residual},
        {"residual_bar", truth.ve_residual_bar},
        {"ripple", truth.ve_ripple},
        {"ripple_krpm", truth.ve_ripple_krpm}}},
      {"indicated_efficiency", {{"eta_max", truth.eta_max}}},
      {"friction",
       {{"f0_bar", truth.fmep0_bar}, {"f1_bar", truth.fmep1_bar}, {"f2_bar", truth.fmep2_bar}}},
      {"pumping",
       {{"form", "(P_exh - Pm) V_d n_rev/2, P_exh = P0 + b (m_e/0.08)^2 (turbine)"},
        {"backpressure_pa", truth.backpressure_pa}}},
      {"manifold_temperature_K", truth.manifold_temperature},
      {"manifold_volume_m3", e.manifold_volume},
      {"inertia_kgm2", truth.inertia},
      {"load_p6_kW_per_krpm3", truth.p6},
      {"injector",
       {{"static_flow_kg_s", e.injector.static_flow},
        {"dead_time_s", e.injector.dead_time},
        {"pulses_per_cycle", e.injector.pulses_per_cycle}}},
      {"outliers", "throttle_map.csv data rows 40 and 101: +8 % air flow"}};
}

// README.md: what the campaign is, and that it is synthetic.
std::string BoostedReadme(const TruthModel& truth, uint64_t seed) {
  return fmt::format(R"(# boosted-engine: a synthetic turbocharged campaign

**These data are synthetic.** No engine was measured. They were written by
`mvemcal generate-dataset --engine boosted --out datasets/boosted-engine --seed {seed}` from
a known truth model (`truth.json`); rerunning it reproduces every file byte for byte.

A 2.0 L turbocharged engine (4 cylinders, 86 x 86 mm, compression ratio 9.5, manifold
2 L, ambient 98 kPa and 295 K) as a turbocharged engine's test cell delivers it:

- the throttle is logged as a position in % and engine.json gives no throttle geometry;
- the pressure and temperature upstream of the throttle (after the intercooler) and the
  exhaust pressure are logged; the map reaches about 240 kPa in the manifold;
- fuel is logged as injection time, with the injectors in engine.json (3.2 g/s static
  flow, 0.45 ms dead time, one pulse per cycle);
- the throttle transients run on a speed-controlled dyno: they give the manifold volume,
  not the inertia (engine.json's).

The truth is the reference engine's (see datasets/reference-engine/README.md) with other
coefficients, a boost pressure P_in = P0 + {boost:g} kPa x (position past {onset:g} of the
travel) x (1 - exp(-(n - 1 krpm) / {spool:g} krpm)), an intercooler leaving {ic:g} K per bar of
boost, and a turbine back pressure P0 + {bp:g} kPa (m_e / 0.08 kg/s)^2.

| file | kind | what it holds | feeds |
|---|---|---|---|
| throttle_map.csv | steady points | 1500-5500 rpm by 500 x 14 positions at lambda 1 and MBT, lambda 0.9 / 1.1 and spark -6 / +3 deg at 12 points; two +8 % flow outliers (data rows 40 and 101) | throttle, pressure, ve, thermal, spark |
| motoring.csv | steady points, fuel cut | 1000-6000 rpm by 500 at 5, 20 and 45 % | friction, pumping |
| load_curve.csv | steady points | road-load dyno p6 n^3, 10 positions | load |
| transients.csv | 100 Hz time series | speed-controlled dyno at 2000, 3000, 4000 rpm, 30 s each, the throttle stepping 15-35-70-100-25-55 % every 5 s: into boost and out | manifold, validation (replayed with its speed and throttle) |
)",
                     fmt::arg("seed", seed), fmt::arg("boost", truth.boost_pa * 1e-3),
                     fmt::arg("onset", truth.boost_onset), fmt::arg("spool", truth.spool_krpm),
                     fmt::arg("ic", truth.intercooler_k_per_bar),
                     fmt::arg("bp", truth.backpressure_pa * 1e-3));
}

}  // namespace

void WriteBoostedCampaign(const std::string& directory, uint64_t seed) {
  // Whole or not at all, and only over a dataset generated before (StagedDirectory).
  StagedDirectory staged(directory, StagedDirectory::Kind::kDataset);
  const TruthModel truth = BoostedTruth();
  const EngineSpec& e = truth.engine;
  Random rng(seed);
  auto write = [&](const std::string& name, const std::string& text) {
    WriteFileAtomically((staged.path() / name).string(), text);
  };
  write("throttle_map.csv", BoostedMap(truth, rng));
  write("motoring.csv", BoostedMotoring(truth, rng));
  write("load_curve.csv", BoostedLoadCurve(truth, rng));
  write("transients.csv", BoostedTransients(truth, rng));
  // engine.json as the user knows the engine: no throttle geometry (a position sensor).
  nlohmann::json engine = EngineSpecToJson(e);
  engine.erase("throttle");
  write("engine.json", engine.dump(2) + "\n");
  write("manifest.json", BoostedManifest().dump(2) + "\n");
  write("truth.json", BoostedTruthJson(truth, seed).dump(2) + "\n");
  write("README.md", BoostedReadme(truth, seed));
  staged.Commit();
}

}  // namespace mvemcal::synth
