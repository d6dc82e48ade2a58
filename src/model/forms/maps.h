#pragma once
// Lookup-table forms: a slot's output as a bilinear map over (engine speed, manifold
// pressure), its cells being the parameters (fittable under ceres::Jet). This is how the
// seed's volumetric-efficiency table (figure 5.6) and any eta_i map enter the model; any
// other slot can be replaced by a Table1D / Table2D in the same way (tables/lookup_table.h).

#include <vector>

#include "model/tables/lookup_table.h"

namespace mvemcal {

// y[0] = map(x[0] = engine speed [rad/s], x[1] = manifold pressure [Pa]); cells row-major
// over (speed_nodes, pressure_nodes), clamped beyond the edges.
template <typename T>
void EvaluateSpeedPressureMap(const std::vector<double>& speed_nodes,
                              const std::vector<double>& pressure_nodes, const T* cells, const T* x,
                              T* y) {
  y[0] = T(Interpolate2D(speed_nodes.data(), static_cast<int>(speed_nodes.size()),
                         pressure_nodes.data(), static_cast<int>(pressure_nodes.size()), cells,
                         x[0], x[1]));
}

// The nodes of a speed x pressure map, ascending, SI.
struct MapGrid {
  std::vector<double> speed;     // rad/s
  std::vector<double> pressure;  // Pa
  bool empty() const { return speed.empty() || pressure.empty(); }
};

// The registry's grid of the built-in maps, for a map with no data behind it (a fit places
// its grid on the data, fitters/slots/form_fit.h): 1000-6000 rpm by 1000, 20-100 kPa by 20.
std::vector<double> DefaultMapSpeedNodes();     // rad/s
std::vector<double> DefaultMapPressureNodes();  // Pa

}  // namespace mvemcal
