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
#include <string>
#include <vector>

#include "dynolog/steady_state.h"
#include "engine/engine_spec.h"
#include "fitters/core/fit_result.h"
#include "fitters/core/least_squares.h"

namespace mvemcal {

struct SlotFitRequest {
  std::string slot;  // ve, load, losses, thermal
  std::string form;  // ve / load / thermal form id
  std::string friction_form = "friction.hendricks";
  std::string pumping_form = "pumping.hendricks";
  // Loss parameters held fixed (e.g. from a motoring fit) when fitting thermal.
  std::map<std::string, double> fixed;
  LeastSquaresOptions least_squares;
};

FitResult FitSlot(const std::vector<OperatingPoint>& points, const EngineSpec& engine,
                  const SlotFitRequest& request);

}  // namespace mvemcal
