#pragma once
// A fitted parameter set as ASAM DCM 2.0 ("KONSERVIERUNG_FORMAT 2.0"), the text that ECU
// calibration tools (INCA, CANape, MBC's CAGE) exchange maps, curves and values in, and a
// reader for the subset written here (which is every DCM without FUNKTIONEN, groups or
// text values).
//
// What is written (`mvemcal export dcm`), all from the simulator's own model of the set
// (sim/mvem.h: the same forms and code that `simulate` runs):
// - KENNFELD MVEM_eta_v, MVEM_eta_i and, when the set has a spark map, MVEM_spark_advance,
//   over engine speed [rpm] x manifold pressure [kPa], at lambda 1, engine.json's manifold
//   temperature and ambient state, and the spark map's advance (else the model's MBT);
// - KENNLINIE MVEM_throttle_flow_PRnnn: the throttle flow [g/s] over the throttle angle
//   [deg] at the reference inlet state, at Pm/P0 = 0.30, 0.50, 0.70, 0.90 and 0.95; and,
//   for a product form M_thr g(phi) f(Pm/P0), MVEM_throttle_g: g over the angle;
// - FESTWERT MVEM_<slot>_<parameter> for every scalar parameter of every slot (map and
//   table slots are their KENNFELDs), in the unit the fit reports it in; a character of a
//   parameter's name outside [A-Za-z0-9_] as '_', and two parameters of one name so (k.1
//   and k_1) an InputError naming both.
// Every entry carries LANGNAME (what it is) and its units.

#include <string>
#include <vector>

#include "model/params/parameter_set.h"

namespace mvemcal {

struct DcmEntry {
  enum class Kind { kValue, kCurve, kMap };  // FESTWERT, KENNLINIE, KENNFELD
  Kind kind = Kind::kValue;
  std::string name;         // [A-Za-z0-9_.]
  std::string description;  // LANGNAME
  std::string unit_x, unit_y, unit_value;
  std::vector<double> x, y;    // axes (ST/X; ST/Y for a map)
  std::vector<double> values;  // 1; x.size(); or y.size() rows of x.size() (y outer, as DCM)
  double at(size_t ix, size_t iy) const { return values[iy * x.size() + ix]; }
};

// The map axes: "data", the grid of the set's map slots (ve, spark; the registry's
// 1000-6000 rpm x 20-100 kPa where it has none), or "engine", that span by engine.json's
// map_grid spacings.
enum class DcmGrid { kData, kEngine };

std::vector<DcmEntry> DcmOfParameterSet(const ParameterSet& set, DcmGrid grid);

// The DCM text: a comment header (`header`, one '*' line each, control characters and line
// breaks as \xNN), then every entry. Values are written to 17 significant digits, so that
// they read back exactly. InputError for an entry whose name is not a DCM identifier or
// that holds a value that is not finite (naming it).
std::string WriteDcm(const std::vector<DcmEntry>& entries, const std::vector<std::string>& header);

// Reads DCM 2.0 FESTWERT, KENNLINIE and KENNFELD blocks (comment lines '*', '!' or '.';
// LANGNAME, FUNKTION, DISPLAYNAME, EINHEIT_X/Y/W, ST/X, ST/Y, WERT, END). InputError naming
// `source`, the line and column, and what was expected, for anything else.
std::vector<DcmEntry> ReadDcm(const std::string& text, const std::string& source);

}  // namespace mvemcal
