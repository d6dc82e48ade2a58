#include "fitters/slots/throttle_internal.h"
#include "model/forms/form_parts.h"
#include "model/forms/registry.h"

namespace mvemcal {

using throttle_internal::AccumulateNormalSums;
using throttle_internal::BuildStreamedRows;
using throttle_internal::NormalSums;
using throttle_internal::ScaleInG;
using throttle_internal::SolveNormalSums;
using throttle_internal::Streamed;
using throttle_internal::StreamedRows;
using throttle_internal::ThrottleFlowProblem;
using throttle_internal::UsedPoints;

struct ThrottleSubsetFits::Rows {
  UsedPoints used;  // every point (the subsets are cut already), its weights
  StreamedRows rows;
  std::vector<double> basis_open;
  size_t k = 0;  // the parameters of a fit
  std::string form;
};

ThrottleSubsetFits::ThrottleSubsetFits(const ThrottlePoints& points, const Constants& c,
                                       const ThrottleFitOptions& options)
    : points_(points), constants_(c), options_(options) {
  if (options_.physical || (options_.relative_errors && options_.model_weights) ||
      options_.max_pressure_ratio != std::optional<double>(1.0) || !options_.normalise) {
    return;
  }
  const FormInfo& g =
      options_.g_custom ? *options_.g_custom : RequireForm(options_.g_form, Slot::kThrottleAngle);
  const FormInfo& f =
      options_.f_custom ? *options_.f_custom : RequireForm(options_.f_form, Slot::kPressure);
  if (!Streamed(g, f, options_) || !g.linear_basis || !f.evaluate_many) return;
  std::vector<double> basis_open;
  if (!ScaleInG(g, c, &basis_open)) return;
  streamed_ = std::unique_ptr<Rows>(new Rows{UsedPoints(points_, options_),
                                             {},
                                             basis_open,
                                             1 + g.params.size(),
                                             FormParts::Throttle(g.id, f.id).id()});
  streamed_->rows = BuildStreamedRows(streamed_->used, c, g, f);
  if (streamed_->rows.index.size() != points_.size()) streamed_.reset();  // a point above 1
}

ThrottleSubsetFits::~ThrottleSubsetFits() = default;

std::optional<std::vector<double>> ThrottleSubsetFits::Fit(const std::vector<size_t>& rows) const {
  if (!streamed_) {
    const FitResult fit = FitThrottle(SubsetOf(points_, rows), constants_, options_);
    if (!fit.converged()) return std::nullopt;
    std::vector<double> values;
    for (const ParameterEstimate& p : fit.params) values.push_back(p.value);
    return values;
  }
  const Rows& s = *streamed_;
  // Too few points, or one FitThrottle refuses: no fit, as FitThrottle's.
  if (rows.size() < s.k + 1 || !ThrottleFlowProblem(points_, &rows).empty()) return std::nullopt;
  // Every point is a row (the cut is 1): a point's row is its index.
  NormalSums sums;
  AccumulateNormalSums(s.used, s.rows, &rows, 0, rows.size(), &sums);
  const Eigen::VectorXd a = SolveNormalSums(sums, s.rows.kg).sol;
  // As ReportNormalised reports them: M_thr = g's sum at the open angle, then a / M_thr.
  double m = 0.0;
  for (size_t j = 0; j < s.rows.kg; ++j) m += s.basis_open[j] * a(static_cast<Eigen::Index>(j));
  std::vector<double> values = {m};
  for (size_t j = 0; j < s.rows.kg; ++j) values.push_back(a(static_cast<Eigen::Index>(j)) / m);
  return values;
}

}  // namespace mvemcal
