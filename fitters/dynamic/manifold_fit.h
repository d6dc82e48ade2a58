#pragma once
// The manifold slot from a throttle-step log (a time series with throttle angle, speed and
// manifold pressure): the volume V_m of the isothermal manifold 4.36 such that
//   dPm/dt = R Tm / V_m (m_thr(phi(t), Pm) - m_e(n(t), Pm)),
// integrated over the log with the measured angle, speed and temperature (piecewise linear)
// and the model's fitted throttle and volumetric efficiency, reproduces the measured Pm(t).
// One parameter: Brent's minimisation of the RSS over log V_m (Boost.Math), then the
// statistics from the Jacobian by central differences. The steps carry the information;
// steady stretches only check the static fit.

#include <optional>
#include <string>
#include <vector>

#include "data/dynolog/dyno_log.h"
#include "fitters/core/fit_result.h"
#include "sim/mvem.h"

namespace mvemcal {

// Why a log cannot carry the manifold fit (the first quantity it lacks, its file named), or
// the crankshaft fit; nullopt when it can.
std::optional<InputError> WhyNoManifoldFit(const DynoLog& log);
std::optional<InputError> WhyNoCrankshaftFit(const DynoLog& log);

// Over every log (each integrated from its own first sample), or one. Not fitted (with why)
// where a log lacks what the fit needs, or the model its throttle or ve.
FitResult FitManifoldVolume(const std::vector<DynoLog>& logs, const Mvem& model);
FitResult FitManifoldVolume(const DynoLog& log, const Mvem& model);

// Pm(t) at the log's times for a manifold volume (the first sample's Pm as the start).
std::vector<double> SimulateManifoldPressure(const DynoLog& log, const Mvem& model, double volume);

// The rotational slot from a load-step log (time, speed, brake torque, load power): the
// inertia I of 4.76, I dw/dt = T_b - P_load / w, and a constant torque bias of the sensors.
// The windows of every log pooled (one inertia, one bias), or of one. Not fitted (with why)
// where a log lacks what the fit needs, the logs give under 2 s, or the speed does not follow
// the torque (no load steps).
FitResult FitCrankshaftInertia(const std::vector<DynoLog>& logs);
FitResult FitCrankshaftInertia(const DynoLog& log);

// The speed at the log's times from 4.76 with an inertia and a torque bias, integrated from
// the first sample's speed over the measured brake torque and load power (trapezoids, the
// load taken at the measured speed, as the fit takes it), restarting from the measured speed
// after each step of the net torque between two samples (which the fit leaves out): open loop
// in between, so a torque error shows as a drift.
std::vector<double> IntegrateCrankshaftSpeed(const DynoLog& log, double inertia, double bias);

}  // namespace mvemcal
