#include "report/compare_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <set>

#include "model/common/atomic_file.h"
#include "model/common/text_escape.h"
#include "report/gnuplot.h"

namespace mvemcal {

namespace {

namespace fs = std::filesystem;

std::string Num(double v, int digits = 4) {
  if (std::isnan(v)) return "";
  return fmt::format("{:.{}g}", v, digits);
}

std::string Join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

std::vector<std::string> ExtraNames(const ComparisonResult& r) {
  std::set<std::string> names;
  for (const CandidateScore& s : r.ranked) {
    for (const auto& [k, v] : s.extras) names.insert(k);
  }
  return {names.begin(), names.end()};
}

std::string Plausibility(const CandidateScore& s) {
  return s.findings.empty() ? "plausible" : Join(s.findings, "; ");
}

}  // namespace

std::string RankingText(const ComparisonResult& r) {
  std::string out = fmt::format(
      "compare {}: {} candidates on {} points, ranked by {} ({}-fold CV, seed {}); RMSE in {}\n",
      r.slot, r.ranked.size() + r.failed.size(), r.n, r.rank_by, r.folds, r.seed, r.metric);
  size_t width = 9;
  for (const CandidateScore& s : r.ranked) width = std::max(width, s.id.size());
  width = std::min<size_t>(width, 60);
  out += fmt::format("{:>3} {:<{}} {:>3} {:>10} {:>10} {:>10} {:>10} {:>7} {:>10} {:>8} {}\n", "#",
                     "candidate", width, "k", "CV RMSE", "RMSE", "extrap.", "dAICc", "weight",
                     "rel p95 %", "physics", "not significant");
  int rank = 0;
  for (const CandidateScore& s : r.ranked) {
    out += fmt::format("{:>3} {:<{}} {:>3} {:>10} {:>10} {:>10} {:>10} {:>7} {:>10} {:>8} {}\n",
                       ++rank, s.id.substr(0, 60), width, s.k, Num(s.cv_rmse), Num(s.rmse),
                       Num(s.extrapolation_rmse), Num(s.delta_aicc, 3), Num(s.akaike_weight, 2),
                       Num(s.rel_p95, 3), s.findings.empty() ? "ok" : "FLAGGED",
                       Join(s.not_significant, ","));
  }
  for (const CandidateScore& s : r.failed) {
    out += fmt::format("  - {} failed: {}\n", s.id, s.failure);
  }
  for (const std::string& note : r.notes) out += "note: " + note + "\n";
  return out;
}

namespace {

// R^2 adjusted for the k free parameters: 1 - (1 - R^2) (n - 1) / (n - k); NaN for n <= k.
double AdjustedR2(const FitResult& f) {
  const double n = static_cast<double>(f.stats.n), k = static_cast<double>(f.stats.k);
  if (n <= k) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - (1.0 - f.stats.r2) * (n - 1.0) / (n - k);
}

}  // namespace

double PressRmse(const FitResult& f) {
  const PointDiagnostics& d = f.points;
  if (d.studentized.empty() || d.studentized.size() != d.leverage.size() || !(f.stats.s2 > 0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // t_i = r_i / (s sqrt(1 - h_i)), so the deleted residual r_i / (1 - h_i) = t_i s / sqrt(1 - h_i).
  double sum = 0.0;
  for (size_t i = 0; i < d.studentized.size(); ++i) {
    const double h = std::min(d.leverage[i], 1.0 - 1e-12);  // as FillPointDiagnostics has it
    const double e = d.studentized[i] * std::sqrt(f.stats.s2) / std::sqrt(1.0 - h);
    sum += e * e;
  }
  return std::sqrt(sum / static_cast<double>(d.studentized.size()));
}

std::string RankingCsv(const ComparisonResult& r) {
  const std::vector<std::string> extras = ExtraNames(r);
  std::string out =
      "rank,candidate,status,k,cv_rmse,rmse,max_abs_error,rel_median_pct,rel_p95_pct,aicc,bic,"
      "delta_aicc,akaike_weight,extrapolation_rmse,cv_failed_folds";
  for (const std::string& e : extras) out += "," + CsvField(e);
  out += ",not_significant,plausibility,reason,n,r2,adj_r2,press_rmse\n";
  int rank = 0;
  for (const CandidateScore& s : r.ranked) {
    out += fmt::format("{},{},ok,{},{},{},{},{},{},{},{},{},{},{},{}", ++rank, CsvField(s.id), s.k,
                       Num(s.cv_rmse, 9), Num(s.rmse, 9), Num(s.max_abs_error, 9),
                       Num(s.rel_median, 6), Num(s.rel_p95, 6), Num(s.aicc, 9), Num(s.bic, 9),
                       Num(s.delta_aicc, 6), Num(s.akaike_weight, 6), Num(s.extrapolation_rmse, 9),
                       s.cv_failures);
    for (const std::string& e : extras) {
      const auto it = s.extras.find(e);
      out += "," + (it == s.extras.end() ? std::string() : Num(it->second, 6));
    }
    std::string reason = s.cv_failure;
    if (s.cv_at_iteration_limit > 0) {
      reason += fmt::format("{}{} fold fit(s) stopped at the iteration limit",
                            reason.empty() ? "" : "; ", s.cv_at_iteration_limit);
    }
    out += fmt::format(",{},{},{},{},{},{},{}\n", CsvField(Join(s.not_significant, " ")),
                       CsvField(Plausibility(s)), CsvField(reason), s.fit.stats.n,
                       Num(s.fit.stats.r2, 9), Num(AdjustedR2(s.fit), 9), Num(PressRmse(s.fit), 9));
  }
  for (const CandidateScore& s : r.failed) {
    out += fmt::format(",{},failed,,,,,,,,,,,,", CsvField(s.id));
    for (size_t e = 0; e < extras.size(); ++e) out += ",";
    out += fmt::format(",,,{},,,,\n", CsvField(s.failure));
  }
  return out;
}

nlohmann::json RankingJson(const ComparisonResult& r) {
  nlohmann::json j = {
      {"slot", r.slot},   {"response", r.response}, {"metric", r.metric}, {"rank_by", r.rank_by},
      {"folds", r.folds}, {"seed", r.seed},         {"n", r.n},           {"notes", r.notes}};
  j["ranked"] = nlohmann::json::array();
  for (const CandidateScore& s : r.ranked) {
    nlohmann::json c = {{"id", s.id},
                        {"k", s.k},
                        {"cv_rmse", s.cv_rmse},
                        {"press_rmse", PressRmse(s.fit)},
                        {"rmse", s.rmse},
                        {"r2", s.fit.stats.r2},
                        {"adj_r2", AdjustedR2(s.fit)},
                        {"aicc", s.aicc},
                        {"bic", s.bic},
                        {"akaike_weight", s.akaike_weight},
                        {"findings", s.findings},
                        {"not_significant", s.not_significant},
                        {"fit", ToJson(s.fit)}};
    j["ranked"].push_back(std::move(c));
  }
  j["failed"] = nlohmann::json::array();
  for (const CandidateScore& s : r.failed)
    j["failed"].push_back({{"id", s.id}, {"failure", s.failure}});
  return j;
}

std::string Verdict(const ComparisonResult& r) {
  if (r.ranked.empty()) return "No candidate converged; see the failures below.";
  const CandidateScore& best = r.ranked.front();
  std::string v = fmt::format("**{}** ranks first by {} ({} = {}", MarkdownCode(best.id), r.rank_by,
                              r.rank_by,
                              Num(ScoreColumn(best, r.rank_by)));
  if (r.ranked.size() > 1) {
    const CandidateScore& second = r.ranked[1];
    const double a = ScoreColumn(best, r.rank_by), b = ScoreColumn(second, r.rank_by);
    v += fmt::format("; the runner-up {} has {}", MarkdownEscape(second.id), Num(b));
    if (std::isfinite(a) && std::isfinite(b) && a != 0.0) {
      v += fmt::format(", {:.1f} % {}", 100.0 * std::abs(b - a) / std::abs(a),
                       b >= a ? "worse" : "better");
    }
  }
  v += ")";
  if (std::isfinite(best.akaike_weight)) {
    v += fmt::format(" and holds {:.0f} % of the Akaike weight", 100.0 * best.akaike_weight);
  }
  v += ". ";
  // The candidate with the most Akaike weight, when it is another one.
  const auto heaviest = std::max_element(
      r.ranked.begin(), r.ranked.end(), [](const CandidateScore& a, const CandidateScore& b) {
        const double x = std::isnan(a.akaike_weight) ? -1.0 : a.akaike_weight;
        const double y = std::isnan(b.akaike_weight) ? -1.0 : b.akaike_weight;
        return x < y;
      });
  if (heaviest->id != best.id && std::isfinite(heaviest->akaike_weight)) {
    v += fmt::format("By AICc {} is preferred ({:.0f} % of the weight). ",
                     MarkdownEscape(heaviest->id),
                     100.0 * heaviest->akaike_weight);
  }
  v += best.findings.empty()
           ? "Its fitted forms pass every physics check. "
           : fmt::format("Its fitted forms fail physics checks: {}. ",
                         MarkdownEscape(Join(best.findings, "; ")));
  if (!best.not_significant.empty()) {
    v += fmt::format("Terms not significant at 5 %: {}. ",
                     MarkdownEscape(Join(best.not_significant, ", ")));
  }
  const auto extrap = std::min_element(
      r.ranked.begin(), r.ranked.end(), [](const CandidateScore& a, const CandidateScore& b) {
        const double x = std::isnan(a.extrapolation_rmse) ? INFINITY : a.extrapolation_rmse;
        const double y = std::isnan(b.extrapolation_rmse) ? INFINITY : b.extrapolation_rmse;
        return x < y;
      });
  if (std::isfinite(extrap->extrapolation_rmse)) {
    v += fmt::format(
        "Fitted on the interior of the {} range and asked for its ends, {} extrapolates best "
        "({}; the winner: {}).",
        r.axis, MarkdownEscape(extrap->id), Num(extrap->extrapolation_rmse),
        Num(best.extrapolation_rmse));
  }
  if (!r.failed.empty())
    v += fmt::format(" {} candidate(s) failed (listed below).", r.failed.size());
  return v;
}

std::string RankingMarkdown(const ComparisonResult& r) {
  std::string out = fmt::format("# Candidate forms of the {} slot\n\n", r.slot);
  out += fmt::format(
      "{} points; response {}; RMSE, CV RMSE and the extrapolation score in {}. Ranked by {} "
      "({}-fold cross-validation, fold seed {}).\n\n",
      r.n, r.response, r.metric, r.rank_by, r.folds, r.seed);
  out += Verdict(r) + "\n\n";
  out +=
      "| # | candidate | k | CV RMSE | RMSE | max abs error | rel. error median % | rel. error "
      "p95 % | AICc | BIC | dAICc | Akaike weight | extrapolation | not significant | physics |\n";
  out += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int rank = 0;
  for (const CandidateScore& s : r.ranked) {
    out += fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", ++rank,
        MarkdownCode(s.id), s.k, Num(s.cv_rmse), Num(s.rmse), Num(s.max_abs_error), Num(s.rel_median, 3),
        Num(s.rel_p95, 3), Num(s.aicc, 6), Num(s.bic, 6), Num(s.delta_aicc, 3),
        Num(s.akaike_weight, 2), Num(s.extrapolation_rmse), MarkdownEscape(Join(s.not_significant, ", ")),
        MarkdownEscape(Plausibility(s)));
  }
  const std::vector<std::string> extras = ExtraNames(r);
  if (!extras.empty()) {
    out += "\n| candidate |";
    for (const std::string& e : extras) out += " " + MarkdownEscape(e) + " |";
    out += "\n|---|";
    for (size_t i = 0; i < extras.size(); ++i) out += "---|";
    out += "\n";
    for (const CandidateScore& s : r.ranked) {
      out += "| " + MarkdownCode(s.id) + " |";
      for (const std::string& e : extras) {
        const auto it = s.extras.find(e);
        out += " " + (it == s.extras.end() ? std::string() : Num(it->second)) + " |";
      }
      out += "\n";
    }
  }
  if (!r.failed.empty()) {
    out += "\n## Failed candidates\n\n";
    for (const CandidateScore& s : r.failed) {
      out += fmt::format("- {}: {}\n", MarkdownCode(s.id), MarkdownEscape(s.failure));
    }
  }
  if (!r.notes.empty()) {
    out += "\n## Notes\n\n";
    for (const std::string& n : r.notes) out += "- " + MarkdownEscape(n) + "\n";
  }
  return out;
}

ComparisonFiles WriteComparison(const ComparisonResult& r, const std::string& dir, size_t plotted,
                                GnuplotBatch* shared, bool every_candidate_panel) {
  ComparisonFiles files;
  fs::create_directories(dir);
  const fs::path base(dir);
  WriteFileAtomically((base / "compare.csv").string(), RankingCsv(r));
  WriteFileAtomically((base / "compare.md").string(), RankingMarkdown(r));
  // (Text that is not UTF-8, from a log, is replaced, not a throw.)
  WriteFileAtomically(
      (base / "compare.json").string(),
      RankingJson(r).dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  files.written = {(base / "compare.csv").string(), (base / "compare.md").string(),
                   (base / "compare.json").string()};
  const size_t shown = std::min(plotted, r.ranked.size());

  std::vector<size_t> order(r.axis_value.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return r.axis_value[a] < r.axis_value[b]; });
  Plot fit{fmt::format("{}: the {} best candidates over the data", r.slot, shown),
           r.axis,
           r.response,
           {},
           false};
  // One candidate, one colour, in every figure: its rank's linetype (1-7); measured black (8).
  constexpr int kMeasured = 8;
  auto colour_of = [](size_t rank) { return static_cast<int>(rank % 7) + 1; };
  fit.series.push_back({"measured", r.axis_value, r.observed, true, false, kMeasured});
  Plot residuals{
      fmt::format("{}: residuals (measured - fitted)", r.slot), r.axis, r.response, {}, true};
  for (size_t c = 0; c < shown; ++c) {
    const CandidateScore& s = r.ranked[c];
    PlotSeries p{s.id, {}, {}, true, false, colour_of(c)},
        e{s.id, {}, {}, true, false, colour_of(c)};
    for (size_t i : order) {
      p.x.push_back(r.axis_value[i]);
      p.y.push_back(s.prediction[i]);
      e.x.push_back(r.axis_value[i]);
      e.y.push_back(r.observed[i] - s.prediction[i]);
    }
    fit.series.push_back(p);
    residuals.series.push_back(e);
  }
  std::vector<std::pair<std::string, Plot>> plots = {{"fit", fit}, {"residuals", residuals}};
  // Every fitted candidate over the data, one small panel each, in rank order.
  std::vector<Plot> panels;
  for (size_t c = 0; c < r.ranked.size(); ++c) {
    const CandidateScore& s = r.ranked[c];
    Plot p{fmt::format("#{} {}", c + 1, s.id.substr(0, 48)), "", "", {}, false};
    p.series.push_back({"measured", r.axis_value, r.observed, true});
    p.series.push_back({"fitted", r.axis_value, s.prediction, true});
    panels.push_back(std::move(p));
  }
  // Curves of the fitted forms, one figure each (g over the angle, f over Pm/P0).
  std::map<std::string, Plot> curves;
  auto add_curve = [&](const Curve& c, int colour) {
    Plot& p = curves[c.figure];
    if (p.title.empty()) {
      if (c.figure == "g") {
        p = {"throttle angle functions g(phi) as fitted (figure 4.6)",
             "throttle angle [deg]",
             "g [-]",
             {},
             false};
      } else if (c.figure == "f") {
        p = {"pressure ratio functions f(Pm/P0) as fitted (figure 4.5)",
             "Pm/P0 [-]",
             "f [-]",
             {},
             false};
      } else {
        p = {c.figure, "", "", {}, false};
      }
    }
    p.series.push_back({c.label, c.x, c.y, false, colour == kMeasured, colour});
  };
  for (const Curve& c : r.reference_curves) add_curve(c, kMeasured);  // dashed black
  std::set<std::string> seen;  // one f curve per f form in the throttle's figure
  for (size_t c = 0; c < shown; ++c) {
    for (const Curve& curve : r.ranked[c].curves) {
      if (!seen.insert(curve.figure + "|" + curve.label).second) continue;
      add_curve(curve, colour_of(c));
    }
  }
  for (auto& [name, p] : curves) plots.push_back({name == "g" ? "g_forms" : name + "_forms", p});
  GnuplotBatch own;
  GnuplotBatch& batch = shared != nullptr ? *shared : own;
  if (every_candidate_panel && !panels.empty()) {
    batch.AddPanels(fmt::format("{}: every candidate (measured: first colour, fitted: second) "
                                "over {}",
                                r.slot, r.axis),
                    panels, 4, (base / "candidates").string());
  }
  for (const auto& [name, p] : plots) batch.Add(p, (base / name).string());
  std::string error;
  if (shared == nullptr && !batch.Run(&error, &files.written)) {
    files.warnings.push_back("plots not drawn: " + error);
  }
  return files;
}

}  // namespace mvemcal
