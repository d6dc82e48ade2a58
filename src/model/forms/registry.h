#pragma once
// The run-time view of every form: what `mvemcal forms` prints, what the fitters and the
// simulator look up by id, and what the registry-wide tests loop over. Each entry is built
// from the form's static declaration (forms/all_forms.h) or, for maps, from its axes.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model/forms/constants.h"
#include "model/forms/form.h"
#include "model/forms/maps.h"

namespace mvemcal {

struct Parameter {
  std::string name;
  std::string unit;
  double value = 0.0;  // literature default
  double lower = 0.0;
  double upper = 0.0;
};

struct Signal {
  std::string name;
  std::string si_unit;
  std::string form_unit;
  double lower = 0.0;  // plausible envelope, SI
  double upper = 0.0;
};

struct FormInfo {
  std::string id;
  Slot slot = Slot::kThrottleAngle;
  std::string equation;  // the seed's equation number(s)
  std::string title;
  std::string note;         // corrections to the printed equation, units of the literature form
  bool normalised = false;  // throttle_angle forms meant to span [0, 1]
  std::vector<Parameter> params;
  std::vector<Signal> inputs;
  std::vector<Signal> outputs;
  // Lookup-table forms: the axes (SI) of the cells, which are the parameters, row-major.
  std::vector<double> axis_x;
  std::vector<double> axis_y;

  // outputs = form(params, inputs), SI in and out.
  std::function<void(const Constants&, const double* params, const double* inputs, double* outputs)>
      evaluate;
  // The same, with exact derivatives through ceres::Jet: dy_dp is outputs x params and
  // dy_dx outputs x inputs, both row-major; either may be null.
  std::function<void(const Constants&, const double* params, const double* inputs, double* outputs,
                     double* dy_dp, double* dy_dx)>
      evaluate_with_jacobian;

  // The same under the fitters' Jet (data inputs enter as constants).
  std::function<void(const Constants&, const FitJet* params, const FitJet* inputs, FitJet* outputs)>
      evaluate_fit_jet;
  // Whether the outputs are linear in the parameters (a direct QR solve applies).
  bool linear_in_params = false;
  // Output 0 at n points in one call (inputs[i * stride + k] is input k of point i); the
  // loop over points is compiled into the form, for the fitters' fast paths.
  std::function<void(const Constants&, const double* params, const double* inputs, size_t n,
                     size_t stride, double* outputs)>
      evaluate_many;
  // For forms linear (affine) in their parameters: output 0 = offset + sum_j p_j basis_j at n
  // points, offset[i] and basis[i * num_params + j] from one Jet evaluation per point.
  std::function<void(const Constants&, const double* inputs, size_t n, size_t stride,
                     double* offset, double* basis)>
      linear_basis;

  bool is_map() const { return !axis_x.empty(); }
  std::vector<double> DefaultParams() const;
  // Convenience for single-output forms.
  double Evaluate1(const Constants& c, const std::vector<double>& p,
                   const std::vector<double>& x) const;
};

// The map form `map` (ve.map, eta_i.map, spark.map) on another grid: the same id, output and
// cell bounds, its cells named by their nodes (MapCellName) with the map's own defaults
// there. An InputError for a grid of fewer than 2 ascending distinct nodes per axis.
std::shared_ptr<const FormInfo> MapFormOnGrid(const FormInfo& map, const MapGrid& grid);
// "cell_3000rpm_46.9kPa": a map cell's parameter name (speed to 1 rpm, pressure to 0.1 kPa).
std::string MapCellName(double speed, double pressure);

// Every built-in form, in a fixed order (slot by slot).
const std::vector<FormInfo>& FormRegistry();
// The form with this id, or nullptr.
const FormInfo* FindForm(std::string_view id);
// The form with this id in this slot; an InputError listing the slot's forms otherwise.
const FormInfo& RequireForm(std::string_view id, Slot slot);
// The forms of one slot, in registry order.
std::vector<const FormInfo*> FormsOf(Slot slot);
// The form a fit of this family takes when none is named: every default form id is written
// here and nowhere else (area.moskwa, cd.constant, g.cos3, f.crossley_cook, ve.hendricks_linear,
// eta_i.hendricks, friction.hendricks, pumping.gas_exchange, load.cubic, spark.map,
// fuel_film.aquino; the registry's first form of the other families).
std::string DefaultFormId(Slot family);
// "ve" -> Slot::kVolumetricEfficiency; also accepts a group name via SlotsOfGroup.
std::optional<Slot> SlotFromName(std::string_view name);
// "throttle" -> {throttle_area, discharge, throttle_angle, pressure}; empty if unknown.
std::vector<Slot> SlotsOfGroup(std::string_view group);

}  // namespace mvemcal
