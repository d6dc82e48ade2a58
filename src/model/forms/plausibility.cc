#include "model/forms/plausibility.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "model/forms/thermal_efficiency.h"

namespace mvemcal {
namespace {

struct Sample {
  std::vector<double> x;
  std::vector<double> y;
};

std::pair<double, double> EnvelopeOf(const Signal& in, const Constants& c,
                                     const InputEnvelope& envelope) {
  if (in.name == "throttle_angle") return {c.closed_angle, c.open_angle};
  if (in.name == "pressure_ratio") return {0.0, 1.0};
  if (const auto it = envelope.find(in.name); it != envelope.end()) return it->second;
  return {in.lower, in.upper};
}

// Grid samples for up to 4 inputs, seeded uniform samples beyond (std::mt19937, seed 1).
std::vector<std::vector<double>> InputPoints(const FormInfo& form, const Constants& c,
                                             const InputEnvelope& envelope) {
  const size_t d = form.inputs.size();
  std::vector<std::pair<double, double>> box;
  for (const Signal& in : form.inputs) box.push_back(EnvelopeOf(in, c, envelope));
  std::vector<std::vector<double>> points;
  if (d == 0) return {{}};
  if (d <= 4) {
    const int per_axis = d == 1 ? 201 : d == 2 ? 41 : d == 3 ? 17 : 9;
    size_t total = 1;
    for (size_t i = 0; i < d; ++i) total *= static_cast<size_t>(per_axis);
    for (size_t k = 0; k < total; ++k) {
      std::vector<double> x(d);
      size_t rest = k;
      for (size_t i = 0; i < d; ++i) {
        const int j = static_cast<int>(rest % static_cast<size_t>(per_axis));
        rest /= static_cast<size_t>(per_axis);
        x[i] = box[i].first + (box[i].second - box[i].first) * j / (per_axis - 1);
      }
      points.push_back(std::move(x));
    }
    return points;
  }
  std::mt19937 rng(1);
  for (int k = 0; k < 4096; ++k) {
    std::vector<double> x(d);
    for (size_t i = 0; i < d; ++i) {
      x[i] = std::uniform_real_distribution<double>(box[i].first, box[i].second)(rng);
    }
    points.push_back(std::move(x));
  }
  return points;
}

std::string Where(const FormInfo& form, const std::vector<double>& x) {
  if (x.empty()) return "";
  std::string out = " at ";
  for (size_t i = 0; i < x.size(); ++i) {
    if (i > 0) out += ", ";
    out +=
        fmt::format("{} = {}", form.inputs[i].name, FormatForHumans(x[i], form.inputs[i].si_unit));
  }
  return out;
}

double Tolerance(double bound) { return 1e-9 * (1.0 + std::abs(bound)); }

// Along a single input: the first rise-then-fall (or fall-then-rise) of output 0.
void CheckMonotone(const FormInfo& form, const std::vector<Sample>& samples, bool increasing,
                   std::vector<Finding>* findings) {
  if (form.inputs.size() != 1 || samples.size() < 2) return;
  const double sign = increasing ? 1.0 : -1.0;
  size_t extreme = 0;  // running max (increasing) or min (decreasing) so far
  for (size_t i = 1; i < samples.size(); ++i) {
    const double scale = 1e-9 * (1.0 + std::abs(samples[extreme].y[0]));
    if (sign * (samples[i].y[0] - samples[extreme].y[0]) < -scale) {
      // Find the worst value after the extreme.
      size_t worst = i;
      for (size_t j = i; j < samples.size(); ++j) {
        if (sign * (samples[j].y[0] - samples[worst].y[0]) < 0) worst = j;
      }
      const Signal& in = form.inputs[0];
      findings->push_back(
          {"monotone",
           fmt::format(
               "{} is not {} in {}: {} {} at {} = {}, then {} {} at {}", form.outputs[0].name,
               increasing ? "non-decreasing" : "non-increasing", in.name,
               increasing ? "rises to" : "falls to", fmt::format("{:.4g}", samples[extreme].y[0]),
               in.name, FormatForHumans(samples[extreme].x[0], in.si_unit),
               increasing ? "falls to" : "rises to", fmt::format("{:.4g}", samples[worst].y[0]),
               FormatForHumans(samples[worst].x[0], in.si_unit))});
      return;
    }
    if (sign * (samples[i].y[0] - samples[extreme].y[0]) > 0) extreme = i;
  }
}

}  // namespace

std::string FormatForHumans(double si_value, const std::string& si_unit) {
  if (si_unit == "rad") return fmt::format("{:.4g} deg", si_value * kRadToDeg);
  if (si_unit == "rad/s") return fmt::format("{:.4g} rpm", si_value * kRadPerSecToRpm);
  if (si_unit == "Pa") return fmt::format("{:.4g} kPa", si_value * kPaToKpa);
  if (si_unit == "W") return fmt::format("{:.4g} kW", si_value * 1e-3);
  return fmt::format("{:.4g} {}", si_value, si_unit);
}

PlausibilityReport CheckPlausibility(const FormInfo& form, const std::vector<double>& params,
                                     const Constants& c, const InputEnvelope& envelope) {
  PlausibilityReport report;
  report.form_id = form.id;
  std::vector<Sample> samples;
  for (std::vector<double>& x : InputPoints(form, c, envelope)) {
    Sample s;
    s.y.resize(form.outputs.size());
    form.evaluate(c, params.data(), x.data(), s.y.data());
    s.x = std::move(x);
    samples.push_back(std::move(s));
  }

  // Finite and in range, the worst point per output.
  for (size_t o = 0; o < form.outputs.size(); ++o) {
    const Signal& out = form.outputs[o];
    const Sample* worst = nullptr;
    double worst_excess = 0.0;
    for (const Sample& s : samples) {
      const double y = s.y[o];
      if (!std::isfinite(y)) {
        report.findings.push_back(
            {"finite", fmt::format("{} is not finite ({}){}", out.name, y, Where(form, s.x))});
        worst = nullptr;
        break;
      }
      const double excess =
          std::max(out.lower - y - Tolerance(out.lower), y - out.upper - Tolerance(out.upper));
      if (excess > worst_excess) {
        worst_excess = excess;
        worst = &s;
      }
    }
    if (worst != nullptr) {
      report.findings.push_back(
          {"range",
           fmt::format("{} = {:.4g} is outside its plausible range [{:g}, {:g}]{}", out.name,
                       worst->y[o], out.lower, out.upper, Where(form, worst->x))});
    }
  }

  switch (form.slot) {
    case Slot::kThrottleAngle: {
      CheckMonotone(form, samples, /*increasing=*/true, &report.findings);
      if (form.normalised && !samples.empty()) {
        const double g_open = samples.back().y[0];
        if (std::abs(g_open - 1.0) > 0.02) {
          report.findings.push_back(
              {"normalised", fmt::format("g(open) = g({}) = {:.4g}, expected 1 for a "
                                         "normalised throttle angle function",
                                         FormatForHumans(c.open_angle, "rad"), g_open)});
        }
      }
      break;
    }
    case Slot::kThrottleArea: {
      CheckMonotone(form, samples, /*increasing=*/true, &report.findings);
      const double bore_area = kPi / 4.0 * c.throttle_bore * c.throttle_bore;
      for (const Sample& s : samples) {
        if (s.y[0] > bore_area * (1.0 + 1e-9)) {
          report.findings.push_back(
              {"range", fmt::format("throttle area {:.4g} m^2 exceeds the bore area {:.4g} m^2{}",
                                    s.y[0], bore_area, Where(form, s.x))});
          break;
        }
      }
      break;
    }
    case Slot::kPressure: {
      CheckMonotone(form, samples, /*increasing=*/false, &report.findings);
      double f1 = 0.0;
      const double one = 1.0;
      form.evaluate(c, params.data(), &one, &f1);
      if (std::abs(f1) > 1e-9) {
        report.findings.push_back(
            {"f(1)=0", fmt::format("f(1) = {:.4g}: no pressure difference must mean no flow", f1)});
      }
      break;
    }
    case Slot::kThermalEfficiency: {
      const double otto = OttoEfficiency(c.compression_ratio, c.gamma);
      if (form.id == OttoThermalEfficiency::kId) break;
      for (const Sample& s : samples) {
        if (s.y[0] >= otto) {
          report.findings.push_back(
              {"otto", fmt::format("eta_i = {:.4g} is not below the Otto limit {:.4g} "
                                   "(r = {:g}, gamma = {:g}){}",
                                   s.y[0], otto, c.compression_ratio, c.gamma, Where(form, s.x))});
          break;
        }
      }
      break;
    }
    default:
      break;
  }
  return report;
}

}  // namespace mvemcal
