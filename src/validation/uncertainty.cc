// Uncertainty: the delta method (central differences, or exact through Jets and the steady
// solve) and its Monte Carlo check.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

#include "validation/validation.h"

namespace mvemcal {
namespace {

// "slot: a b; slot2: c": the undetermined parameters a value moves with, by slot.
std::string DependsNote(const std::map<std::string, std::vector<std::string>>& depends) {
  std::string note;
  for (const auto& [slot, names] : depends) {
    note += fmt::format("{}{}: {}", note.empty() ? "" : "; ", slot, fmt::join(names, " "));
  }
  return note;
}

}  // namespace

DeltaMethodResult DeltaMethod(const ParameterSet& params,
                              const std::function<std::vector<double>(const Mvem&)>& f) {
  const std::vector<double> base = f(Mvem::FromParameterSet(params));
  std::vector<double> var(base.size(), 0.0);
  std::vector<std::map<std::string, std::vector<std::string>>> depends(base.size());
  auto perturbed = [&](const std::string& name, size_t j, double h) {
    ParameterSet plus = params, minus = params;
    plus.slots[name].values[j] += h;
    minus.slots[name].values[j] -= h;
    return std::make_pair(f(Mvem::FromParameterSet(plus)), f(Mvem::FromParameterSet(minus)));
  };
  for (const auto& [name, slot] : params.slots) {
    const Eigen::Index k = static_cast<Eigen::Index>(slot.values.size());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(base.size()), k);
    bool any = false;
    for (Eigen::Index j = 0; j < k; ++j) {
      const size_t uj = static_cast<size_t>(j);
      const double sd = std::sqrt(std::max(0.0, slot.covariance(j, j)));
      const bool undetermined = std::find(slot.undetermined.begin(), slot.undetermined.end(),
                                          slot.names[uj]) != slot.undetermined.end();
      if (undetermined) {
        // Which quantities move with it (a relative step): their variance is not known.
        const double h = 1e-6 * std::max(std::abs(slot.values[uj]), 1e-3);
        const auto [yp, ym] = perturbed(name, uj, h);
        for (size_t i = 0; i < base.size(); ++i) {
          if (std::abs(yp[i] - ym[i]) > 1e-9 * std::max(std::abs(base[i]), 1e-300)) {
            depends[i][name].push_back(slot.names[uj]);
          }
        }
      }
      if (sd <= 0.0) continue;
      any = true;
      const double h = 1e-2 * sd;
      const auto [yp, ym] = perturbed(name, uj, h);
      for (size_t i = 0; i < base.size(); ++i) {
        J(static_cast<Eigen::Index>(i), j) = (yp[i] - ym[i]) / (2.0 * h);
      }
    }
    if (!any) continue;
    const Eigen::MatrixXd V = J * slot.covariance * J.transpose();
    for (size_t i = 0; i < base.size(); ++i)
      var[i] += V(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i));
  }
  DeltaMethodResult out;
  for (size_t i = 0; i < base.size(); ++i) {
    const std::string note = DependsNote(depends[i]);
    out.std.push_back(note.empty() ? std::sqrt(std::max(0.0, var[i])) : NAN);
    out.undetermined.push_back(note.empty() ? note : "rank deficient: " + note);
  }
  return out;
}

DeltaMethodResult JetDeltaMethod(const ParameterSet& params, const ValuesJet& f,
                                 std::vector<double>* values) {
  // The slots the set has (a single fit's bands too); f reads only those.
  Mvem model = Mvem::FromPartialParameterSet(params);
  // Every parameter of the set, slot by slot: the columns of the Jacobian.
  std::vector<std::pair<std::string, size_t>> columns;
  for (const auto& [name, slot] : params.slots) {
    // The model's functions know their slot by SlotParameters::slot (Mvem::SeedParameters).
    if (slot.slot != name) {
      throw std::logic_error(
          fmt::format("JetDeltaMethod: slot entry '{}' names itself '{}'", name, slot.slot));
    }
    for (size_t j = 0; j < slot.values.size(); ++j) columns.push_back({name, j});
  }
  std::vector<double> value;
  for (const FitJet& y : f(model)) value.push_back(y.a);
  const Eigen::Index rows = static_cast<Eigen::Index>(value.size());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(columns.size()));
  for (size_t first = 0; first < columns.size(); first += kSteadySeeds) {
    const size_t last = std::min(columns.size(), first + kSteadySeeds);
    model.SeedParameters([&](const std::string& slot, size_t j) {
      for (size_t c = first; c < last; ++c) {
        if (columns[c].first == slot && columns[c].second == j) return static_cast<int>(c - first);
      }
      return -1;
    });
    const std::vector<FitJet> y = f(model);
    if (y.size() != value.size()) {
      throw std::logic_error("JetDeltaMethod: f returned another number of values when seeded");
    }
    for (Eigen::Index r = 0; r < rows; ++r) {
      for (size_t c = first; c < last; ++c) {
        J(r, static_cast<Eigen::Index>(c)) =
            y[static_cast<size_t>(r)].v[static_cast<int>(c - first)];
      }
    }
  }
  std::vector<double> var(value.size(), 0.0);
  std::vector<std::map<std::string, std::vector<std::string>>> depends(value.size()),
      bounded(value.size());
  Eigen::Index col = 0;
  for (const auto& entry : params.slots) {
    // Named, not bound: the lambda below captures them (C++17 cannot capture a binding).
    const std::string& name = entry.first;
    const auto& slot = entry.second;
    const Eigen::Index k = static_cast<Eigen::Index>(slot.values.size());
    const Eigen::MatrixXd Js = J.middleCols(col, k);
    const Eigen::VectorXd v = (Js * slot.covariance).cwiseProduct(Js).rowwise().sum();
    for (Eigen::Index r = 0; r < rows; ++r) var[static_cast<size_t>(r)] += v(r);
    // The values each of `names` moves by more than 1e-9 of them over a relative step of 1e-6.
    auto moving = [&](const std::vector<std::string>& names, auto* by_value) {
      for (const std::string& u : names) {
        const size_t j = static_cast<size_t>(std::find(slot.names.begin(), slot.names.end(), u) -
                                             slot.names.begin());
        if (j >= slot.values.size()) continue;
        const double step = 1e-6 * std::max(std::abs(slot.values[j]), 1e-3);
        for (Eigen::Index r = 0; r < rows; ++r) {
          const double y = value[static_cast<size_t>(r)];
          if (std::abs(Js(r, static_cast<Eigen::Index>(j))) * 2.0 * step >
              1e-9 * std::max(std::abs(y), 1e-300)) {
            (*by_value)[static_cast<size_t>(r)][name].push_back(u);
          }
        }
      }
    };
    moving(slot.undetermined, &depends);
    moving(slot.at_bound, &bounded);
    col += k;
  }
  DeltaMethodResult out;
  for (size_t r = 0; r < value.size(); ++r) {
    const std::string note = DependsNote(depends[r]);
    out.std.push_back(note.empty() && std::isfinite(value[r]) ? std::sqrt(std::max(0.0, var[r]))
                                                              : NAN);
    out.undetermined.push_back(note.empty() ? note : "rank deficient: " + note);
    out.at_bound.push_back(DependsNote(bounded[r]));
  }
  if (values != nullptr) *values = std::move(value);
  return out;
}

DeltaMethodResult SteadyDeltaMethod(const ParameterSet& params,
                                    const std::vector<SteadyQuery>& queries,
                                    const SteadyQuantitiesJet& q, std::vector<double>* values) {
  // The steady states are solved once, unseeded; the seeded passes differentiate them.
  const Mvem unseeded = Mvem::FromParameterSet(params);
  std::vector<SteadyPoint> points;
  for (const SteadyQuery& query : queries) points.push_back(SolveSteady(unseeded, query));
  const size_t width = q(MvemSignals<FitJet>{}, FitJet(0.0)).size();
  return JetDeltaMethod(
      params,
      [&](const Mvem& seeded) {
        std::vector<FitJet> y(width * points.size(), FitJet(NAN));
        for (size_t i = 0; i < points.size(); ++i) {
          if (!points[i].ok) continue;
          const std::vector<FitJet> yi = SteadySensitivity(seeded, queries[i], points[i], q);
          std::copy(yi.begin(), yi.end(), y.begin() + static_cast<std::ptrdiff_t>(i * width));
        }
        return y;
      },
      values);
}

std::vector<double> MonteCarloStd(const ParameterSet& params,
                                  const std::function<std::vector<double>(const Mvem&)>& f,
                                  int samples, unsigned long seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  // A square root of each slot's covariance (eigen-decomposition: semi-definite is fine).
  std::map<std::string, Eigen::MatrixXd> root;
  for (const auto& [name, slot] : params.slots) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(slot.covariance);
    root[name] = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  }
  std::vector<double> sum, sum2;
  int used = 0;
  for (int s = 0; s < samples; ++s) {
    ParameterSet draw = params;
    for (auto& [name, slot] : draw.slots) {
      const Eigen::Index k = static_cast<Eigen::Index>(slot.values.size());
      Eigen::VectorXd z(k);
      for (Eigen::Index j = 0; j < k; ++j) z(j) = normal(rng);
      const Eigen::VectorXd d = root[name] * z;
      for (Eigen::Index j = 0; j < k; ++j) slot.values[static_cast<size_t>(j)] += d(j);
    }
    const std::vector<double> y = f(Mvem::FromParameterSet(draw));
    if (std::any_of(y.begin(), y.end(), [](double v) { return !std::isfinite(v); })) continue;
    sum.resize(y.size(), 0.0);
    sum2.resize(y.size(), 0.0);
    for (size_t i = 0; i < y.size(); ++i) {
      sum[i] += y[i];
      sum2[i] += y[i] * y[i];
    }
    ++used;
  }
  std::vector<double> sd(sum.size());
  for (size_t i = 0; i < sum.size(); ++i) {
    const double mean = sum[i] / used;
    sd[i] = std::sqrt(std::max(0.0, (sum2[i] - used * mean * mean) / (used - 1)));
  }
  return sd;
}

}  // namespace mvemcal
