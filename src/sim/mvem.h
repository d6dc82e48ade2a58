#pragma once
// The embedded mean value engine model (thesis chapters 4-6): throttle, intake manifold,
// engine (speed-density air flow, eta_i, friction, pumping), crankshaft and dyno load, with a
// PID speed controller on the throttle angle. The calibrated sub-models come from a
// parameter set (or lookup tables, sim/slot_function.h); the fixed physics are the form
// structs themselves (manifold 4.36 / 4.32-4.33, speed density 4.37, power 4.55-4.58,
// crankshaft 4.76). Like Drake's systems, the model holds parameters only: the state lives
// in the integrator's vector, and CalcTimeDerivatives is one templated function that runs in
// double and under the fitters' Jet.
//
// State: x[kPm] manifold pressure [Pa], x[kSpeed] crankshaft speed [rad/s], x[kIntegral] the
// PID's integral term [deg], x[kFilter] the derivative filter's speed [rpm], x[kTm] manifold
// temperature [K] (constant unless the manifold is adiabatic), x[kFilm] the fuel film's state
// (film mass [kg] for Aquino, film flow [kg/s] for Hendricks-Sorenson; constant without one).
//
// Fuel: the injectors meter m_fi = m_air / (lambda L_th) for the scenario's lambda from the
// fresh air the engine takes (perfect feed-forward); with a fuel film the cylinders get the
// film model's fuel flow instead, and the actual lambda follows (lean on a tip-in). EGR: an
// inflow m_egr into the manifold (4.22, 4.34); the charge's fresh-air share is that of the
// inflow, m_thr / (m_thr + m_egr).

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <type_traits>

#include "model/forms/engine_power.h"
#include "model/forms/form.h"
#include "model/forms/manifold.h"
#include "model/forms/pressure_ratio.h"
#include "model/forms/rotational.h"
#include "model/forms/thermal_efficiency.h"
#include "model/params/parameter_set.h"
#include "sim/pid.h"
#include "sim/slot_function.h"

namespace mvemcal {

inline constexpr int kPm = 0, kSpeed = 1, kIntegral = 2, kFilter = 3, kTm = 4, kFilm = 5;
inline constexpr int kStates = 6;
// s: how fast a speed-controlled dyno pulls the crankshaft to its setpoint (MvemInputs::
// speed_override); fast against the manifold, so the speed is the held one.
inline constexpr double kDynoSpeedLag = 0.01;
using SimState = std::array<double, kStates>;

// The throttle slot: M_thr g(phi) f(Pm/P0), the physical C_d A_thr(phi) isentropic flow, or
// a table of the flow over (angle, Pm/P0); all at the reference ambient, scaled by
// (P0/P0_ref) sqrt(T0_ref/T0).
struct ThrottleSubmodel {
  enum class Kind { kAbsent, kProduct, kPhysical, kTable };  // absent: a partial set's
  Kind kind = Kind::kAbsent;
  double max_flow = 0.1;              // M_thr [kg/s] (the parameter set's throttle value 0)
  FitJet max_flow_jet = FitJet(0.1);  // the same, seeded for exact derivatives
  bool max_flow_from_set = false;     // M_thr is the parameter set's throttle value 0
  SlotFunction g, f;                  // product
  SlotFunction cd, area;              // physical
  SlotFunction table;                 // flow [kg/s] over (angle, Pm/P0)
  double reference_pressure = 100e3;
  double reference_temperature = 300.0;
  std::string id;
};

// The operating inputs at a time: from the scenario and the controller.
struct MvemInputs {
  double speed_reference = 0.0;  // rad/s
  double load_step = 0.0;        // W, added to the dyno load
  double lambda = 1.0;
  // rad. NaN: the engine's spark map (the parameter set's "spark" slot, from the logs) when
  // the model has one, else the model's MBT; with spark_mbt the model's MBT always (the
  // vertex of the Hendricks spark factor, BestSparkDeg; 0 for an eta_i without spark).
  double spark_advance = NAN;
  bool spark_mbt = false;
  double throttle_override = NAN;  // rad; set: open loop (the PID is bypassed)
  // rad/s; set: the dyno holds the speed there (a speed-controlled dyno run), the crankshaft
  // follows it with the dyno's time constant kDynoSpeedLag instead of the torque balance.
  double speed_override = NAN;
  double load_override = NAN;      // W; set: the dyno's measured load, not the load slot's
  double ambient_pressure = 100e3;
  double ambient_temperature = 300.0;
  // Upstream of the throttle (a boosted engine's, after the intercooler) and the exhaust back
  // pressure; NaN: the ambient.
  double throttle_inlet_pressure = NAN;     // Pa
  double throttle_inlet_temperature = NAN;  // K
  double exhaust_pressure = NAN;            // Pa
  double egr_flow = 0.0;                    // kg/s into the manifold
  double egr_temperature = 400.0;           // K (adiabatic manifold)

  double inlet_pressure() const {
    return std::isnan(throttle_inlet_pressure) ? ambient_pressure : throttle_inlet_pressure;
  }
  double inlet_temperature() const {
    return std::isnan(throttle_inlet_temperature) ? ambient_temperature
                                                  : throttle_inlet_temperature;
  }
  double back_pressure() const {
    return std::isnan(exhaust_pressure) ? ambient_pressure : exhaust_pressure;
  }
};

// The log quantities the simulator takes as inputs, each once with its MvemInputs member.
// Where a log has one, its value is the input; where not, the member's default stands (lambda
// 1, the spark map, the throttle inlet and the exhaust at the ambient), the ambient itself
// engine.json's.
struct InputQuantity {
  const char* quantity;
  double MvemInputs::*member;
};
inline constexpr std::array<InputQuantity, 7> kInputQuantities = {{
    {"lambda", &MvemInputs::lambda},
    {"spark_advance", &MvemInputs::spark_advance},
    {"ambient_pressure", &MvemInputs::ambient_pressure},
    {"ambient_temperature", &MvemInputs::ambient_temperature},
    {"throttle_inlet_pressure", &MvemInputs::throttle_inlet_pressure},
    {"throttle_inlet_temperature", &MvemInputs::throttle_inlet_temperature},
    {"exhaust_pressure", &MvemInputs::exhaust_pressure},
}};

// The inputs at an engine's ambient with every input quantity `value_of` gives (NaN: none;
// `value_of` is called once per entry of kInputQuantities).
template <typename ValueOf>
MvemInputs InputsFrom(double ambient_pressure, double ambient_temperature, ValueOf&& value_of) {
  MvemInputs u;
  u.ambient_pressure = ambient_pressure;
  u.ambient_temperature = ambient_temperature;
  for (const InputQuantity& q : kInputQuantities) {
    if (const double v = value_of(q.quantity); !std::isnan(v)) u.*q.member = v;
  }
  return u;
}

// Every algebraic signal at a state (SI).
template <typename T>
struct MvemSignals {
  T throttle_angle, pressure_ratio, throttle_flow, engine_flow, eta_v, eta_i, spark_advance;
  T fuel_flow, fuel_power, indicated_power, friction_power, pumping_power, loss_power;
  T brake_power, load_power, net_power, brake_torque, controller_output;
  T fresh_air_flow, injected_fuel_flow, lambda, wall_fraction, film_time_constant;
};

class Mvem {
 public:
  enum class Manifold { kIsothermal, kAdiabatic };

  Mvem() = default;
  // The fitted model of a parameter set (slots throttle, ve, thermal with its own losses or a
  // "losses" slot, load; any of them a form or a "table"); InputError when a slot the
  // simulator needs is missing.
  static Mvem FromParameterSet(const ParameterSet& set);
  // Only the sub-models the set has (throttle, ve, ...), the others absent: NaN in the
  // model's signals (and all that depends on them); a SlotFunction of one evaluated on its own
  // aborts as a broken invariant (MVEMCAL_DEMAND). For fitters of the dynamics that need some
  // sub-models (the manifold's: throttle and ve) and the bands of a single fit.
  static Mvem FromPartialParameterSet(const ParameterSet& set);
  // An engine with default controller and no sub-models yet (tests, table models): set every
  // slot through the accessors before simulating.
  static Mvem FromEngine(const EngineSpec& engine);

  const Constants& constants() const { return c_; }
  const EngineSpec& engine() const { return engine_; }
  ThrottleSubmodel& throttle() { return throttle_; }
  const ThrottleSubmodel& throttle() const { return throttle_; }
  SlotFunction& ve() { return ve_; }
  SlotFunction& eta_i() { return eta_i_; }
  SlotFunction& friction() { return friction_; }
  SlotFunction& pumping() { return pumping_; }  // may be empty (a combined loss table)
  SlotFunction& load() { return load_; }
  SlotFunction& spark() { return spark_; }  // may be empty (no spark map: MBT)
  const SlotFunction& ve() const { return ve_; }
  const SlotFunction& eta_i() const { return eta_i_; }
  const SlotFunction& friction() const { return friction_; }
  const SlotFunction& pumping() const { return pumping_; }
  const SlotFunction& load() const { return load_; }
  const SlotFunction& spark() const { return spark_; }
  PidController& controller() { return pid_; }
  const PidController& controller() const { return pid_; }
  void set_manifold(Manifold m) { manifold_ = m; }
  // A fuel-film form (fuel_film.aquino or fuel_film.hendricks_sorenson) with its values.
  void set_fuel_film(const FormInfo& form, std::vector<double> params);
  const FormInfo* fuel_film() const { return film_; }
  void set_inertia(double i) { inertia_ = i; }
  void set_manifold_volume(double v) { manifold_volume_ = v; }
  Manifold manifold() const { return manifold_; }
  double manifold_volume() const { return manifold_volume_; }
  double inertia() const { return inertia_; }

  // Exact first derivatives for the delta method: every parameter the model took from its
  // parameter set carries the Jet direction direction(slot, index in the slot's values) when
  // that is >= 0 (CalcTimeDerivatives under FitJet then gives d/dparameters); a direction of
  // -1 everywhere makes them constants again.
  void SeedParameters(const std::function<int(const std::string&, size_t)>& direction);

  // The throttle flow [kg/s] at an angle [rad] and manifold pressure.
  template <typename T>
  T ThrottleFlow(const T& angle, const T& pm, const MvemInputs& u) const {
    T s[kSimSignals];
    for (T& v : s) v = T(0.0);
    s[static_cast<int>(SimSignal::kThrottleAngle)] = angle;
    s[static_cast<int>(SimSignal::kPressureRatio)] = pm / u.inlet_pressure();
    s[static_cast<int>(SimSignal::kAmbientPressure)] = T(u.ambient_pressure);
    s[static_cast<int>(SimSignal::kAmbientTemperature)] = T(u.ambient_temperature);
    s[static_cast<int>(SimSignal::kThrottleInletPressure)] = T(u.inlet_pressure());
    s[static_cast<int>(SimSignal::kThrottleInletTemperature)] = T(u.inlet_temperature());
    s[static_cast<int>(SimSignal::kExhaustPressure)] = T(u.back_pressure());
    s[static_cast<int>(SimSignal::kManifoldPressure)] = pm;
    return ThrottleFlowAt(s, u);
  }

  // dx/dt and the signals at (t, x) with inputs u.
  template <typename T>
  void CalcTimeDerivatives(const T* x, const MvemInputs& u, T* dx, MvemSignals<T>* out) const {
    using std::sqrt;
    MvemSignals<T> s;
    const T pm = x[kPm];
    const T w = x[kSpeed];
    const T tm = manifold_ == Manifold::kAdiabatic ? x[kTm] : T(engine_.manifold_temperature);
    const T n_rpm = w * kRadPerSecToRpm;
    // Controller: the throttle angle [deg] from the speed error.
    T d_integral, d_filter, u_deg;
    const T angle_deg = pid_.Output(T(u.speed_reference * kRadPerSecToRpm), n_rpm, x[kIntegral],
                                    x[kFilter], &u_deg, &d_integral, &d_filter);
    s.controller_output = u_deg;
    s.throttle_angle =
        std::isnan(u.throttle_override) ? angle_deg * kDegToRad : T(u.throttle_override);
    T sig[kSimSignals];
    sig[static_cast<int>(SimSignal::kEngineSpeed)] = w;
    sig[static_cast<int>(SimSignal::kManifoldPressure)] = pm;
    sig[static_cast<int>(SimSignal::kManifoldTemperature)] = tm;
    sig[static_cast<int>(SimSignal::kLambda)] = T(u.lambda);
    sig[static_cast<int>(SimSignal::kAmbientPressure)] = T(u.ambient_pressure);
    sig[static_cast<int>(SimSignal::kAmbientTemperature)] = T(u.ambient_temperature);
    sig[static_cast<int>(SimSignal::kThrottleInletPressure)] = T(u.inlet_pressure());
    sig[static_cast<int>(SimSignal::kThrottleInletTemperature)] = T(u.inlet_temperature());
    sig[static_cast<int>(SimSignal::kExhaustPressure)] = T(u.back_pressure());
    sig[static_cast<int>(SimSignal::kThrottleAngle)] = s.throttle_angle;
    sig[static_cast<int>(SimSignal::kPressureRatio)] = pm / u.inlet_pressure();
    s.spark_advance = SparkAdvance(sig, u, w, pm);
    sig[static_cast<int>(SimSignal::kSparkAdvance)] = s.spark_advance;
    s.pressure_ratio = sig[static_cast<int>(SimSignal::kPressureRatio)];

    // A sub-model a partial set lacks gives NaN, as the load always has: what depends on it
    // is NaN, never a made-up value.
    auto eval = [&](const SlotFunction& f) {
      return f.empty() ? T(std::numeric_limits<double>::quiet_NaN()) : f(c_, sig);
    };
    s.throttle_flow = ThrottleFlowAt(sig, u);
    s.eta_v = eval(ve_);
    {
      const T in[4] = {s.eta_v, w, pm, tm};
      SpeedDensityEngineFlow::Evaluate(c_, static_cast<const T*>(nullptr), in, &s.engine_flow);
    }
    // Fuel: injected for the target lambda from the fresh air, through the film if any.
    const T inflow = s.throttle_flow + u.egr_flow;
    s.fresh_air_flow = ScalarPart(inflow) > 0.0 && u.egr_flow > 0.0
                           ? T(s.engine_flow * s.throttle_flow / inflow)
                           : s.engine_flow;
    s.injected_fuel_flow = s.fresh_air_flow / (u.lambda * c_.stoichiometric_afr);
    const T fuel = FuelThroughFilm(x, sig, &s, &dx[kFilm]);
    // Without a film the cylinders get the metered fuel and lambda is the target exactly: a
    // recomputed ratio would round to either side of 1 and flip the branch of a form that is
    // piecewise in lambda (Hendricks' eta_lambda), a noise the step control then chases.
    s.lambda = film_ != nullptr && ScalarPart(fuel) > 1e-12
                   ? T(s.fresh_air_flow / (fuel * c_.stoichiometric_afr))
                   : T(u.lambda);
    sig[static_cast<int>(SimSignal::kLambda)] = s.lambda;
    s.eta_i = eval(eta_i_);
    sig[static_cast<int>(SimSignal::kEngineFlow)] = s.engine_flow;
    s.friction_power = eval(friction_);
    s.pumping_power = pumping_.empty() ? T(0.0) : pumping_(c_, sig);
    {
      const T in[5] = {s.fresh_air_flow, s.lambda, s.eta_i, s.friction_power, s.pumping_power};
      T y[5];
      EnginePower::Evaluate(c_, static_cast<const T*>(nullptr), in, y);
      s.fuel_flow = y[0];
      s.fuel_power = y[1];
      s.indicated_power = y[2];
      s.brake_power = y[3];
    }
    s.loss_power = s.friction_power + s.pumping_power;
    s.load_power =
        (!std::isnan(u.load_override) ? T(u.load_override)
                                      : eval(load_)) +
        u.load_step;
    s.net_power = s.brake_power - s.load_power;
    {
      const T in[3] = {w, s.brake_power, s.load_power};
      const T p[1] = {T(inertia_)};
      T y[2];
      CrankshaftDynamics::Evaluate(c_, p, in, y);
      dx[kSpeed] = std::isnan(u.speed_override) ? y[0] : (T(u.speed_override) - w) / kDynoSpeedLag;
      s.brake_torque = y[1];
    }
    ManifoldDerivatives(s, u, pm, tm, dx);
    dx[kIntegral] = std::isnan(u.throttle_override) ? d_integral : T(0.0);
    dx[kFilter] = d_filter;
    if (out != nullptr) *out = s;
  }

  // The initial state: speed, manifold at ambient pressure, throttle closed; or, given a
  // manifold pressure and throttle angle [rad] (a steady state's), there, with the
  // controller's integral holding that angle.
  SimState InitialState(double speed, const MvemInputs& u, double manifold_pressure = NAN,
                        double throttle_angle = NAN) const;

 private:
  void ThrottleFromSet(const ParameterSet& set);
  // eta_i and the losses (the thermal fit's own, or the "losses" slot).
  void ThermalFromSet(const ParameterSet& set);
  void LossesFromSet(const ParameterSet& set);
  // The spark advance [rad]: the input's, else the spark map's, else the eta_i form's best
  // spark (its MBT vertex), else 0.
  template <typename T>
  T SparkAdvance(const T* sig, const MvemInputs& u, const T& w, const T& pm) const {
    if (!std::isnan(u.spark_advance)) return T(u.spark_advance);
    if (!u.spark_mbt && !spark_.empty()) return spark_(c_, sig);
    if (spark_vertex_ == SparkVertex::kNone) return T(0.0);
    const std::vector<double>& h = eta_i_.params();
    T p[22], hp[22];
    for (size_t i = 0; i < h.size() && i < 22; ++i) {
      if constexpr (std::is_same_v<T, double>) {
        p[i] = h[i];
      } else {
        p[i] = eta_i_.params_jet()[i];
      }
    }
    if (spark_vertex_ == SparkVertex::kHendricks) {
      std::copy(p, p + 22, hp);
    } else if (spark_vertex_ == SparkVertex::kNormalisedHendricks) {
      NormalisedHendricksThermalEfficiency::Expand(p, hp);
    } else {
      WillansThermalEfficiency::Expand(p, hp);
    }
    return HendricksThermalEfficiency::BestSparkDeg(hp, w * kRadPerSecToKrpm, pm * kPaToBar) *
           kDegToRad;
  }

  // The fuel that reaches the cylinders: the injected fuel, through the film when there is
  // one (its state derivative in `d_film`, its wall fraction and time constant in `s`).
  template <typename T>
  T FuelThroughFilm(const T* x, const T* sig, MvemSignals<T>* s, T* d_film) const {
    *d_film = T(0.0);
    s->wall_fraction = T(0.0);
    s->film_time_constant = T(0.0);
    if (film_ == nullptr) return s->injected_fuel_flow;
    T in[4], y[4];
    for (size_t k = 0; k < film_inputs_.size(); ++k) {
      const int i = film_inputs_[k];
      in[k] = i == kFilmStateInput      ? x[kFilm]
              : i == kInjectedFuelInput ? s->injected_fuel_flow
                                        : sig[i];
    }
    EvaluateFilm(in, y);
    *d_film = y[0];
    s->wall_fraction = y[2];
    s->film_time_constant = y[3];
    return y[1];
  }

  // dPm/dt and dTm/dt (0 when isothermal) from the flows in and out.
  template <typename T>
  void ManifoldDerivatives(const MvemSignals<T>& s, const MvemInputs& u, const T& pm, const T& tm,
                           T* dx) const {
    if (manifold_ == Manifold::kAdiabatic) {
      const T in[7] = {s.throttle_flow,          T(u.egr_flow),       s.engine_flow, pm, tm,
                       T(u.inlet_temperature()), T(u.egr_temperature)};
      const T p[1] = {T(manifold_volume_)};
      T y[2];
      AdiabaticManifold::Evaluate(c_, p, in, y);
      dx[kPm] = y[0];
      dx[kTm] = y[1];
    } else {
      const T in[4] = {s.throttle_flow, T(u.egr_flow), s.engine_flow, tm};
      const T p[1] = {T(manifold_volume_)};
      IsothermalEgrManifold::Evaluate(c_, p, in, &dx[kPm]);
      dx[kTm] = T(0.0);
    }
  }

  template <typename T>
  T ThrottleFlowAt(const T* sig, const MvemInputs& u) const {
    using std::sqrt;
    const double ambient = u.inlet_pressure() / throttle_.reference_pressure *
                           std::sqrt(throttle_.reference_temperature / u.inlet_temperature());
    switch (throttle_.kind) {
      case ThrottleSubmodel::Kind::kProduct:
        if constexpr (std::is_same_v<T, double>) {
          return throttle_.max_flow * throttle_.g(c_, sig) * throttle_.f(c_, sig) * ambient;
        } else {
          return throttle_.max_flow_jet * throttle_.g(c_, sig) * throttle_.f(c_, sig) * ambient;
        }
      case ThrottleSubmodel::Kind::kPhysical: {
        const T area = throttle_.area(c_, sig);
        const T cd = throttle_.cd(c_, sig);
        return OrificeMassFlow(T(cd * area), T(u.inlet_pressure()), T(u.inlet_temperature()),
                               sig[static_cast<int>(SimSignal::kManifoldPressure)], c_.gamma,
                               c_.gas_constant);
      }
      case ThrottleSubmodel::Kind::kTable:
        return throttle_.table(c_, sig) * ambient;
      case ThrottleSubmodel::Kind::kAbsent:
        break;
    }
    return T(std::numeric_limits<double>::quiet_NaN());
  }

  static constexpr int kFilmStateInput = -1, kInjectedFuelInput = -2;
  void EvaluateFilm(const double* in, double* y) const {
    film_->evaluate(c_, film_params_.data(), in, y);
  }
  void EvaluateFilm(const FitJet* in, FitJet* y) const {
    film_->evaluate_fit_jet(c_, film_params_jet_.data(), in, y);
  }

  EngineSpec engine_;
  Constants c_;
  const FormInfo* film_ = nullptr;
  std::vector<double> film_params_;
  std::vector<FitJet> film_params_jet_;
  std::vector<int> film_inputs_;
  ThrottleSubmodel throttle_;
  SlotFunction ve_, eta_i_, friction_, pumping_, load_, spark_;
  // The eta_i forms whose parameters give the model's MBT (the spark factor's vertex): the
  // Hendricks family, each expanded to the 22 parameters of 4.71-4.75.
  enum class SparkVertex { kNone, kHendricks, kNormalisedHendricks, kWillans };
  SparkVertex spark_vertex_ = SparkVertex::kNone;
  PidController pid_;
  Manifold manifold_ = Manifold::kIsothermal;
  double manifold_volume_ = 0.004;
  double inertia_ = 0.2;
};

}  // namespace mvemcal
