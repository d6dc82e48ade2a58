#include "fitters/core/fit_result.h"

#include <fmt/format.h>
#include <openssl/evp.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <stdexcept>

#include "model/common/error.h"

namespace mvemcal {

const ParameterEstimate& FitResult::param(const std::string& name) const {
  for (const ParameterEstimate& p : params) {
    if (p.name == name) return p;
  }
  throw std::out_of_range("no parameter " + name);
}

namespace {

nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

std::string FlaggedPointsWarning(const PointDiagnostics& d) {
  if (d.flagged.empty()) return "";
  std::string list;
  for (size_t k = 0; k < d.flagged.size() && k < 10; ++k) {
    const size_t row = d.flagged[k];
    const std::string where = row < d.where.size() && !d.where[row].empty()
                                  ? d.where[row]
                                  : fmt::format("point {}", row + 1);
    list += fmt::format("{}{} ({:+.1f})", list.empty() ? "" : ", ", where, d.studentized[row]);
  }
  if (d.flagged.size() > 10) list += fmt::format(" and {} more", d.flagged.size() - 10);
  return fmt::format("{} of {} points have a studentized residual beyond +/-{:g} (outliers?): {}",
                     d.flagged.size(), d.studentized.size(), PointDiagnostics::kThreshold, list);
}

void WarnIfWorseThanConstant(FitResult* result) {
  const double r2 = result->stats.r2;
  if (!(r2 < -1e-9)) return;  // not the rounding of an exact 0
  const std::string warning = fmt::format(
      "R^2 = {:.3g}: the fit explains its {} points worse than a constant (their mean) would",
      r2, result->stats.n);
  for (const std::string& w : result->warnings) {
    if (w.rfind("R^2 = ", 0) == 0) return;
  }
  result->warnings.push_back(warning);
}

nlohmann::json ToJson(const FitResult& r) {
  nlohmann::json j;
  j["slot"] = r.slot;
  j["form"] = r.form_id;
  if (!r.expression.empty()) j["expression"] = r.expression;
  if (!r.grid.empty()) j["grid"] = GridToJson(r.grid);
  j["parameters"] = nlohmann::json::array();
  for (const ParameterEstimate& p : r.params) {
    j["parameters"].push_back({{"name", p.name},
                               {"value", p.value},
                               {"std_error", Number(p.std_error)},
                               {"ci95", {Number(p.ci_low), Number(p.ci_high)}},
                               {"t", Number(p.t_statistic)},
                               {"p_value", Number(p.p_value)},
                               {"unit", p.unit},
                               {"fixed", p.fixed},
                               {"at_bound", p.at_bound},
                               {"bounds", {Number(p.lower), Number(p.upper)}},
                               {"profile95", {Number(p.profile_low), Number(p.profile_high)}}});
  }
  j["statistics"] = {{"n", r.stats.n},
                     {"k", r.stats.k},
                     {"rss", r.stats.rss},
                     {"s2", Number(r.stats.s2)},
                     {"rmse", r.stats.rmse},
                     {"r2", Number(r.stats.r2)},
                     {"aicc", Number(r.stats.aicc)},
                     {"bic", Number(r.stats.bic)},
                     {"cv_rmse", Number(r.stats.cv_rmse)},
                     {"relative_residuals", r.stats.relative}};
  nlohmann::json corr = nlohmann::json::array();
  for (int a = 0; a < r.correlation.rows(); ++a) {
    nlohmann::json row = nlohmann::json::array();
    for (int b = 0; b < r.correlation.cols(); ++b) row.push_back(Number(r.correlation(a, b)));
    corr.push_back(row);
  }
  j["correlation"] = corr;
  j["rank"] = r.rank;
  j["converged"] = r.converged();
  j["solver_summary"] = r.solver_summary;
  j["warnings"] = r.warnings;
  if (!r.notes.empty()) j["notes"] = r.notes;
  if (!r.points.empty()) {
    // The flagged rows (0-based, of the fitted observations) with their diagnostics.
    nlohmann::json flagged = nlohmann::json::array();
    for (size_t i : r.points.flagged) {
      nlohmann::json point = {{"row", i},
                              {"studentized_residual", Number(r.points.studentized[i])},
                              {"leverage", Number(r.points.leverage[i])},
                              {"cooks_distance", Number(r.points.cooks_distance[i])}};
      if (i < r.points.where.size() && !r.points.where[i].empty()) {
        point["where"] = r.points.where[i];
      }
      flagged.push_back(std::move(point));
    }
    j["outliers"] = {{"rule", "|studentized residual| > threshold"},
                     {"threshold", PointDiagnostics::kThreshold},
                     {"flagged", flagged}};
  } else {
    j["outliers"] = {{"rule",
                      "not computed for this fit (no degrees of freedom, or a one-parameter "
                      "dynamics fit, whose samples are correlated)"}};
  }
  if (!r.excluded.empty()) {
    nlohmann::json excluded = nlohmann::json::array();
    for (const ExcludedPoint& e : r.excluded) {
      excluded.push_back({{"where", e.where}, {"reason", e.reason}});
    }
    j["excluded"] = excluded;
  }
  nlohmann::json inputs = nlohmann::json::array();
  for (const InputFile& f : r.inputs) inputs.push_back({{"file", f.path}, {"sha256", f.sha256}});
  j["provenance"] = {
      {"inputs", inputs}, {"mvemcal_version", r.version}, {"command_line", r.command_line}};
  return j;
}

SlotParameters ToSlotParameters(const FitResult& r) {
  SlotParameters s;
  s.slot = r.slot;
  s.form_id = r.form_id;
  s.expression = r.expression;
  s.grid = r.grid;
  const Eigen::Index k = static_cast<Eigen::Index>(r.params.size());
  std::vector<double> se(r.params.size(), 0.0);
  for (size_t i = 0; i < r.params.size(); ++i) {
    const ParameterEstimate& p = r.params[i];
    s.names.push_back(p.name);
    s.values.push_back(p.value);
    if (!p.fixed && !std::isfinite(p.std_error)) s.undetermined.push_back(p.name);
    if (!p.fixed && p.at_bound) s.at_bound.push_back(p.name);
    if (!p.fixed && std::isfinite(p.std_error)) se[i] = p.std_error;
  }
  s.covariance = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) {
      double c = a == b ? 1.0 : 0.0;
      if (r.correlation.rows() == k && r.correlation.cols() == k &&
          std::isfinite(r.correlation(a, b))) {
        c = r.correlation(a, b);
      }
      s.covariance(a, b) = c * se[static_cast<size_t>(a)] * se[static_cast<size_t>(b)];
    }
  }
  s.fit = ToJson(r);
  return s;
}

FitResult NotFitted(std::string why) {
  FitResult r;
  r.termination = FitTermination::kNotFitted;
  r.message = std::move(why);
  return r;
}

FitResult NotFitted(const InputError& why) {
  FitResult r = NotFitted(std::string(why.what()));
  r.reason = std::make_shared<const InputError>(why);
  return r;
}

void FitResult::ThrowIfNotFitted() const {
  if (fitted()) return;
  if (reason) throw *reason;
  throw InputError(message);
}

std::string FitResult::BriefReport() const {
  std::string ended = !fitted()          ? "NOT fitted: " + message
                      : !converged()      ? std::string("NOT converged")
                      : iterations > 0 ? fmt::format("converged in {} iterations", iterations)
                                       : std::string("solved directly");
  if (rank_deficient) ended += fmt::format(", rank {} of {} free parameters", rank, stats.k);
  return fmt::format("fit {} {}: n = {}, k = {}, RMSE = {:.6g}{}, R^2 = {:.6f}, {}", slot,
                     form_id, stats.n, stats.k, stats.rmse, stats.relative ? " (relative)" : "",
                     stats.r2, ended);
}

std::string Report(const FitResult& r) {
  std::string out;
  out += fmt::format("fit {} {}{}\n", r.slot, r.form_id,
                     r.expression.empty() ? "" : ": " + r.expression);
  out += fmt::format("  {:<12} {:>14} {:>11} {:>27} {:>8} {:>9}  {}\n", "parameter", "value",
                     "std error", "95 % interval", "t", "p", "unit");
  for (const ParameterEstimate& p : r.params) {
    const std::string ci = std::isfinite(p.ci_low)
                               ? fmt::format("[{:.6g}, {:.6g}]", p.ci_low, p.ci_high)
                               : std::string("-");
    std::string flags;
    if (p.fixed) flags += " (fixed)";
    if (p.at_bound) flags += " (at bound)";
    out += fmt::format("  {:<12} {:>14.8g} {:>11.4g} {:>27} {:>8.3g} {:>9.3g}  {}{}\n", p.name,
                       p.value, p.std_error, ci, p.t_statistic, p.p_value, p.unit, flags);
    if (std::isfinite(p.profile_low) || std::isfinite(p.profile_high)) {
      out += fmt::format("  {:<12} profile 95 % interval [{:.6g}, {:.6g}]\n", "", p.profile_low,
                         p.profile_high);
    }
  }
  out += fmt::format(
      "  n = {}, k = {}, RSS = {:.6g}, RMSE = {:.6g}, R^2 = {:.6f}, AICc = {:.6g}, "
      "BIC = {:.6g}{}\n",
      r.stats.n, r.stats.k, r.stats.rss, r.stats.rmse, r.stats.r2, r.stats.aicc, r.stats.bic,
      std::isfinite(r.stats.cv_rmse) ? fmt::format(", CV RMSE = {:.6g}", r.stats.cv_rmse)
                                     : std::string());
  if (r.correlation.rows() > 1) {
    out += "  correlations |r| > 0.9:";
    bool any = false;
    for (int a = 0; a < r.correlation.rows(); ++a) {
      for (int b = a + 1; b < r.correlation.cols(); ++b) {
        if (std::abs(r.correlation(a, b)) > 0.9) {
          out += fmt::format(" {}/{} {:.3f}", r.params[static_cast<size_t>(a)].name,
                             r.params[static_cast<size_t>(b)].name, r.correlation(a, b));
          any = true;
        }
      }
    }
    out += any ? "\n" : " none\n";
  }
  out += fmt::format("  {}: {}\n", r.converged() ? "converged" : "NOT converged", r.solver_summary);
  for (const std::string& w : r.warnings) out += "  warning: " + w + "\n";
  for (const std::string& n : r.notes) out += "  note: " + n + "\n";
  return out;
}

namespace {

std::string Sha256Of(const std::function<void(EVP_MD_CTX*)>& feed) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  feed(ctx);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_DigestFinal_ex(ctx, digest, &length);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) hex += fmt::format("{:02x}", digest[i]);
  return hex;
}

}  // namespace

std::string Sha256OfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, 0, "cannot open the file to hash it");
  return Sha256Of([&](EVP_MD_CTX* ctx) {
    char buffer[1 << 16];
    while (in) {
      in.read(buffer, sizeof(buffer));
      EVP_DigestUpdate(ctx, buffer, static_cast<size_t>(in.gcount()));
    }
  });
}

std::string Sha256OfBytes(const std::string& bytes) {
  return Sha256Of([&](EVP_MD_CTX* ctx) { EVP_DigestUpdate(ctx, bytes.data(), bytes.size()); });
}

}  // namespace mvemcal
