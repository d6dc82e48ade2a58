#include <fmt/format.h>

#include <cmath>

#include "fitters/slots/throttle_fit.h"
#include "model/common/error.h"

namespace mvemcal {

ThrottlePoints ThrottlePointsFromLogs(const std::vector<DynoLog>& logs, double p_ref, double t_ref,
                                      const SteadyStateOptions& steady) {
  return ThrottlePointsFromLogs(logs, CampaignOfLogs(logs, {}, steady), p_ref, t_ref);
}

ThrottlePoints ThrottlePointsFromLogs(const std::vector<DynoLog>& logs, const Campaign& campaign,
                                      double p_ref, double t_ref) {
  return TryThrottlePointsFromLogs(logs, campaign, p_ref, t_ref).OrThrow();
}

Expected<ThrottlePoints> TryThrottlePointsFromLogs(const std::vector<DynoLog>& logs,
                                                   const Campaign& campaign, double p_ref,
                                                   double t_ref) {
  ThrottlePoints points;
  for (const DynoLog& log : logs) {
    for (const char* q : {"throttle_angle", "manifold_pressure", "air_mass_flow",
                          "ambient_pressure", "ambient_temperature"}) {
      if (!log.has(q)) {
        return InputError(log.path, 0, 0,
                          fmt::format("the throttle fit needs {} (give it or an engine "
                                      "with defaults)",
                                      q));
      }
    }
    // The throttle's upstream state: the logged inlet (a boosted engine's, after the
    // intercooler), else the ambient.
    const char* upstream_p =
        log.has("throttle_inlet_pressure") ? "throttle_inlet_pressure" : "ambient_pressure";
    const char* upstream_t = log.has("throttle_inlet_temperature") ? "throttle_inlet_temperature"
                                                                   : "ambient_temperature";
    for (const OperatingPoint& p : campaign.PointsOf(log)) {
      const double p0 = p.mean.at(upstream_p);
      const double t0 = p.mean.at(upstream_t);
      points.angle.push_back(p.mean.at("throttle_angle"));
      points.pressure_ratio.push_back(p.mean.at("manifold_pressure") / p0);
      points.ambient_factor.push_back(p0 / p_ref * std::sqrt(t_ref / t0));
      points.flow.push_back(p.mean.at("air_mass_flow"));
      points.log.push_back(static_cast<int>(points.inputs.size()));
      points.line.push_back(p.first_line);
    }
    points.inputs.push_back({log.path, log.in_memory ? "" : Sha256OfFile(log.path)});
  }
  points.reference_pressure = p_ref;
  points.reference_temperature = t_ref;
  return points;
}

std::string ThrottlePointWhere(const ThrottlePoints& points, size_t i) {
  if (points.line.empty()) return "";
  return fmt::format("{}:{}", points.inputs.at(static_cast<size_t>(points.log[i])).path,
                     points.line[i]);
}

std::vector<std::pair<std::string, std::vector<double>>> ThrottleInputs(
    const ThrottlePoints& points) {
  std::vector<double> deg;
  for (double a : points.angle) deg.push_back(a * kRadToDeg);
  return {{"throttle angle [deg]", std::move(deg)}, {"Pm/P0 [-]", points.pressure_ratio}};
}

ThrottlePoints SubsetOf(const ThrottlePoints& points, const std::vector<size_t>& rows) {
  ThrottlePoints out;
  out.inputs = points.inputs;
  out.reference_pressure = points.reference_pressure;
  out.reference_temperature = points.reference_temperature;
  for (size_t i : rows) {
    out.angle.push_back(points.angle[i]);
    out.pressure_ratio.push_back(points.pressure_ratio[i]);
    out.ambient_factor.push_back(points.ambient_factor[i]);
    out.flow.push_back(points.flow[i]);
    if (!points.weight.empty()) out.weight.push_back(points.weight[i]);
    if (!points.line.empty()) {
      out.log.push_back(points.log[i]);
      out.line.push_back(points.line[i]);
    }
  }
  return out;
}

}  // namespace mvemcal
