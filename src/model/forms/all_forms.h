#pragma once
// The one list of built-in parametric forms. The registry, `mvemcal forms`, the
// registry-wide tests and the benchmarks all iterate over it, so a form added here cannot
// skip any of them. Lookup-table forms (maps over speed and pressure) are added at run time
// by the registry because their size is data (forms/maps.h).

#include <tuple>

#include "model/forms/discharge_coefficient.h"
#include "model/forms/engine_power.h"
#include "model/forms/fuel_film.h"
#include "model/forms/losses.h"
#include "model/forms/manifold.h"
#include "model/forms/pressure_ratio.h"
#include "model/forms/rotational.h"
#include "model/forms/thermal_efficiency.h"
#include "model/forms/throttle_angle.h"
#include "model/forms/throttle_area.h"
#include "model/forms/volumetric_efficiency.h"

namespace mvemcal {

using BuiltinForms = std::tuple<
    // throttle
    HarringtonBoltArea<false>, HarringtonBoltArea<true>, MoskwaArea<false>, MoskwaArea<true>,
    ConstantDischarge, SineDischarge, IsentropicPressure, CrossleyCookPressure, HendricksPressure,
    ChoHedrickPressure, OneMinusCosAngle, HendricksAngle, HendricksCos2Angle, ChoHedrickAngle,
    Poly2Angle, Poly3Angle, Cos3Angle,
    // manifold
    TaylorVolumetricEfficiency, HendricksLinearVolumetricEfficiency,
    HendricksInverseVolumetricEfficiency, IsothermalManifold, IsothermalEgrManifold,
    AdiabaticManifold, SpeedDensityEngineFlow, AquinoFuelFilm, HendricksSorensonFuelFilm,
    // engine
    OttoThermalEfficiency, HendricksThermalEfficiency, NormalisedHendricksThermalEfficiency,
    WillansThermalEfficiency,
    ChangThermalEfficiency, HendricksFriction,
    HendricksPumping, GasExchangePumping, CubicLoad, EnginePower, CrankshaftDynamics>;

}  // namespace mvemcal
