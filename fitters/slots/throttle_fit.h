#pragma once
// The throttle slot: m_thr = M_thr * g(phi) * f(Pm/P0) * (P0/P0_ref) sqrt(T0_ref/T0), with g
// and f any registered throttle_angle and pressure forms, from throttle-flow points (steady
// operating points of a dyno log: angle, Pm/P0, P0, T0, air flow). The ambient factor keeps
// M_thr the wide-open choked flow at the engine's reference ambient when the logs carry
// their own upstream state.
//
// Identifiability: a g form that carries its own scale (the polynomials 4.17-4.19) makes
// M_thr and that scale inseparable. With `normalise` (the default) such a g is fitted as
// a = M_thr * theta and reported as M_thr = g_a(open) and theta = a / M_thr, so g(open) = 1;
// without it the fit reports the rank deficiency and names the combination.
//
// Five paths, each a function in throttle_fit.cc, chosen by the forms and options alone:
//   1. the physical form C_d(phi) A(phi) Psi: C_d's parameters (FitPhysicalThrottle);
//   2. a linear g and an f without parameters: streaming normal equations, one solve, no
//      iterations (FitStreamed; the seed's cos^3 x Crossley-Cook);
//   3. a linear g with f's parameters free: variable projection for f, then a short joint
//      polish (ProjectedStart, FitJointScaled);
//   4. the same with a robust loss, multistart or given start: the joint least squares;
//   5. any other g, or normalise off: M_thr, g's and f's jointly (FitScaledThrottle).
// Paths 2 and 3 are not expressible as one templated residual: 2 never forms residuals
// (memory and speed on sweeps of 10^6 points), 3 eliminates the linear coefficients inside
// the cost. Both are checked against path 4 in throttle_fit_test.cc.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "data/dynolog/campaign.h"
#include "data/dynolog/dyno_log.h"
#include "data/dynolog/steady_state.h"
#include "fitters/core/fit_result.h"
#include "fitters/core/least_squares.h"
#include "model/common/expected.h"
#include "model/forms/constants.h"
#include "model/forms/registry.h"

namespace mvemcal {

struct ThrottlePoints {
  std::vector<double> angle;  // rad
  std::vector<double> pressure_ratio;
  std::vector<double> ambient_factor;  // (P0/P0_ref) sqrt(T0_ref/T0)
  std::vector<double> flow;            // kg/s
  std::vector<double> weight;          // empty: unweighted
  // Where each point comes from: its log (an index into `inputs`) and the file line of its
  // row or window (empty for points made in code).
  std::vector<int> log, line;
  std::vector<InputFile> inputs;
  double reference_pressure = 100e3;     // P0_ref of the ambient factor [Pa]
  double reference_temperature = 300.0;  // T0_ref [K]
  size_t size() const { return flow.size(); }
};

// The steady points of throttle logs (windows of time series, rows of tables). Pm/P0 and the
// ambient factor take the throttle's upstream state: throttle_inlet_pressure and
// throttle_inlet_temperature where a log has them (a boosted engine), else the ambient.
// The logs' points are the campaign's (each log one of its own).
ThrottlePoints ThrottlePointsFromLogs(const std::vector<DynoLog>& logs, const Campaign& campaign,
                                      double reference_pressure, double reference_temperature);
// The same, or the log that lacks what the throttle fit needs.
Expected<ThrottlePoints> TryThrottlePointsFromLogs(const std::vector<DynoLog>& logs,
                                                   const Campaign& campaign,
                                                   double reference_pressure,
                                                   double reference_temperature);
// The same of logs on their own, with these steady-state options.
ThrottlePoints ThrottlePointsFromLogs(const std::vector<DynoLog>& logs, double reference_pressure,
                                      double reference_temperature,
                                      const SteadyStateOptions& steady);

// The g that `fit pressure` fits an f with when none is named.
inline const char* const kPressureFitG = "g.poly3";

struct ThrottleFitOptions {
  std::string g_form = DefaultFormId(Slot::kThrottleAngle);
  std::string f_form = DefaultFormId(Slot::kPressure);
  // User-defined forms (MakeExpressionForm) replace g_form / f_form when set.
  std::shared_ptr<FormInfo> g_custom;
  std::shared_ptr<FormInfo> f_custom;
  bool normalise = true;
  // The physical form instead: m = C_d(phi) A_thr(phi) P0 / sqrt(R T0) Psi(Pm/P0), with
  // cd_form and area_form from the registry and the isentropic flow function (gamma of the
  // engine). Set by a --form of the shape cd.X*area.Y.
  bool physical = false;
  std::string cd_form = DefaultFormId(Slot::kDischarge);
  std::string area_form = DefaultFormId(Slot::kThrottleArea);
  bool fast_path = true;  // use the direct QR solve when it applies
  // Per-point diagnostics of the streamed direct solve (a second pass over the points); off
  // only to time that pass (the bench).
  bool point_diagnostics = true;
  // Start values in the result's order (M_thr, g's, f's; or C_d's), e.g. a previous fit.
  std::vector<double> start;
  // Points nearer Pm = P0 than this carry almost no information on the throttle: the flow is
  // set by the engine and f is so steep there that 0.1 kPa of pressure noise moves the
  // prediction by tens of percent. They are left out (and counted in a warning). Empty: the
  // cut is chosen from the points by cross-validation (fitters/slots/pressure_cut.h) and the
  // choice is a note of the fit.
  std::optional<double> max_pressure_ratio;
  // Sensor errors on flow are relative (about 1 %): weight each point by 1 / flow^2.
  bool relative_errors = true;
  // ... by the fit's own predicted flow (a refit weighted by the first fit's flow; the cut
  // is chosen on one-pass fits), not by the noisy measured one, which favours points
  // measured low and biases the fit (0.4 % under 2 % outliers). Off: the measured flow.
  bool model_weights = true;
  LeastSquaresOptions least_squares;
};

// The options of a throttle form id, G*F (g.cos3*f.crossley_cook) or the physical
// cd.X*area.Y; an InputError naming `what` (the option it came from) for anything else.
ThrottleFitOptions ThrottleFitOptionsOf(const std::string& form, const std::string& what);

// Not fitted (FitResult::termination, with why) where the points cannot carry the fit: too
// few for its parameters, or a flow of zero or less below the upstream pressure (a sensor
// dropout, named by file and line). Options that name no form are an InputError.
FitResult FitThrottle(const ThrottlePoints& points, const Constants& constants,
                      const ThrottleFitOptions& options);

// The flow [kg/s] at every point (all of them, whatever their pressure ratio) with the
// parameter values of a FitThrottle result with these options, in its order: M_thr, g's,
// f's (or C_d's for the physical form).
std::vector<double> PredictThrottle(const ThrottlePoints& points, const Constants& constants,
                                    const ThrottleFitOptions& options,
                                    const std::vector<double>& values);

// "FILE:LINE" of point i (OperatingPoint::where), empty for points made in code.
std::string ThrottlePointWhere(const ThrottlePoints& points, size_t i);

// Fits of one form on many subsets of one set of points (the fold fits of the cut's choice),
// each the values FitThrottle gives on that subset (M_thr, then g's and f's parameters). A
// form on the streamed path (a normalised linear g, an f without parameters, one pass: no
// model weights) has its rows computed once, so each subset costs a k x k solve; any other
// form is fitted by FitThrottle on the subset.
class ThrottleSubsetFits {
 public:
  // `points` must outlive this.
  ThrottleSubsetFits(const ThrottlePoints& points, const Constants& constants,
                     const ThrottleFitOptions& options);
  ~ThrottleSubsetFits();
  // The fit on points[rows]; nullopt where FitThrottle's would not converge or not fit (too
  // few points, a flow it refuses).
  std::optional<std::vector<double>> Fit(const std::vector<size_t>& rows) const;

 private:
  struct Rows;
  const ThrottlePoints& points_;
  Constants constants_;
  ThrottleFitOptions options_;
  std::unique_ptr<Rows> streamed_;
};

// The model of PredictThrottle as a product at each point: a factor of the angle (M_thr
// g(phi), or the physical C_d A K P0 / sqrt(R T0), with the ambient factor) times f(Pm/P0)
// (f's parameters bound). For what asks for the flow at many pressure ratios and one angle
// (the steady Pm/P0 of the cut's choice): the angle's forms are evaluated once.
struct ThrottleFactors {
  std::vector<double> angle;
  // f (or the isentropic Psi) at n pressure ratios in one call.
  std::function<void(const double* pressure_ratio, size_t n, double* out)> pressure;
};
ThrottleFactors ThrottleFactorsAt(const ThrottlePoints& points, const Constants& constants,
                                  const ThrottleFitOptions& options,
                                  const std::vector<double>& values);

// The points at `rows`, in that order (inputs and references kept).
ThrottlePoints SubsetOf(const ThrottlePoints& points, const std::vector<size_t>& rows);

// The points' inputs by name with unit, throttle angle [deg] and Pm/P0 [-] (the report's
// residual plots).
std::vector<std::pair<std::string, std::vector<double>>> ThrottleInputs(
    const ThrottlePoints& points);

}  // namespace mvemcal
