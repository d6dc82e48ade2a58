#pragma once
// The truth model of the bundled synthetic dyno campaign (datasets/reference-engine/) and
// its generator. The truth is deliberately richer than every candidate form of the
// literature, so that fitting and comparing forms is a real question:
// - throttle: physical Moskwa area plus a leakage area, an angle-dependent discharge
//   coefficient, isentropic compressible flow (not any g x f product);
// - volumetric efficiency: a surface over speed and pressure with a tuning ripple in speed;
// - indicated efficiency: speed, pressure, lambda (asymmetric) and spark relative to an MBT
//   schedule;
// - friction from an FMEP polynomial, pumping from the pressure difference across the
//   engine with exhaust back pressure rising with flow;
// - sensors: Gaussian noise (about 1 % on flow, 0.3 kPa on pressure, 5 rpm on speed), a few
//   gross flow outliers, and a first-order lag on the flow meter in time series.
// Random numbers: std::mt19937_64 (its output is fixed by the C++ standard) with our own
// uniform and Box-Muller normal, so a seed reproduces the files byte for byte.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "model/engine/engine_spec.h"

namespace mvemcal::synth {

// The truth, SI unless named otherwise. Defaults are the bundled campaign's.
struct TruthModel {
  EngineSpec engine;           // geometry and constants as the user knows them
  double leak_area = 1.2e-5;   // m^2, idle bypass and plate clearance
  double cd_closed = 0.62;     // discharge coefficient near closure
  double cd_gain = 0.20;       // rise of C_d with opening ...
  double cd_scale_deg = 15.0;  // ... over this many degrees
  double ve_peak = 0.92;       // eta_v at the tuned speed, wide open
  double ve_peak_krpm = 3.8;
  double ve_curvature = 0.010;    // 1/krpm^2
  double ve_residual = 0.11;      // loss of eta_v at low pressure (residual gas) ...
  double ve_residual_bar = 0.25;  // ... decaying over this pressure
  double ve_ripple = 0.018;       // tuning ripple amplitude ...
  double ve_ripple_krpm = 1.7;    // ... and period in speed
  double eta_max = 0.395;
  double fmep0_bar = 0.55, fmep1_bar = 0.11, fmep2_bar = 0.028;  // FMEP in krpm
  double backpressure_pa = 8e3;         // exhaust back pressure at 0.08 kg/s, quadratic in flow
  double manifold_temperature = 305.0;  // K
  double inertia = 0.2;                 // kg*m^2
  double p6 = 0.42;                     // kW/krpm^3, dyno road-load coefficient
  // Boost (a turbocharged engine; 0: naturally aspirated, the throttle sees the ambient):
  // the pressure upstream of the throttle rises above ambient by boost_pa x (opening past
  // boost_onset, as a fraction of the rest of the travel) x (1 - exp(-(n - 1 krpm) /
  // spool_krpm)): the wastegate closes as the driver asks for more, the turbine spools up
  // with speed; the intercooler leaves intercooler_k_per_bar of heating per bar of boost.
  double boost_pa = 0.0;
  double boost_onset = 0.45;
  double spool_krpm = 1.0;
  double intercooler_k_per_bar = 12.0;

  double DischargeCoefficient(double throttle_angle) const;
  // The throttle's upstream state at an operating point (the ambient without boost).
  double InletPressure(double throttle_angle, double speed) const;     // Pa
  double InletTemperature(double throttle_angle, double speed) const;  // K
  double ExhaustPressure(double speed, double manifold_pressure) const;  // Pa
  // From the ambient, and from a given upstream state.
  double ThrottleFlow(double throttle_angle, double manifold_pressure) const;  // kg/s
  double ThrottleFlowFrom(double throttle_angle, double manifold_pressure, double inlet_pressure,
                          double inlet_temperature) const;
  double VolumetricEfficiency(double speed, double manifold_pressure) const;
  double EngineFlow(double speed, double manifold_pressure) const;  // kg/s
  double MbtAdvance(double speed, double manifold_pressure) const;  // rad
  double IndicatedEfficiency(double speed, double manifold_pressure, double lambda,
                             double spark) const;
  double FrictionPower(double speed) const;                           // W
  double PumpingPower(double speed, double manifold_pressure) const;  // W
  double FuelFlow(double speed, double manifold_pressure, double lambda) const;
  // Brake power with combustion (fired) or without (motoring: fuel cut).
  double BrakePower(double speed, double manifold_pressure, double lambda, double spark,
                    bool fired) const;
  // The manifold pressure where throttle and engine flows balance (bisection).
  double SteadyManifoldPressure(double throttle_angle, double speed) const;

  // The fired engine's steady state at speed w [rad/s] carrying `load` [W] at lambda 1 and
  // the truth's MBT spark (the campaign's logs run there): the throttle angle where the brake
  // power meets the load (bisection; brake power rises with the angle), and what the
  // table-6.1 quantities are there. What a fitted model is held to.
  // The road-load dyno's absorbed power at speed w [rad/s]: p6 n^3, n in krpm [W].
  double RoadLoad(double w) const;
  struct Steady {
    double angle, manifold_pressure, flow, eta_v, eta_i, brake_power, torque;
  };
  Steady SteadyAtLoad(double w, double load) const;
};

// The reference engine as engine.json describes it (the seed's engine of chapter 6).
EngineSpec ReferenceEngineSpec();

// Deterministic random numbers (see above).
class Random {
 public:
  explicit Random(uint64_t seed) : engine_(seed) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Normal();
  uint64_t Next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// A time-series log built from holds: the rows in [begin, end) of each hold are at a
// constant operating point (after the transition into it).
struct HoldInterval {
  double t_begin = 0.0;
  double t_end = 0.0;
};

struct GeneratedLog {
  std::string file_name;
  std::string text;                 // the CSV
  std::vector<HoldInterval> holds;  // for time series built from holds
};

// A speed x load map as a raw 10 Hz time series: `points` operating points (speed [rad/s],
// throttle angle [rad], lambda, spark offset from MBT [rad]), each reached by a ramp of
// `transition` s and held for `hold` s.
struct MapPoint {
  double speed;
  double throttle_angle;
  double lambda = 1.0;
  double spark_offset = 0.0;
};
GeneratedLog GenerateMapTimeSeries(const TruthModel& truth, const std::vector<MapPoint>& points,
                                   double transition, double hold, double rate, bool fired,
                                   Random* rng, const std::string& file_name);

// Writes the whole bundled campaign into `directory` (created if missing): engine.json,
// manifest.json, truth.json, README.md and the CSV logs.
void WriteReferenceCampaign(const std::string& directory, uint64_t seed);
// What of a campaign to write: all of it, or its steady logs alone (the throttle sweeps,
// the speed-load map, motoring and the load curve, byte for byte those of the whole campaign:
// they draw their noise first; engine.json, manifest.json and truth.json, no README.md), for a
// study that refits the steady slots many times.
enum class CampaignParts { kAll, kSteadyOnly };
// The same campaign for another truth engine (other geometry and coefficients).
void WriteCampaign(const std::string& directory, uint64_t seed, const TruthModel& truth,
                   CampaignParts parts = CampaignParts::kAll);

// The turbocharged engine of the second bundled campaign (datasets/boosted-engine/): 2.0 L,
// a 2 L manifold, boost to about 250 kPa, injectors.
TruthModel BoostedTruth();
// Its campaign, as a turbocharged engine's test cell delivers it: a steady map to 240 kPa
// with the throttle inlet, exhaust and injection time logged and the throttle as a position
// in % (engine.json gives no throttle geometry, but injector data), motoring points, a road-
// load curve and boosted throttle transients on a speed-controlled dyno; no load-step log
// (the inertia is engine.json's).
void WriteBoostedCampaign(const std::string& directory, uint64_t seed);

}  // namespace mvemcal::synth
