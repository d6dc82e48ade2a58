// Fits one slot through the library, in the shape of Ceres' examples/curve_fitting.cc: read
// an engine and a throttle sweep, take its steady points, fit the throttle air flow
// m_thr = M_thr g(phi) f(Pm/P0) with g.cos3 (4.16) and the Crossley-Cook f (4.9), print
// each parameter with its standard error and 95 % interval, and what the fitted throttle
// passes at one operating point.
//
//   fit_throttle ENGINE.json SWEEP.csv
//   e.g. fit_throttle datasets/reference-engine/engine.json datasets/reference-engine/throttle_sweep.csv
//
// Bad input (a missing column, a unit slip, a malformed row) is an InputError naming the
// file, line and column: exit 2, as the mvemcal command.

#include <iostream>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "fitters/slots/throttle_fit.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"

int main(int argc, char** argv) {
  using namespace mvemcal;
  if (argc != 3) {
    std::cerr << "usage: fit_throttle ENGINE.json SWEEP.csv\n";
    return 2;
  }
  try {
    const EngineSpec engine = LoadEngineSpec(argv[1]);
    ReadOptions read;
    read.engine = &engine;  // its throttle range, ambient and column map
    read.required = {"throttle_angle", "manifold_pressure", "air_mass_flow"};
    read.use = "a throttle fit";
    const DynoLog sweep = ReadDynoLog(argv[2], read);

    // The steady points (a table's rows, or a time series' steady windows).
    const ThrottlePoints points = ThrottlePointsFromLogs(
        {sweep}, engine.ambient_pressure, engine.ambient_temperature, SteadyStateOptions{});

    ThrottleFitOptions options;  // g.cos3 * f.crossley_cook; Pm/P0 cut chosen by 5-fold CV
    const FitResult fit = FitThrottle(points, engine.FormConstants(), options);
    fit.ThrowIfNotFitted();  // too few points, a sensor dropout: exit 2 with the reason
    std::cout << Report(fit);

    // The fitted flow at 30 deg and Pm/P0 = 0.8 (inside the sweep), at the engine's ambient.
    ThrottlePoints at;
    at.angle = {30.0 * 3.14159265358979323846 / 180.0};
    at.pressure_ratio = {0.8};
    at.ambient_factor = {1.0};
    at.flow = {0.0};
    std::vector<double> values;
    for (const ParameterEstimate& p : fit.params) values.push_back(p.value);
    const double flow = PredictThrottle(at, engine.FormConstants(), options, values)[0];
    std::cout << "air flow at 30 deg, Pm/P0 0.8: " << flow * 1e3 << " g/s\n";
    return fit.converged() ? 0 : 1;
  } catch (const InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
}
