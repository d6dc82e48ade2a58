#pragma once
// The parameter set (DESIGN.md section 4): the engine plus one fit result per slot, as
// `mvemcal fit all` writes it and the simulator reads it. Each slot keeps its form id (G*F
// for the throttle, F+P for the losses, E-F-P for the thermal fit with its losses), the
// values of every parameter in the form's order, and their covariance rebuilt from the
// standard errors and correlations (zero rows for fixed or undetermined parameters, which
// are listed).

#include <Eigen/Dense>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "model/engine/engine_spec.h"
#include "model/forms/maps.h"
#include "model/forms/registry.h"

namespace mvemcal {

// A slot given as a lookup table instead of a form (form id "table", as the lookup-table
// estimator writes it): its values over the nodes of `x` (and `y`, row-major with x outer),
// bilinear (or linear) between them and clamped beyond. The axes are signals the simulator
// knows by name (engine_speed [rad/s], manifold_pressure [Pa], throttle_angle [rad],
// pressure_ratio [-], ...), in SI.
struct TableAxes {
  std::string x, y;  // y empty: a curve over x
  std::vector<double> x_nodes, y_nodes;
  bool empty() const { return x.empty(); }
  size_t cells() const { return x_nodes.size() * (y.empty() ? 1 : y_nodes.size()); }
};
inline constexpr const char* kTableFormId = "table";

struct SlotParameters {
  std::string slot;
  std::string form_id;
  std::string expression;  // user-defined forms
  MapGrid grid;            // map forms: their nodes (empty: the registry's grid)
  TableAxes table;         // form "table": its axes
  std::vector<std::string> names;
  std::vector<double> values;
  Eigen::MatrixXd covariance;             // over all parameters
  std::vector<std::string> undetermined;  // free parameters without a standard error
  // Free parameters the fit left at a bound: their standard errors treat them as free, so
  // what moves with them has a +/- that a linearisation cannot vouch for.
  std::vector<std::string> at_bound;
  nlohmann::json fit;                     // the fit result as read
  double value(const std::string& name) const;
};

struct ParameterSet {
  EngineSpec engine;
  std::map<std::string, SlotParameters> slots;
  std::string source;  // file name, for messages
  nlohmann::json provenance;

  bool has(const std::string& slot) const { return slots.count(slot) != 0; }
  // The slot's entry; an InputError naming the file and the slots present otherwise.
  const SlotParameters& at(const std::string& slot) const;
};

// The covariance of standard errors (0: none) and their correlation (the identity where it is
// absent, of another size or not finite).
Eigen::MatrixXd CovarianceOf(const std::vector<double>& std_errors,
                             const Eigen::MatrixXd& correlation);

// A map grid as the parameter set stores it, {"engine_speed": [rad/s], "manifold_pressure":
// [Pa], "units": {...}}, and back (an InputError naming `where` for anything else).
nlohmann::json GridToJson(const MapGrid& grid);
MapGrid GridFromJson(const nlohmann::json& j, const std::string& where);

// Table axes as the parameter set stores them, {"x": name, "x_nodes": [...], "y": ...,
// "y_nodes": [...]}, and back (an InputError naming `where` for anything else: nodes that do
// not ascend, fewer than 2 on an axis).
nlohmann::json TableAxesToJson(const TableAxes& axes);
TableAxes TableAxesFromJson(const nlohmann::json& j, const std::string& where);

ParameterSet ParseParameterSet(const nlohmann::json& j, const std::string& source);
ParameterSet LoadParameterSet(const std::string& path);
// Each slot's record (its fit as read or made: statistics, standard errors, provenance) with
// the typed values written over it (form, expression, grid, every parameter's name and
// value), so an edited value round-trips. A value that is not finite (JSON has no inf or
// nan: it would be written as null, which ParseParameterSet refuses) is an InputError naming
// the slot and the parameter.
nlohmann::json ParameterSetToJson(const ParameterSet& set);

}  // namespace mvemcal
