#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "data/synth/campaign_readme.h"
#include "data/synth/reference_engine.h"
#include "data/synth/test_cell.h"
#include "model/common/atomic_file.h"
#include "model/common/staged_directory.h"

namespace mvemcal::synth {

void WriteReferenceCampaign(const std::string& directory, uint64_t seed) {
  TruthModel truth;
  truth.engine = ReferenceEngineSpec();
  WriteCampaign(directory, seed, truth);
}

namespace {

void WriteThrottleSweeps(const TruthModel& truth, Random& rng, const Writer& write) {
  const EngineSpec& e = truth.engine;
  // 1. Throttle sweep, chapter 6: 7 to 90 deg by 1 deg at four speeds, a table of steady
  // points (averaged by the cell: noise 0.3 % on flow, 0.1 kPa), with two gross outliers.
  std::string sweep = Header({"synthetic throttle sweep (thesis chapter 6), steady points "
                              "averaged by the test cell",
                              "generator: mvemcal generate-dataset (truth in truth.json)"},
                             "engine_speed[rpm],throttle_angle[deg],manifold_pressure[kPa],"
                             "air_mass_flow[g/s],ambient_pressure[kPa],ambient_temperature[K],"
                             "manifold_temperature[K]");
  std::string liu = "N,alpha,p_im,m_dot_at,p_amb,T_amb,T_im,operator_note\n";
  const int outlier_rows[] = {57, 203};
  int row = 0;
  for (double rpm : {1500.0, 2500.0, 3500.0, 4500.0}) {
    for (int deg = 7; deg <= 90; ++deg, ++row) {
      const double speed = rpm * kRpm + 2.0 * kRpm * rng.Normal();
      const double angle = deg * kDeg;
      const double pm_true = truth.SteadyManifoldPressure(angle, speed);
      double flow = truth.ThrottleFlow(angle, pm_true) * (1.0 + 0.003 * rng.Normal());
      if (row == outlier_rows[0] || row == outlier_rows[1]) flow *= 1.08;
      const double pm = pm_true + 100.0 * rng.Normal();
      const double p0 = e.ambient_pressure + 50.0 * rng.Normal();
      const double t0 = e.ambient_temperature + 0.1 * rng.Normal();
      const double tm = truth.manifold_temperature + 0.2 * rng.Normal();
      const std::string n_s = fmt::format("{:.2f}", speed / kRpm);
      const std::string pm_s = fmt::format("{:.4f}", pm * 1e-3);
      const std::string flow_s = fmt::format("{:.5f}", flow * 1e3);
      const std::string p0_s = fmt::format("{:.3f}", p0 * 1e-3);
      const std::string t0_s = fmt::format("{:.2f}", t0);
      const std::string tm_s = fmt::format("{:.2f}", tm);
      sweep += fmt::format("{},{},{},{},{},{},{}\n", n_s, deg, pm_s, flow_s, p0_s, t0_s, tm_s);
      // The same points as a foreign (LiU-style) log: speed in rev/s, throttle as a fraction
      // of its travel, pressures in Pa, flow in kg/s; exact decimal conversions of the
      // canonical file's text, so both load to the same SI values.
      liu += fmt::format("{:.10g},{:.12g},{:.10g},{:.10g},{:.10g},{},{},\"ok, steady\"\n",
                         std::stod(n_s) / 60.0, (deg - 7.0) / 83.0, std::stod(pm_s) * 1e3,
                         std::stod(flow_s) * 1e-3, std::stod(p0_s) * 1e3, t0_s, tm_s);
    }
  }
  write("throttle_sweep.csv", sweep);
  write("throttle_sweep_liu.csv", liu);
  write("throttle_sweep_liu.columns.json",
        nlohmann::json({
                           {"engine_speed", {{"column", "N"}, {"unit", "rev/s"}}},
                           {"throttle_position", {{"column", "alpha"}, {"unit", "-"}}},
                           {"manifold_pressure", {{"column", "p_im"}, {"unit", "Pa"}}},
                           {"air_mass_flow", {{"column", "m_dot_at"}, {"unit", "kg/s"}}},
                           {"ambient_pressure", {{"column", "p_amb"}, {"unit", "Pa"}}},
                           {"ambient_temperature", {{"column", "T_amb"}, {"unit", "K"}}},
                           {"manifold_temperature", {{"column", "T_im"}, {"unit", "K"}}},
                       })
                .dump(2) +
            "\n");
}

void WriteSpeedLoadMap(const TruthModel& truth, Random& rng, const Writer& write) {
  const EngineSpec& e = truth.engine;
  // 2. Speed x load map, raw 10 Hz: 6 speeds x 7 throttle positions at lambda 1 and MBT, then
  // lambda 0.9 / 1.1 and spark -8 / +4 deg from MBT at 9 points.
  std::vector<MapPoint> map;
  const double positions[] = {0.04, 0.08, 0.14, 0.24, 0.40, 0.62, 1.0};
  for (int rpm = 1000; rpm <= 6000; rpm += 1000) {
    for (double pos : positions) {
      map.push_back({rpm * kRpm, e.throttle.closed_angle +
                                     pos * (e.throttle.open_angle - e.throttle.closed_angle)});
    }
  }
  for (double rpm : {2000.0, 3500.0, 5000.0}) {
    for (double pos : {0.14, 0.40, 1.0}) {
      const double angle =
          e.throttle.closed_angle + pos * (e.throttle.open_angle - e.throttle.closed_angle);
      map.push_back({rpm * kRpm, angle, 0.9, 0.0});
      map.push_back({rpm * kRpm, angle, 1.1, 0.0});
      map.push_back({rpm * kRpm, angle, 1.0, -8.0 * kDeg});
      map.push_back({rpm * kRpm, angle, 1.0, 4.0 * kDeg});
    }
  }
  const GeneratedLog map_log =
      GenerateMapTimeSeries(truth, map, 2.0, 12.0, 10.0, true, &rng, "speed_load_map.csv");
  write(map_log.file_name, map_log.text);
}

void WriteMotoring(const TruthModel& truth, Random& rng, const Writer& write) {
  // 3. Motoring (fuel cut), raw 10 Hz: 1000-6000 rpm by 500 at three throttle angles.
  std::vector<MapPoint> motoring;
  for (int rpm = 1000; rpm <= 6000; rpm += 500) {
    for (double deg : {10.0, 30.0, 90.0}) motoring.push_back({rpm * kRpm, deg * kDeg});
  }
  const GeneratedLog motoring_log =
      GenerateMapTimeSeries(truth, motoring, 2.0, 8.0, 10.0, false, &rng, "motoring.csv");
  write(motoring_log.file_name, motoring_log.text);
}

void WriteLoadCurve(const TruthModel& truth, Random& rng, const Writer& write) {
  // 4. Road-load curve: the dyno absorbs p6 n^3; at each throttle angle the speed settles where
  // brake power meets it. Steady points.
  std::string load = Header({"synthetic road-load curve: dyno absorbing p6 n^3, steady points",
                             "generator: mvemcal generate-dataset (truth in truth.json)"},
                            "engine_speed[rpm],throttle_angle[deg],manifold_pressure[kPa],"
                            "brake_torque[N*m],load_power[kW]");
  for (double deg : {12.0, 15.0, 18.0, 22.0, 27.0, 33.0, 40.0, 50.0, 65.0, 90.0}) {
    const double angle = deg * kDeg;
    const double w = RoadLoadSpeed(truth, angle);
    const double p = truth.SteadyManifoldPressure(angle, w);
    const double power = truth.RoadLoad(w);
    const auto z = RowNoise<4>(rng);
    load += fmt::format("{:.1f},{:.1f},{:.3f},{:.2f},{:.4f}\n", (w + kRpm * z[0]) / kRpm, deg,
                        (p + 100.0 * z[1]) * 1e-3, power / w + 0.2 * z[2],
                        power * (1.0 + 0.003 * z[3]) * 1e-3);
  }
  write("load_curve.csv", load);
}

void WriteThrottleSteps(const TruthModel& truth, Random& rng, const Writer& write) {
  // 5. Throttle steps at 2500 rpm, 100 Hz: manifold filling dynamics.
  {
    std::vector<Command> steps;
    for (double deg : {10.0, 25.0, 15.0, 40.0, 12.0, 70.0}) {
      Command c;
      c.speed = 2500 * kRpm;
      c.throttle = deg * kDeg;
      steps.push_back(c);
    }
    auto profile = [steps](double t) {
      return steps[std::min(steps.size() - 1, static_cast<size_t>(t / 5.0))];
    };
    const std::vector<Sample> s =
        Simulate(truth, 29.99, 100.0, profile, false, true, Noise{}, &rng);
    std::string text =
        Header({"synthetic throttle steps at 2500 rpm (speed held by the dyno), "
                "100 Hz: manifold dynamics",
                "generator: mvemcal generate-dataset (truth in truth.json)"},
               "time[s],engine_speed[rpm],throttle_angle[deg],manifold_pressure[kPa],"
               "air_mass_flow[g/s],manifold_temperature[K]");
    for (const Sample& x : s) {
      text += fmt::format("{:.2f},{:.1f},{:.3f},{:.3f},{:.4f},{:.2f}\n", x.t, x.speed / kRpm,
                          x.throttle / kDeg, x.pm * 1e-3, x.flow * 1e3, x.tm);
    }
    write("throttle_steps.csv", text);
  }
}

void WriteLoadSteps(const TruthModel& truth, Random& rng, const Writer& write) {
  // 6. Load steps on the road-load dyno at a fixed 25 deg throttle, 50 Hz: crankshaft dynamics.
  {
    auto profile = [](double t) {
      Command c;
      c.throttle = 25.0 * kDeg;
      const double torques[] = {0.0, 20.0, 0.0, 35.0, 10.0};
      c.extra_load_torque = torques[std::min<size_t>(4, static_cast<size_t>(t / 8.0))];
      return c;
    };
    // Start at the speed where the road load balances 25 deg.
    const double angle = 25.0 * kDeg;
    const double w0 = RoadLoadSpeed(truth, angle);
    auto start = [profile, w0](double t) {
      Command c = profile(t);
      c.speed = w0;  // initial speed only; road-load mode integrates it
      return c;
    };
    const std::vector<Sample> s = Simulate(truth, 39.98, 50.0, start, true, true, Noise{}, &rng);
    std::string text =
        Header({"synthetic load steps on a road-load dyno (p6 n^3 plus torque "
                "steps) at 25 deg throttle, 50 Hz: crankshaft dynamics",
                "generator: mvemcal generate-dataset (truth in truth.json)"},
               "time[s],engine_speed[rpm],throttle_angle[deg],manifold_pressure[kPa],"
               "brake_torque[N*m],load_power[kW]");
    for (const Sample& x : s) {
      text += fmt::format("{:.2f},{:.1f},{:.3f},{:.3f},{:.2f},{:.4f}\n", x.t, x.speed / kRpm,
                          x.throttle / kDeg, x.pm * 1e-3, x.torque, x.load_power * 1e-3);
    }
    write("load_steps.csv", text);
  }
}

std::vector<std::string> WriteValidationRuns(const TruthModel& truth, Random& rng,
                                             const Writer& write) {
  // 7. Validation runs, 10 Hz: the thesis' chapter-6 scenario driven on the truth engine by
  // the cell's own speed controller on a road-load dyno (p6 n^3): 2000 rpm, a setpoint step
  // at 60 s to 3000 / 3500 / 4000 / 5000 rpm, +5 kW of load at 100 s, 120 s; the sensors and
  // lags of every other log. What `validate` and `run` hold the fitted model to.
  std::vector<std::string> validation_files;
  for (double rpm : {3000.0, 3500.0, 4000.0, 5000.0}) {
    const double w0 = 2000.0 * kRpm, w1 = rpm * kRpm;
    const double start_angle = RoadLoadAngle(truth, w0);  // the controller's start
    auto profile = [&](double t) {
      Command c;
      c.speed = t < 60.0 ? w0 : w1;
      c.throttle = start_angle;
      c.extra_load_power = t < 100.0 ? 0.0 : 5000.0;
      return c;
    };
    const std::string name = fmt::format("{:g} rpm", rpm);
    const std::string text = ControlledRunText(
        truth, 120.0, profile, false,
        {"scenario: " + name,
         fmt::format("synthetic validation run (thesis chapter 6): 2000 rpm, a speed "
                     "setpoint step to {} at 60 s, +5 kW of dyno load at 100 s; the "
                     "cell's PI speed controller on the throttle, road-load dyno, 10 Hz",
                     name),
         "generator: mvemcal generate-dataset (truth in truth.json)"},
        &rng);
    validation_files.push_back(fmt::format("chapter6_{:g}rpm.csv", rpm));
    write(validation_files.back(), text);
  }
  return validation_files;
}

void WriteDriveCycle(const TruthModel& truth, Random& rng, const Writer& write,
                     std::vector<std::string>* validation_files) {
  // 8. A drive-cycle-like validation run, 10 Hz, 160 s: the speed setpoint ramps between
  // 2000 and 4800 rpm while the dyno's extra load swings between 0 and 5 kW with it, the same
  // cell controller and sensors. It names no scenario: `validate` replays its setpoint and
  // measured load (data/scenario/replay.h).
  {
    struct Knot {
      double t, rpm;
    };
    static const Knot knots[] = {{0, 2000},   {10, 2000},  {20, 3200},  {35, 3200},  {45, 4200},
                                 {60, 4200},  {70, 2500},  {85, 2500},  {100, 4800}, {115, 4800},
                                 {125, 3000}, {140, 3000}, {150, 2200}, {160, 2200}};
    auto setpoint = [](double t) {
      size_t k = 1;
      while (k + 1 < std::size(knots) && knots[k].t < t) ++k;
      const Knot& a = knots[k - 1];
      const Knot& b = knots[k];
      const double w = std::min(std::max((t - a.t) / (b.t - a.t), 0.0), 1.0);
      return (a.rpm + w * (b.rpm - a.rpm)) * kRpm;
    };
    const double start_angle = RoadLoadAngle(truth, setpoint(0.0));
    auto profile = [&](double t) {
      Command c;
      c.speed = setpoint(t);
      c.throttle = start_angle;
      c.extra_load_power = 2500.0 * (1.0 - std::cos(2.0 * kPi * t / 60.0));
      return c;
    };
    const std::string text = ControlledRunText(
        truth, 160.0, profile, true,
        {"synthetic validation run, drive-cycle-like: the speed setpoint ramps between "
         "2000 and 4800 rpm while the extra dyno load swings 0-5 kW (2.5 kW (1 - cos(2 pi "
         "t / 60 s))) on the road load p6 n^3; the cell's PI speed controller on the "
         "throttle, 10 Hz",
         "replay: speed", "generator: mvemcal generate-dataset (truth in truth.json)"},
        &rng);
    validation_files->push_back("drive_cycle.csv");
    write(validation_files->back(), text);
  }
}

}  // namespace

void WriteCampaign(const std::string& directory, uint64_t seed, const TruthModel& truth,
                   CampaignParts parts) {
  // Whole or not at all, and only over a dataset generated before (StagedDirectory).
  StagedDirectory staged(directory, StagedDirectory::Kind::kDataset);
  Random rng(seed);
  auto write = [&](const std::string& name, const std::string& text) {
    WriteFileAtomically((staged.path() / name).string(), text);
  };
  // In this order: each log draws its noise from the one generator after the one before.
  WriteThrottleSweeps(truth, rng, write);
  WriteSpeedLoadMap(truth, rng, write);
  WriteMotoring(truth, rng, write);
  WriteLoadCurve(truth, rng, write);
  std::vector<std::string> validation_files;
  if (parts == CampaignParts::kAll) {
    WriteThrottleSteps(truth, rng, write);
    WriteLoadSteps(truth, rng, write);
    validation_files = WriteValidationRuns(truth, rng, write);
    WriteDriveCycle(truth, rng, write, &validation_files);
  }
  WriteDescription(truth, seed, parts, validation_files, write);
  staged.Commit();
}

}  // namespace mvemcal::synth
