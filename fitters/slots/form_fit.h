#pragma once
// The slots fitted from a response of the steady operating points with one or more
// registered forms (the throttle has its own fitter):
// - ve:       eta_v = m_air 120 R Tm / (V_d n Pm)                 <- a ve form
// - load:     load_power                                           <- a load form
//             (weighted by 1 / P^2: the dyno's power error is relative)
// - losses:   motoring (fuel cut): -T_b w = P_friction + P_pumping <- friction + pumping forms
// - thermal:  fired: T_b w = eta_i H_f m_f - P_friction - P_pumping (the Willans structure),
//             jointly with the loss forms, or with them fixed from a motoring fit.
// Form inputs are taken from the points by name (engine_speed, manifold_pressure, lambda,
// spark_advance, ambient_pressure, ...); lambda defaults to 1 when not logged.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "data/dynolog/steady_state.h"
#include "fitters/core/fit_result.h"
#include "fitters/core/least_squares.h"
#include "model/common/expected.h"
#include "model/engine/engine_spec.h"
#include "model/forms/registry.h"

namespace mvemcal {

struct SlotFitRequest {
  std::string slot;  // a form-fitted slot of the slot table: ve, spark, load, losses, thermal
  std::string form;  // ve / spark / load / thermal form id; empty: the family's default
  std::string friction_form = DefaultFormId(Slot::kFriction);
  std::string pumping_form = DefaultFormId(Slot::kPumping);
  // User-defined forms (fitters/expression/expression_form.h) instead of `form`,
  // `friction_form` or `pumping_form`.
  std::shared_ptr<const FormInfo> custom_form, custom_friction, custom_pumping;
  // The request's place for a form of `family`: friction_form / custom_friction for friction,
  // pumping_form / custom_pumping for pumping, form / custom_form for any other.
  std::string& FormOf(Slot family) {
    return family == Slot::kFriction ? friction_form
                                     : (family == Slot::kPumping ? pumping_form : form);
  }
  std::shared_ptr<const FormInfo>& CustomOf(Slot family) {
    return family == Slot::kFriction ? custom_friction
                                     : (family == Slot::kPumping ? custom_pumping : custom_form);
  }
  const std::string& FormOf(Slot family) const {
    return const_cast<SlotFitRequest*>(this)->FormOf(family);
  }
  const std::shared_ptr<const FormInfo>& CustomOf(Slot family) const {
    return const_cast<SlotFitRequest*>(this)->CustomOf(family);
  }
  // Loss parameters held fixed (e.g. from a motoring fit) when fitting thermal.
  std::map<std::string, double> fixed;
  // Start values of free parameters (e.g. a previous fit), instead of the literature's.
  std::map<std::string, double> start;
  LeastSquaresOptions least_squares = SlotDefaults();
  // Map forms (ve.map, eta_i.map, spark.map): the cells are fitted by penalised least squares
  // with the squared second differences of the cells along each axis times this weight
  // (relative to trace(X'WX) / trace(D'D)); negative: one weight per axis, chosen by REML
  // (fitters/core/penalised.h) ...
  double smoothness = -1.0;
  // ... on these nodes; empty: the grid ChooseMapGrid chooses over the points fitted
  // (fitters/slots/map_spacing.h: engine.json's step, else by cross-validation, and a note of
  // it in the fit's notes). A comparison gives every fold
  // the grid of all its points, so the folds fit the cells the fit on all rows fits.
  MapGrid map_grid;

  // Dyno data carry ~3 significant digits: relative tolerances of 1e-10 end the solve far
  // below the noise (on the bundled engine the CV RMSEs agree with 1e-15's to 6 digits),
  // where the NIST defaults (1e-15) spend hundreds of iterations creeping along the flat
  // valleys of the over-parameterised eta_i forms (Chang: 480 iterations at rank 11 of 28).
  static LeastSquaresOptions SlotDefaults() {
    LeastSquaresOptions o;
    o.function_tolerance = o.gradient_tolerance = o.parameter_tolerance = 1e-10;
    return o;
  }
};

// Not fitted (FitResult::termination, with why) where the points cannot carry the fit: too
// few for its free parameters, a model not finite at its start, an input a log lacks that
// nothing stands in for. A request that names no form of the slot is an InputError.
FitResult FitSlot(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                  const SlotFitRequest& request);

// The grid a map form is fitted on, from the points' envelope:
// - speed: the logged speed levels (points within 2 % or 30 rpm of each other are one level),
//   or, for more than 12 levels (a sweep), 10 nodes evenly over the range;
// - pressure: evenly from the lowest to the highest logged Pm (to 1 kPa), about 12.5 kPa
//   apart, 3 to 10 nodes.
// So every logged speed level has its own cells and no point is clamped onto a pressure edge
// (a speed sweep's ends are the range's, rounded to 100 rpm). An InputError without points
// or for a non-finite speed or pressure. Points at one speed level leave the speed direction
// to the penalty's null space: the fit reports the cells, not that direction, as determined.
// With a spacing (engine.json's "map_grid"), evenly at those steps over the envelope, from
// the step below the lowest to the step above the highest logged value.
MapGrid MapGridOf(const std::vector<OperatingPoint>& points, const MapSpacing& spacing = {});
// The same, or why there is none (no points, a spacing finer than 61 nodes per axis).
Expected<MapGrid> TryMapGridOf(const std::vector<OperatingPoint>& points,
                               const MapSpacing& spacing = {});

// The model of a slot fit over given points, for fitting, prediction (cross-validation,
// reports) and the physics checks of each part.
struct SlotProblem {
  struct Part {
    const FormInfo* form;
    size_t offset;  // first parameter of this form in the joint vector
  };
  std::unique_ptr<RowModel> model;
  std::vector<ParameterSpec> specs;
  std::vector<Part> parts;
  std::string form_id;
  std::vector<std::shared_ptr<const FormInfo>> owners;  // the user forms the parts point at
};
SlotProblem BuildSlotProblem(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                             const SlotFitRequest& request);
// The same, or the log that lacks an input of the forms which nothing stands in for.
Expected<SlotProblem> TryBuildSlotProblem(const std::vector<OperatingPoint>& points,
                                          const EngineSpec& engine, const SlotFitRequest& request);

// The slot's prediction at each point with the parameter values of a fit (in its order).
std::vector<double> PredictSlot(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                                const SlotFitRequest& request, const std::vector<double>& values);

}  // namespace mvemcal
