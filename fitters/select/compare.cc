#include "fitters/select/compare.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <functional>
#include <mutex>
#include <numeric>
#include <random>
#include <thread>

#include "model/common/error.h"
#include "model/common/quantile.h"

namespace mvemcal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double WeightOf(const ComparisonProblem& p, size_t i) {
  return p.weight.empty() ? 1.0 : p.weight[i];
}

// sqrt(sum w e^2 / n) over rows, from predictions at every row; NaN if any is not finite.
double WeightedRmse(const ComparisonProblem& p, const std::vector<size_t>& rows,
                    const std::vector<double>& prediction) {
  if (rows.empty()) return kNaN;
  double sum = 0.0;
  for (size_t i : rows) {
    const double e = p.observed[i] - prediction[i];
    sum += WeightOf(p, i) * e * e;
  }
  return std::sqrt(sum / static_cast<double>(rows.size()));
}

// A fit stopped by the iteration limit whose cost had fallen still predicts.
bool AtIterationLimit(const FitResult& r) {
  return r.termination == FitTermination::kIterationLimit && std::isfinite(r.stats.rss);
}

// Too few rows, a model not finite at its start, an input the logs lack: the candidate's
// failure, as a solve that did not converge is.
bool Converged(const FitResult& r, std::string* why) {
  if (!r.fitted()) {
    *why = r.message;
    return false;
  }
  if (!r.converged()) {
    *why = "did not converge: " + r.solver_summary;
    return false;
  }
  if (!std::isfinite(r.stats.rss)) {
    *why = "non-finite residuals";
    return false;
  }
  return true;
}

// The fit on all rows of a candidate and its scores there.
void Score(const ComparisonProblem& problem, const Candidate& c, CandidateScore* s) {
  const size_t n = problem.observed.size();
  s->id = c.id;
  std::vector<size_t> all(n);
  std::iota(all.begin(), all.end(), size_t{0});
  s->fit = c.fit(all, nullptr);
  if (!Converged(s->fit, &s->failure)) return;
  s->prediction = c.predict(s->fit);
  s->ok = true;
  // Effective parameters: the identifiable directions of a rank-deficient fit.
  s->k = s->fit.rank > 0 ? std::min<size_t>(s->fit.stats.k, static_cast<size_t>(s->fit.rank))
                         : s->fit.stats.k;
  s->rmse = WeightedRmse(problem, all, s->prediction);
  s->aicc = s->fit.stats.aicc;
  s->bic = s->fit.stats.bic;
  std::vector<double> abs_err, rel_err;
  for (size_t i = 0; i < n; ++i) {
    const double e = std::abs(problem.observed[i] - s->prediction[i]);
    abs_err.push_back(e);
    if (problem.observed[i] != 0.0) rel_err.push_back(100.0 * e / std::abs(problem.observed[i]));
  }
  s->max_abs_error = *std::max_element(abs_err.begin(), abs_err.end());
  s->rel_median = Quantile(rel_err, 0.5);
  s->rel_p95 = Quantile(rel_err, 0.95);
  for (const ParameterEstimate& p : s->fit.params) {
    if (!p.fixed && std::isfinite(p.p_value) && p.p_value > 0.05) {
      s->not_significant.push_back(p.name);
    }
  }
  if (c.check) s->findings = c.check(s->fit);
  if (c.extras) s->extras = c.extras(s->fit);
  if (c.curves) s->curves = c.curves(s->fit);
}

// One held-out fit of a candidate: fold k (k < folds) or the interior of the axis (k = folds).
struct SubFit {
  bool done = false, ok = false, at_limit = false;
  std::string why;
  std::vector<double> prediction;
};

void RunSubFit(const ComparisonProblem& problem, const Candidate& c, const CandidateScore& s,
               const std::vector<int>& fold, const CompareOptions& options, int k, SubFit* out) {
  const size_t n = problem.observed.size();
  std::vector<size_t> train;
  if (k < options.folds) {
    for (size_t i = 0; i < n; ++i) {
      if (fold[i] != k) train.push_back(i);
    }
  } else {
    const double tail = 0.5 * (1.0 - options.interior);
    const double lo = Quantile(problem.axis_value, tail);
    const double hi = Quantile(problem.axis_value, 1.0 - tail);
    for (size_t i = 0; i < n; ++i) {
      if (problem.axis_value[i] >= lo && problem.axis_value[i] <= hi) train.push_back(i);
    }
    if (train.size() == n) return;  // no ends to predict
  }
  out->done = true;
  const FitResult r = c.fit(train, &s.fit);
  // A fit stopped by the iteration limit still predicts (its cost had fallen); it is
  // counted and said, not taken as a failure.
  out->at_limit = AtIterationLimit(r);
  if (!out->at_limit && !Converged(r, &out->why)) return;
  out->prediction = c.predict(r);
  out->ok = true;
}

// K-fold cross-validation (every row predicted by the fit that did not see it) and the
// extrapolation score (fit on the interior of the axis range, predict the ends).
void Aggregate(const ComparisonProblem& problem, const std::vector<int>& fold,
               const CompareOptions& options, const std::vector<SubFit>& subs, CandidateScore* s) {
  const size_t n = problem.observed.size();
  std::vector<size_t> all(n);
  std::iota(all.begin(), all.end(), size_t{0});
  std::vector<double> held_out(n, kNaN);
  for (int k = 0; k < options.folds; ++k) {
    const SubFit& f = subs[static_cast<size_t>(k)];
    if (f.at_limit) ++s->cv_at_iteration_limit;
    if (!f.ok) {
      if (s->cv_failures++ == 0) s->cv_failure = fmt::format("fold {}: {}", k + 1, f.why);
      continue;
    }
    for (size_t i = 0; i < n; ++i) {
      if (fold[i] == k) held_out[i] = f.prediction[i];
    }
  }
  if (s->cv_failures == 0) s->cv_rmse = WeightedRmse(problem, all, held_out);
  const SubFit& e = subs[static_cast<size_t>(options.folds)];
  if (e.ok) {
    const double tail = 0.5 * (1.0 - options.interior);
    const double lo = Quantile(problem.axis_value, tail);
    const double hi = Quantile(problem.axis_value, 1.0 - tail);
    std::vector<size_t> ends;
    for (size_t i = 0; i < n; ++i) {
      if (problem.axis_value[i] < lo || problem.axis_value[i] > hi) ends.push_back(i);
    }
    s->extrapolation_rmse = WeightedRmse(problem, ends, e.prediction);
  }
}

}  // namespace

bool CompareOptions::IsValid(std::string* error) const {
  static const char* kColumns[] = {
      "cv_rmse",       "rmse",       "aicc",    "bic", "akaike_weight", "extrapolation_rmse",
      "max_abs_error", "rel_median", "rel_p95", "k"};
  if (folds < 2) {
    *error = fmt::format("--cv: need at least 2 folds, got {}", folds);
    return false;
  }
  if (!(interior > 0.0 && interior < 1.0)) {
    *error = "the interior fraction of the extrapolation score must be in (0, 1)";
    return false;
  }
  if (std::find(std::begin(kColumns), std::end(kColumns), rank_by) == std::end(kColumns)) {
    std::string list;
    for (const char* c : kColumns) list += std::string(list.empty() ? "" : ", ") + c;
    *error = fmt::format("--rank-by: unknown column '{}': expected one of {}", rank_by, list);
    return false;
  }
  return true;
}

double ScoreColumn(const CandidateScore& s, const std::string& column) {
  if (column == "cv_rmse") return s.cv_rmse;
  if (column == "rmse") return s.rmse;
  if (column == "aicc") return s.aicc;
  if (column == "bic") return s.bic;
  if (column == "akaike_weight") return s.akaike_weight;
  if (column == "extrapolation_rmse") return s.extrapolation_rmse;
  if (column == "max_abs_error") return s.max_abs_error;
  if (column == "rel_median") return s.rel_median;
  if (column == "rel_p95") return s.rel_p95;
  if (column == "k") return static_cast<double>(s.k);
  return kNaN;
}

namespace {

// Runs task(0) .. task(count - 1) on a small pool of threads (options.threads at most), each
// finished task said to the progress (of total_tasks, `done` counting over the pool's runs);
// the first exception out of a task stops the pool and is rethrown here.
void RunPool(const ComparisonProblem& problem, const CompareOptions& options, size_t total_tasks,
             std::atomic<size_t>* done, size_t count, const std::function<void(size_t)>& task) {
  std::mutex mutex;
  // A candidate's expected failure is its fit's status; an exception (the user's error, a
  // programming error) is carried out of the pool and rethrown here.
  std::exception_ptr internal;
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i = next++; i < count; i = next++) {
      try {
        task(i);
        const size_t finished = ++*done;
        std::lock_guard<std::mutex> lock(mutex);
        if (options.progress) {
          options.progress(static_cast<double>(finished) / static_cast<double>(total_tasks),
                           problem.candidates[i % problem.candidates.size()].id);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!internal) internal = std::current_exception();
        next = count;
        return;
      }
    }
  };
  const int threads = std::max(1, std::min<int>(options.threads, static_cast<int>(count)));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (internal) std::rethrow_exception(internal);
}

// The comparison's result before its ranking: the problem's description and data, the
// options', and the scores, the converged ones ranked, the others failed.
ComparisonResult ResultOf(const ComparisonProblem& problem, const CompareOptions& options,
                          std::vector<CandidateScore> scores) {
  ComparisonResult result;
  result.slot = problem.slot;
  result.response = problem.response;
  result.axis = problem.axis;
  result.metric = problem.metric;
  result.rank_by = options.rank_by;
  result.folds = options.folds;
  result.seed = options.seed;
  result.n = problem.observed.size();
  result.reference_curves = problem.reference_curves;
  result.notes = problem.notes;
  result.observed = problem.observed;
  result.axis_value = problem.axis_value;
  result.inputs = problem.inputs;
  for (CandidateScore& s : scores) (s.ok ? result.ranked : result.failed).push_back(std::move(s));
  return result;
}

// Akaike weights over the candidates with a finite AICc.
void AddAkaikeWeights(std::vector<CandidateScore>* ranked) {
  double best_aicc = std::numeric_limits<double>::infinity();
  for (const CandidateScore& s : *ranked) {
    if (std::isfinite(s.aicc)) best_aicc = std::min(best_aicc, s.aicc);
  }
  double total = 0.0;
  for (CandidateScore& s : *ranked) {
    if (!std::isfinite(s.aicc)) continue;
    s.delta_aicc = s.aicc - best_aicc;
    total += std::exp(-0.5 * s.delta_aicc);
  }
  for (CandidateScore& s : *ranked) {
    if (std::isfinite(s.delta_aicc)) s.akaike_weight = std::exp(-0.5 * s.delta_aicc) / total;
  }
}

// The candidates ranked by a score column (ascending; the Akaike weight descending), NaN last,
// ties in their order.
void RankBy(const std::string& column, std::vector<CandidateScore>* ranked) {
  const bool descending = column == "akaike_weight";
  std::stable_sort(ranked->begin(), ranked->end(),
                   [&](const CandidateScore& a, const CandidateScore& b) {
                     const double x = ScoreColumn(a, column);
                     const double y = ScoreColumn(b, column);
                     if (std::isnan(x) != std::isnan(y)) return std::isnan(y);  // NaN last
                     if (std::isnan(x)) return false;
                     return descending ? x > y : x < y;
                   });
}

}  // namespace

ComparisonResult Compare(const ComparisonProblem& problem, const CompareOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError(error);
  const size_t n = problem.observed.size();
  if (static_cast<size_t>(options.folds) > n) {
    throw InputError(fmt::format("--cv {}: more folds than the {} points of the {} comparison",
                                 options.folds, n, problem.slot));
  }
  const std::vector<int> fold = FoldAssignment(n, options.folds, options.seed);
  std::vector<CandidateScore> scores(problem.candidates.size());

  // Every fit is independent: a small pool of threads takes them in turn, first the fits on
  // all rows (the held-out fits need their iteration counts), then every fold and interior
  // fit of every candidate, so a slow candidate's folds spread over the threads.
  const size_t per = static_cast<size_t>(options.folds) + 1;
  const size_t total_tasks = scores.size() * (1 + per);
  std::atomic<size_t> done{0};
  std::vector<std::vector<SubFit>> subs(scores.size(), std::vector<SubFit>(per));
  RunPool(problem, options, total_tasks, &done, scores.size(),
          [&](size_t i) { Score(problem, problem.candidates[i], &scores[i]); });
  RunPool(problem, options, total_tasks, &done, scores.size() * per, [&](size_t t) {
    const size_t i = t % scores.size();
    if (!scores[i].ok) return;
    RunSubFit(problem, problem.candidates[i], scores[i], fold, options,
              static_cast<int>(t / scores.size()), &subs[i][t / scores.size()]);
  });
  for (size_t i = 0; i < scores.size(); ++i) {
    if (scores[i].ok) Aggregate(problem, fold, options, subs[i], &scores[i]);
  }

  ComparisonResult result = ResultOf(problem, options, std::move(scores));
  AddAkaikeWeights(&result.ranked);
  RankBy(options.rank_by, &result.ranked);
  return result;
}

}  // namespace mvemcal
