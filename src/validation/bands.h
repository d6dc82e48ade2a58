#pragma once
// 95 % bands on the fitted sub-models' curves, as MBC's model browser and lmfit draw them:
// - confidence: where the fitted curve lies, t(0.975; n - k) times its standard deviation by
//   the delta method through the slot's covariance, with exact derivatives (JetDeltaMethod);
// - prediction: where a new measurement of the curve would lie, the confidence variance plus
//   the fit's residual variance s^2 (times y^2 where the fit weighs by 1/y^2). Only where the
//   curve is what its fit measured: g and f (the throttle flow over one of its inputs, the
//   other held), eta_v, the motoring loss power of a losses fit and the dyno load. eta_i and
//   a thermal fit's losses are not measured (the fit's response is brake power): confidence
//   only, and the figure's note says so.
// A value that moves with a parameter the fit left undetermined has no band (NaN), and the
// note names the parameters.
// Over (speed, Pm), the standard deviation of the fitted eta_v and eta_i on a grid: the square
// root of MBC's prediction error variance (PEV), for maps above all.

#include <map>
#include <string>
#include <vector>

#include "model/params/parameter_set.h"

namespace mvemcal {

struct BandCurve {
  std::string label;  // "Pm 50 kPa"
  std::vector<double> x, y;
  // Half-widths at 95 %, per x; NaN where not determined. prediction empty: no prediction band.
  std::vector<double> confidence, prediction;
};

struct BandFigure {
  std::string name;  // file stem: band_throttle_g, band_ve, ...
  std::string slot;  // of the parameter set
  std::string title, xlabel, ylabel;
  std::vector<BandCurve> curves;
  std::vector<std::string> notes;  // what a band leaves out, and why
};

// A fit's residual variance, as its statistics give it.
struct BandNoise {
  double s2 = 0.0;
  double dof = 0.0;       // n - k
  bool relative = false;  // s2 of relative residuals (FitStatistics::relative)
};

struct BandRequest {
  double speed_low = 0.0, speed_high = 0.0;  // rad/s: the data's speed range
  std::vector<double> pressures;             // Pa: the manifold pressures of the speed curves
  // By the parameter set's slot: throttle, ve, thermal, losses, load. A slot without one has
  // confidence bands at the normal quantile and no prediction band.
  std::map<std::string, BandNoise> noise;
  int samples = 61;  // per curve
};

// The figures of every slot the set has: throttle (g over the angle and f over Pm/P0 for the
// product form, else the flow over the angle at Pm/P0 0.3, 0.6, 0.9), ve and thermal (eta_v,
// eta_i over speed at each pressure, lambda 1 and MBT spark), losses (friction plus pumping
// power over speed at each pressure) and load (the load power over speed).
std::vector<BandFigure> SubModelBands(const ParameterSet& params, const BandRequest& request);

struct StdMap {
  std::string name;      // file stem: pev_ve, pev_thermal
  std::string slot;      // ve, thermal
  std::string quantity;  // "eta_v [-]"
  std::vector<double> speed, pressure;  // rad/s, Pa: the grid's axes
  std::vector<double> std;              // per (speed, pressure), speed outer; NaN: undetermined
  std::string note;                     // the undetermined parameters, if any
};

// The standard deviation of eta_v and eta_i of the fitted model over the rectangle
// [speed_low, speed_high] x [pressure_low, pressure_high], on `nodes` x `nodes` points.
std::vector<StdMap> SubModelStdMaps(const ParameterSet& params, double speed_low,
                                    double speed_high, double pressure_low, double pressure_high,
                                    int nodes = 25);

}  // namespace mvemcal
