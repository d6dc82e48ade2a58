#include "data/synth/campaign_readme.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

namespace mvemcal::synth {

namespace {

// engine.json, manifest.json (with the validation runs), truth.json and README.md.
// README.md: the campaign, its logs and the truth's equations with their coefficients.
void WriteDatasetReadme(const TruthModel& truth, uint64_t seed, const Writer& write) {
  write("README.md",
        fmt::format(R"(# reference-engine: a synthetic dyno campaign

**These data are synthetic.** No engine was measured. They were written by
`mvemcal generate-dataset --out datasets/reference-engine --seed {seed}` from a known truth
model, so every fitted number can be checked against the truth below (and `truth.json`).
Rerunning the command reproduces every file byte for byte; a test checks that.

The engine is the thesis' chapter-6 engine: 4 cylinders, bore 85 mm, stroke 100 mm
(2.27 L), compression ratio 9.8, throttle bore 64 mm with an 8 mm pin, closed at 7 deg and
wide open at 90 deg, manifold 4 L, gasoline (43 MJ/kg, 14.67), ambient 100 kPa and 298 K.

## The truth (richer than every candidate form)

- Throttle: the physical Moskwa area (4.4-4.6) plus a leakage area of {leak:g} m^2, a
  discharge coefficient rising with the opening,
  C_d = {cd0:g} + {cdg:g} (1 - exp(-(phi - 7 deg) / {cds:g} deg)), and isentropic compressible
  flow (4.8, gamma 1.4) from 100 kPa, 298 K. Not a product M_thr g(phi) f(Pm/P0).
- Volumetric efficiency over speed n [krpm] and pressure pm [bar]:
  ({vp:g} - {vc:g} (n - {vn:g})^2)(1 - {vr:g} exp(-pm / {vrb:g})) + {vrip:g} sin(2 pi n / {vrk:g} + 0.6),
  a tuning ripple no regression of the literature has. Manifold temperature {tm:g} K.
- Indicated efficiency: {eta:g} (1 - 0.30 n^-0.85)(0.90 + 0.22 pm - 0.12 pm^2)
  (1 - k (lambda - 1.05)^2)(1 - 0.0004 (spark - mbt)^2), k = 1.6 rich and 0.8 lean,
  mbt = 12 + 5 n - 10 pm [deg].
- Friction: FMEP = {f0:g} + {f1:g} n + {f2:g} n^2 bar, P = FMEP V_d n_rev / 2.
- Pumping: (P_exh - Pm) V_d n_rev / 2 with P_exh = P0 + {bp:g} Pa (m_e / 0.08 kg/s)^2.
- Dyno road load p6 n^3 with p6 = {p6:g} kW/krpm^3; crankshaft inertia {inertia:g} kg*m^2.
- Sensors: noise of 1 % on air flow, 0.3 kPa on pressure, 5 rpm on speed, 0.4 N*m on torque,
  0.005 on lambda, 0.2 deg on spark; 0.4 % of flow samples are gross outliers (+/- 15 %); the
  flow meter lags by a first-order 0.25 s, the throttle actuator by 0.03 s. Tables of steady
  points are averaged by the cell (0.3 % on flow, 0.1 kPa), with two outliers (+8 % flow) in
  the sweep, at data rows 58 and 204.

## The logs

| file | kind | what it holds | feeds |
|---|---|---|---|
| throttle_sweep.csv | steady points | 7 to 90 deg by 1 deg at 1500, 2500, 3500, 4500 rpm (the seed's chapter-6 sweep) | throttle, pressure |
| throttle_sweep_liu.csv | steady points | the same points with foreign names and units (N in rev/s, alpha as a fraction, pressures in Pa, flow in kg/s), a quoted comment column; map in throttle_sweep_liu.columns.json | throttle, pressure |
| speed_load_map.csv | raw 10 Hz time series | 6 speeds (1000-6000 rpm) x 7 throttle positions at lambda 1 and MBT, then lambda 0.9 / 1.1 and spark -8 / +4 deg from MBT at 9 points; 2 s ramps, 12 s holds | ve, thermal, friction, pumping (jointly) |
| motoring.csv | raw 10 Hz time series, fuel cut | 1000-6000 rpm by 500 at 10, 30 and 90 deg; brake torque < 0 | friction, pumping |
| load_curve.csv | steady points | road-load dyno: speed settles where brake power meets p6 n^3, 10 throttle angles | load |
| throttle_steps.csv | 100 Hz time series | throttle steps 10-25-15-40-12-70 deg every 5 s at 2500 rpm | manifold dynamics |
| load_steps.csv | 50 Hz time series | road-load dyno at 25 deg with load-torque steps 0-20-0-35-10 N*m every 8 s | crankshaft dynamics |
| chapter6_3000rpm.csv ... chapter6_5000rpm.csv | 10 Hz time series | the thesis' chapter-6 scenario on the truth engine: 2000 rpm, a speed setpoint step at 60 s to 3000 / 3500 / 4000 / 5000 rpm, +5 kW of dyno load at 100 s, 120 s; the cell's PI speed controller (0.03 deg/rpm, 0.03 deg/(rpm s)) on the throttle, road-load dyno p6 n^3 | validation (table 6.1, transient errors) |
| drive_cycle.csv | 10 Hz time series | a drive-cycle-like run, 160 s: the speed setpoint (logged) ramps between 2000 and 4800 rpm while the extra dyno load swings 0-5 kW, the same cell controller and road-load dyno | validation (replayed: its setpoint and measured load drive the model) |

`manifest.json` says which log feeds which slot; `mvemcal inspect LOG --engine engine.json`
shows the columns, ranges, steady-state windows and the slots each log can feed.
)",
                    fmt::arg("seed", seed), fmt::arg("leak", truth.leak_area),
                    fmt::arg("cd0", truth.cd_closed), fmt::arg("cdg", truth.cd_gain),
                    fmt::arg("cds", truth.cd_scale_deg), fmt::arg("vp", truth.ve_peak),
                    fmt::arg("vc", truth.ve_curvature), fmt::arg("vn", truth.ve_peak_krpm),
                    fmt::arg("vr", truth.ve_residual), fmt::arg("vrb", truth.ve_residual_bar),
                    fmt::arg("vrip", truth.ve_ripple), fmt::arg("vrk", truth.ve_ripple_krpm),
                    fmt::arg("tm", truth.manifold_temperature), fmt::arg("eta", truth.eta_max),
                    fmt::arg("f0", truth.fmep0_bar), fmt::arg("f1", truth.fmep1_bar),
                    fmt::arg("f2", truth.fmep2_bar), fmt::arg("bp", truth.backpressure_pa),
                    fmt::arg("p6", truth.p6), fmt::arg("inertia", truth.inertia)));
}

}  // namespace

void WriteDescription(const TruthModel& truth, uint64_t seed, CampaignParts parts,
                      const std::vector<std::string>& validation_files, const Writer& write) {
  const EngineSpec& e = truth.engine;
  nlohmann::json engine = EngineSpecToJson(e);
  write("engine.json", engine.dump(2) + "\n");
  nlohmann::json manifest = {
      {"engine", "engine.json"},
      {"logs",
       {{{"file", "throttle_sweep.csv"},
         {"kind", "steady points"},
         {"feeds", {"throttle", "pressure"}}},
        {{"file", "throttle_sweep_liu.csv"},
         {"kind", "steady points, foreign names"},
         {"columns", "throttle_sweep_liu.columns.json"},
         {"feeds", {"throttle", "pressure"}}},
        {{"file", "speed_load_map.csv"},
         {"kind", "time series"},
         {"feeds", {"ve", "thermal", "friction", "pumping"}}},
        {{"file", "motoring.csv"},
         {"kind", "time series, fuel cut"},
         {"feeds", {"friction", "pumping"}}},
        {{"file", "load_curve.csv"}, {"kind", "steady points"}, {"feeds", {"load"}}}}}};
  if (parts == CampaignParts::kAll) {
    manifest["logs"].push_back(
        {{"file", "throttle_steps.csv"}, {"kind", "time series"}, {"feeds", {"manifold"}}});
    manifest["logs"].push_back(
        {{"file", "load_steps.csv"}, {"kind", "time series"}, {"feeds", {"rotational"}}});
  }
  for (const std::string& f : validation_files) {
    manifest["logs"].push_back(
        {{"file", f}, {"kind", "time series, validation run"}, {"feeds", {"validation"}}});
  }
  write("manifest.json", manifest.dump(2) + "\n");
  const nlohmann::json truth_json = {
      {"seed", seed},
      {"throttle",
       {{"area", "Moskwa (4.4-4.6) + leak"},
        {"leak_area_m2", truth.leak_area},
        {"cd", "cd_closed + cd_gain (1 - exp(-(phi - phi0)/cd_scale_deg))"},
        {"cd_closed", truth.cd_closed},
        {"cd_gain", truth.cd_gain},
        {"cd_scale_deg", truth.cd_scale_deg},
        {"flow", "isentropic orifice, gamma 1.4"}}},
      {"volumetric_efficiency",
       {{"form",
         "(peak - curv (n - n_peak)^2) (1 - residual exp(-pm/residual_bar)) + ripple "
         "sin(2 pi n / ripple_krpm + 0.6); n in krpm, pm in bar"},
        {"peak", truth.ve_peak},
        {"n_peak_krpm", truth.ve_peak_krpm},
        {"curv", truth.ve_curvature},
        {"residual", truth.ve_residual},
        {"residual_bar", truth.ve_residual_bar},
        {"ripple", truth.ve_ripple},
        {"ripple_krpm", truth.ve_ripple_krpm}}},
      {"indicated_efficiency",
       {{"form",
         "eta_max (1 - 0.30 n^-0.85)(0.90 + 0.22 pm - 0.12 pm^2)(1 - k (lambda - 1.05)^2)"
         "(1 - 0.0004 (spark - mbt)^2), k = 1.6 rich / 0.8 lean, mbt = 12 + 5 n - 10 pm deg"},
        {"eta_max", truth.eta_max}}},
      {"friction",
       {{"form", "FMEP (f0 + f1 n + f2 n^2) bar, P = FMEP V_d n_rev/2"},
        {"f0_bar", truth.fmep0_bar},
        {"f1_bar", truth.fmep1_bar},
        {"f2_bar", truth.fmep2_bar}}},
      {"pumping",
       {{"form", "(P_exh - Pm) V_d n_rev/2, P_exh = P0 + b (m_e/0.08)^2"},
        {"backpressure_pa", truth.backpressure_pa}}},
      {"manifold_temperature_K", truth.manifold_temperature},
      {"manifold_volume_m3", e.manifold_volume},
      {"inertia_kgm2", truth.inertia},
      {"load_p6_kW_per_krpm3", truth.p6},
      {"noise",
       {{"flow", "1 % (0.3 % in averaged tables)"},
        {"manifold_pressure", "0.3 kPa (0.1)"},
        {"speed", "5 rpm"},
        {"torque", "0.4 N*m"},
        {"lambda", 0.005},
        {"flow_outliers", "0.4 % of samples +/- 15 %; rows 58 and 204 of the sweep +8 %"},
        {"flow_sensor_lag_s", 0.25},
        {"throttle_actuator_lag_s", 0.03}}}};
  write("truth.json", truth_json.dump(2) + "\n");
  if (parts == CampaignParts::kAll) WriteDatasetReadme(truth, seed, write);  // of all the logs
}

}  // namespace mvemcal::synth
