#include "validation/bands.h"

#include <fmt/format.h>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <functional>
#include <set>

#include "model/forms/registry.h"
#include "model/units/units.h"
#include "validation/validation.h"

namespace mvemcal {
namespace {

// The model's signals at a speed and manifold pressure, under FitJet: the engine's ambient,
// lambda 1, MBT spark, the throttle held open (the manifold pressure is set, not solved).
MvemSignals<FitJet> SignalsAt(const Mvem& m, double speed, double pm) {
  MvemInputs u;
  u.ambient_pressure = m.engine().ambient_pressure;
  u.ambient_temperature = m.engine().ambient_temperature;
  u.spark_mbt = true;
  return mvemcal::SignalsAt(m, speed, m.constants().open_angle, FitJet(pm), u);
}

// The throttle's signals at an angle and Pm/P0 at the reference inlet.
std::vector<FitJet> ThrottleSignals(const Mvem& m, double angle, double ratio) {
  std::vector<FitJet> sig(kSimSignals, FitJet(0.0));
  const ThrottleSubmodel& t = m.throttle();
  sig[static_cast<int>(SimSignal::kThrottleAngle)] = FitJet(angle);
  sig[static_cast<int>(SimSignal::kPressureRatio)] = FitJet(ratio);
  sig[static_cast<int>(SimSignal::kManifoldPressure)] = FitJet(ratio * t.reference_pressure);
  sig[static_cast<int>(SimSignal::kAmbientPressure)] = FitJet(t.reference_pressure);
  sig[static_cast<int>(SimSignal::kThrottleInletPressure)] = FitJet(t.reference_pressure);
  sig[static_cast<int>(SimSignal::kAmbientTemperature)] = FitJet(t.reference_temperature);
  sig[static_cast<int>(SimSignal::kThrottleInletTemperature)] = FitJet(t.reference_temperature);
  sig[static_cast<int>(SimSignal::kExhaustPressure)] = FitJet(t.reference_pressure);
  return sig;
}

std::vector<double> Linspace(double lo, double hi, int n) {
  std::vector<double> x;
  for (int i = 0; i < n; ++i) x.push_back(lo + (hi - lo) * i / std::max(1, n - 1));
  return x;
}

// One figure's curves: y(model, curve, x) under FitJet for every curve and x, then the bands.
struct FigureSpec {
  BandFigure figure;
  std::vector<std::string> labels;
  std::vector<double> x;      // in the figure's unit
  std::vector<double> x_si;   // as y takes it
  double y_scale = 1.0;       // SI -> the figure's unit
  std::function<FitJet(const Mvem&, size_t curve, double x_si)> y;
  bool measured = false;      // the curve is what its fit measured: a prediction band
};

BandFigure Evaluate(const ParameterSet& params, const BandRequest& request, FigureSpec spec) {
  BandFigure out = std::move(spec.figure);
  std::vector<double> values;
  const DeltaMethodResult d = JetDeltaMethod(
      params,
      [&](const Mvem& m) {
        std::vector<FitJet> y;
        for (size_t c = 0; c < spec.labels.size(); ++c) {
          for (double x : spec.x_si) y.push_back(spec.y(m, c, x));
        }
        return y;
      },
      &values);
  const auto noise = request.noise.find(out.slot);
  const bool known = noise != request.noise.end() && noise->second.dof >= 1.0;
  const double t = known ? boost::math::quantile(boost::math::students_t(noise->second.dof), 0.975)
                         : boost::math::quantile(boost::math::normal(), 0.975);
  const bool prediction = spec.measured && known && noise->second.s2 >= 0.0;
  std::set<std::string> undetermined, bounded;
  for (size_t c = 0; c < spec.labels.size(); ++c) {
    BandCurve curve;
    curve.label = spec.labels[c];
    for (size_t i = 0; i < spec.x.size(); ++i) {
      const size_t r = c * spec.x.size() + i;
      const double y = values[r];
      if (!std::isfinite(y)) continue;
      if (!d.undetermined[r].empty()) undetermined.insert(d.undetermined[r]);
      if (!d.at_bound[r].empty()) bounded.insert(d.at_bound[r]);
      curve.x.push_back(spec.x[i]);
      curve.y.push_back(y * spec.y_scale);
      curve.confidence.push_back(t * d.std[r] * spec.y_scale);
      if (prediction) {
        const double s2 = noise->second.s2 * (noise->second.relative ? y * y : 1.0);
        curve.prediction.push_back(t * std::sqrt(d.std[r] * d.std[r] + s2) * spec.y_scale);
      }
    }
    if (!curve.x.empty()) out.curves.push_back(std::move(curve));
  }
  if (!known) {
    out.notes.push_back(fmt::format(
        "the {} fit's residual variance is not known here: confidence bands at the normal "
        "quantile, no prediction band",
        out.slot));
  }
  for (const std::string& b : bounded) {
    out.notes.push_back(b + " at a bound: the bands, like its interval, treat it as free, and a "
                        "linearisation there cannot vouch for them");
  }
  for (const std::string& u : undetermined) {
    out.notes.push_back("no band where the curve moves with a parameter the fit left "
                        "undetermined (" + u + ")");
  }
  return out;
}

std::vector<std::string> PressureLabels(const std::vector<double>& pressures) {
  std::vector<std::string> labels;
  for (double p : pressures) labels.push_back(fmt::format("Pm {:g} kPa", p * 1e-3));
  return labels;
}

// The throttle's bands: M_thr g(phi) and f(Pm/P0) of a product form, else the flow over the
// angle at three pressure ratios.
void AddThrottleBands(const ParameterSet& params, const BandRequest& request, const Mvem& model,
                      int n, std::vector<BandFigure>* out_figures) {
  std::vector<BandFigure>& out = *out_figures;
  const Constants& c = model.constants();
  const std::vector<double> angles = Linspace(c.closed_angle, c.open_angle, n);
  std::vector<double> deg;
  for (double a : angles) deg.push_back(a * kRadToDeg);
  if (model.throttle().kind == ThrottleSubmodel::Kind::kProduct) {
    FigureSpec g{{"band_throttle_g", "throttle",
                  "throttle: M_thr g(phi), the flow at f = 1 and the reference inlet, with 95 % "
                  "confidence and prediction bands",
                  "throttle angle [deg]", "M_thr g(phi) [kg/s]", {}, {}},
                 {"M_thr g(phi)"}, deg, angles, 1.0,
                 [](const Mvem& m, size_t, double a) {
                   const std::vector<FitJet> sig = ThrottleSignals(m, a, 0.5);
                   return m.throttle().max_flow_jet * m.throttle().g(m.constants(), sig.data());
                 },
                 true};
    out.push_back(Evaluate(params, request, std::move(g)));
    const std::vector<double> ratios = Linspace(0.0, 1.0, n);
    FigureSpec f{{"band_throttle_f", "throttle",
                  "throttle: the pressure-ratio function f(Pm/P0), with 95 % confidence and "
                  "prediction bands",
                  "Pm/P0 [-]", "f(Pm/P0) [-]", {}, {}},
                 {"f(Pm/P0)"}, ratios, ratios, 1.0,
                 [](const Mvem& m, size_t, double r) {
                   const std::vector<FitJet> sig = ThrottleSignals(m, m.constants().open_angle, r);
                   return m.throttle().f(m.constants(), sig.data());
                 },
                 true};
    out.push_back(Evaluate(params, request, std::move(f)));
  } else {
    const std::vector<double> ratios = {0.3, 0.6, 0.9};
    FigureSpec flow{{"band_throttle_flow", "throttle",
                     "throttle: the air flow over the angle at three Pm/P0 (reference inlet), "
                     "with 95 % confidence and prediction bands",
                     "throttle angle [deg]", "air mass flow [kg/s]", {}, {}},
                    {"Pm/P0 0.3", "Pm/P0 0.6", "Pm/P0 0.9"}, deg, angles, 1.0,
                    [ratios](const Mvem& m, size_t k, double a) {
                      const ThrottleSubmodel& t = m.throttle();
                      MvemInputs u;
                      u.ambient_pressure = t.reference_pressure;
                      u.ambient_temperature = t.reference_temperature;
                      return m.ThrottleFlow(FitJet(a), FitJet(ratios[k] * t.reference_pressure),
                                            u);
                    },
                    true};
    out.push_back(Evaluate(params, request, std::move(flow)));
  }
}

// The losses' pumping form may read the engine's air flow, which a volumetric efficiency
// gives: where the set has losses (a losses slot, or the thermal fit's own) but no ve, the
// default VE form at its literature values stands in, without uncertainty, and the losses
// band says so. Nothing else stands in for a sub-model the set lacks.
ParameterSet WithStandInVe(const ParameterSet& given) {
  ParameterSet set = given;
  if (set.has("ve") || (!set.has("losses") && !set.has("thermal"))) return set;
  const FormInfo& f = RequireForm(DefaultFormId(Slot::kVolumetricEfficiency),
                                  Slot::kVolumetricEfficiency);
  SlotParameters ve;
  ve.slot = "ve";
  ve.form_id = f.id;
  ve.values = f.DefaultParams();
  const auto k = static_cast<Eigen::Index>(ve.values.size());
  ve.covariance = Eigen::MatrixXd::Zero(k, k);
  set.slots["ve"] = std::move(ve);
  return set;
}

}  // namespace

std::vector<BandFigure> SubModelBands(const ParameterSet& params, const BandRequest& request) {
  std::vector<BandFigure> out;
  const ParameterSet evaluated = WithStandInVe(params);
  const Mvem model = Mvem::FromPartialParameterSet(evaluated);
  const int n = std::max(2, request.samples);
  const std::vector<double> speeds = Linspace(request.speed_low, request.speed_high, n);
  std::vector<double> rpm;
  for (double w : speeds) rpm.push_back(w * kRadPerSecToRpm);
  if (params.has("throttle")) AddThrottleBands(params, request, model, n, &out);
  const std::vector<std::string> labels = PressureLabels(request.pressures);
  auto over_speed = [&](const char* slot, const char* name, std::string title, const char* ylabel,
                        double scale, bool measured,
                        std::function<FitJet(const MvemSignals<FitJet>&)> q) {
    if (!params.has(slot)) return false;
    FigureSpec s{{name, slot, std::move(title), "engine speed [rpm]", ylabel, {}, {}},
                 labels, rpm, speeds, scale,
                 [&request, q](const Mvem& m, size_t k, double w) {
                   return q(SignalsAt(m, w, request.pressures[k]));
                 },
                 measured};
    out.push_back(Evaluate(evaluated, request, std::move(s)));
    return true;
  };
  over_speed("ve", "band_ve",
             "ve: volumetric efficiency over speed at several manifold pressures, with 95 % "
             "confidence and prediction bands",
             "eta_v [-]", 1.0, true, [](const MvemSignals<FitJet>& s) { return s.eta_v; });
  const bool thermal =
      over_speed("thermal", "band_thermal",
                 "thermal: indicated efficiency over speed (lambda 1, MBT spark), with its 95 % "
                 "confidence band",
                 "eta_i [-]", 1.0, false, [](const MvemSignals<FitJet>& s) { return s.eta_i; });
  if (thermal) {
    out.back().notes.push_back(
        "no prediction band: eta_i is not measured, the thermal fit's response is brake power");
  }
  // The losses of a losses fit (motoring: what it measured), else the thermal fit's own.
  const bool losses = params.has("losses");
  over_speed(losses ? "losses" : "thermal", "band_losses",
             losses ? "losses: friction plus pumping power over speed, with 95 % confidence and "
                      "prediction bands"
                    : "thermal: its friction plus pumping power over speed, with the 95 % "
                      "confidence band",
             "loss power [kW]", 1e-3, losses,
             [](const MvemSignals<FitJet>& s) { return s.friction_power + s.pumping_power; });
  if (!params.has("ve") && !out.empty() && out.back().name == "band_losses") {
    out.back().notes.push_back(
        "a pumping form that reads the air flow takes the engine's, here from a default "
        "volumetric efficiency (the set has no ve slot)");
  }
  if (!losses && !out.empty() && out.back().name == "band_losses") {
    out.back().notes.push_back(
        "no prediction band: the losses are fitted jointly with eta_i to brake power");
  }
  if (params.has("load")) {
    FigureSpec s{{"band_load", "load",
                  "load: the dyno's absorbed power over speed, with 95 % confidence and "
                  "prediction bands",
                  "engine speed [rpm]", "load power [kW]", {}, {}},
                 {"load power"}, rpm, speeds, 1e-3,
                 [](const Mvem& m, size_t, double w) {
                   return SignalsAt(m, w, m.engine().ambient_pressure * 0.5).load_power;
                 },
                 true};
    out.push_back(Evaluate(evaluated, request, std::move(s)));
  }
  return out;
}

std::vector<StdMap> SubModelStdMaps(const ParameterSet& params, double speed_low,
                                    double speed_high, double pressure_low, double pressure_high,
                                    int nodes) {
  std::vector<StdMap> out;
  const std::vector<double> speeds = Linspace(speed_low, speed_high, nodes);
  const std::vector<double> pressures = Linspace(pressure_low, pressure_high, nodes);
  struct Q {
    const char* slot;
    const char* quantity;
    FitJet MvemSignals<FitJet>::*member;
  };
  for (const Q& q : {Q{"ve", "eta_v [-]", &MvemSignals<FitJet>::eta_v},
                     Q{"thermal", "eta_i [-]", &MvemSignals<FitJet>::eta_i}}) {
    if (!params.has(q.slot)) continue;
    const DeltaMethodResult d = JetDeltaMethod(params, [&](const Mvem& m) {
      std::vector<FitJet> y;
      for (double w : speeds) {
        for (double p : pressures) y.push_back(SignalsAt(m, w, p).*q.member);
      }
      return y;
    });
    StdMap map{std::string("pev_") + q.slot, q.slot, q.quantity, speeds, pressures, d.std, ""};
    std::set<std::string> notes(d.undetermined.begin(), d.undetermined.end());
    notes.erase("");
    for (const std::string& n : notes) map.note += (map.note.empty() ? "" : "; ") + n;
    out.push_back(std::move(map));
  }
  return out;
}

}  // namespace mvemcal
