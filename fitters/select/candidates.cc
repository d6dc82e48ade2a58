#include "fitters/select/candidates.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "data/dynolog/log_uses.h"
#include "data/dynolog/slot_table.h"
#include "fitters/slots/map_spacing.h"
#include "fitters/slots/pressure_cut.h"
#include "model/common/error.h"
#include "model/expression/expression.h"
#include "model/expression/expression_form.h"
#include "model/forms/form_parts.h"
#include "model/forms/plausibility.h"
#include "model/forms/pressure_ratio.h"
#include "model/forms/registry.h"

namespace mvemcal {
namespace {

bool Selected(const CandidateSelection& s, const std::string& id) {
  if (s.forms.empty()) return true;
  for (const std::string& f : s.forms) {
    if (f == "all" || f == id) return true;
  }
  // Components of G*F or F+P.
  size_t begin = 0;
  while (begin <= id.size()) {
    const size_t end = id.find_first_of("*+-", begin);
    const std::string part = id.substr(begin, end == std::string::npos ? end : end - begin);
    if (std::find(s.forms.begin(), s.forms.end(), part) != s.forms.end()) return true;
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return false;
}

std::vector<double> Values(const FitResult& fit) {
  std::vector<double> v;
  for (const ParameterEstimate& p : fit.params) v.push_back(p.value);
  return v;
}

std::vector<std::string> Check(const FormInfo& form, const std::vector<double>& params,
                               const Constants& c, const InputEnvelope& envelope = {}) {
  std::vector<std::string> out;
  for (const Finding& f : CheckPlausibility(form, params, c, envelope).findings) {
    out.push_back(form.id + ": " + f.message);
  }
  return out;
}

// The data's own envelope: every quantity's [min, max] over the operating points; the
// throttle inlet and the exhaust at the ambient's where they are not logged (as the fits take
// them, InputsOf).
InputEnvelope DataEnvelope(const std::vector<OperatingPoint>& points) {
  InputEnvelope out;
  for (const OperatingPoint& p : points) {
    for (const auto& [name, value] : p.mean) {
      auto [it, fresh] = out.try_emplace(name, value, value);
      if (!fresh) {
        it->second.first = std::min(it->second.first, value);
        it->second.second = std::max(it->second.second, value);
      }
    }
  }
  for (const auto& [quantity, fallback] :
       {std::pair<const char*, const char*>{"throttle_inlet_pressure", "ambient_pressure"},
        {"throttle_inlet_temperature", "ambient_temperature"},
        {"exhaust_pressure", "ambient_pressure"}}) {
    if (out.count(quantity) == 0 && out.count(fallback) != 0) out[quantity] = out[fallback];
  }
  return out;
}

Curve CurveOf(const FormInfo& form, const std::vector<double>& params, const Constants& c,
              const std::string& figure, const std::string& label, double x0, double x1,
              double display_scale) {
  Curve curve{figure, label, {}, {}};
  constexpr int kSamples = 91;
  for (int i = 0; i < kSamples; ++i) {
    const double x = x0 + (x1 - x0) * i / (kSamples - 1);
    double y = 0.0;
    form.evaluate(c, params.data(), &x, &y);
    curve.x.push_back(x * display_scale);
    curve.y.push_back(y);
  }
  return curve;
}

struct ThrottleData {
  ThrottlePoints points;
  Constants constants;
};

// One throttle candidate: options say which forms (or expressions) and how.
Candidate ThrottleCandidate(const std::shared_ptr<const ThrottleData>& data,
                            const ThrottleFitOptions& options, const std::string& id) {
  Candidate c;
  c.id = id;
  // Every fold runs the fit `mvemcal fit throttle` runs, with the same limits, so the CV is
  // the CV of that fit.
  c.fit = [data, options](const std::vector<size_t>& rows, const FitResult*) {
    return FitThrottle(SubsetOf(data->points, rows), data->constants, options);
  };
  c.predict = [data, options](const FitResult& fit) {
    return PredictThrottle(data->points, data->constants, options, Values(fit));
  };
  c.check = [data, options](const FitResult& fit) {
    const std::vector<double> v = Values(fit);
    const Constants& k = data->constants;
    if (options.physical) return Check(RequireForm(options.cd_form, Slot::kDischarge), v, k);
    const FormInfo& g =
        options.g_custom ? *options.g_custom : RequireForm(options.g_form, Slot::kThrottleAngle);
    const FormInfo& f =
        options.f_custom ? *options.f_custom : RequireForm(options.f_form, Slot::kPressure);
    std::vector<std::string> out =
        Check(g, std::vector<double>(v.begin() + 1, v.begin() + 1 + g.params.size()), k);
    const std::vector<std::string> fo =
        Check(f, std::vector<double>(v.begin() + 1 + g.params.size(), v.end()), k);
    out.insert(out.end(), fo.begin(), fo.end());
    return out;
  };
  c.curves = [data, options, id](const FitResult& fit) {
    std::vector<Curve> out;
    if (options.physical) return out;
    const std::vector<double> v = Values(fit);
    const Constants& k = data->constants;
    const FormInfo& g =
        options.g_custom ? *options.g_custom : RequireForm(options.g_form, Slot::kThrottleAngle);
    const FormInfo& f =
        options.f_custom ? *options.f_custom : RequireForm(options.f_form, Slot::kPressure);
    out.push_back(CurveOf(g, std::vector<double>(v.begin() + 1, v.begin() + 1 + g.params.size()), k,
                          "g", id, k.closed_angle, k.open_angle, 180.0 / kPi));
    out.push_back(CurveOf(f, std::vector<double>(v.begin() + 1 + g.params.size(), v.end()), k, "f",
                          id, 0.0, 1.0, 1.0));
    return out;
  };
  return c;
}

std::shared_ptr<const ThrottleData> UsablePoints(const ThrottlePoints& points, const Constants& c,
                                                 const ThrottleFitOptions& base,
                                                 ComparisonProblem* problem) {
  // One cut for every candidate (the same points); `mvemcal fit` chooses each form's own.
  const double cut = base.max_pressure_ratio.value_or(CutChoiceOptions{}.fallback);
  std::vector<size_t> rows;
  for (size_t i = 0; i < points.size(); ++i) {
    if (points.pressure_ratio[i] <= cut) rows.push_back(i);
  }
  auto data = std::make_shared<ThrottleData>(ThrottleData{SubsetOf(points, rows), c});
  if (rows.size() < points.size()) {
    problem->notes.push_back(fmt::format(
        "{} of {} points with Pm/P0 > {:g} left out of every candidate: there the flow is set "
        "by the engine, not the throttle",
        points.size() - rows.size(), points.size(), cut));
  }
  problem->response = "air mass flow [kg/s]";
  problem->axis = "throttle angle [deg]";
  problem->inputs = ThrottleInputs(data->points);
  for (size_t i = 0; i < data->points.size(); ++i) {
    problem->observed.push_back(data->points.flow[i]);
    problem->axis_value.push_back(data->points.angle[i] * 180.0 / kPi);
    if (base.relative_errors) {
      const double m = std::max(std::abs(data->points.flow[i]), 1e-6);
      problem->weight.push_back(1.0 / (m * m));
    }
  }
  problem->metric = base.relative_errors ? "relative flow residual [-]" : "flow residual [kg/s]";
  return data;
}

std::shared_ptr<FormInfo> ExpressionFor(const std::string& text, char target,
                                        const CandidateSelection& selection) {
  const Expression parsed = Expression::Parse(text, "--expr");
  if (parsed.target() != std::string(1, target)) return nullptr;
  return MakeExpressionForm(text, target == 'g' ? Slot::kThrottleAngle : Slot::kPressure,
                            StartValuesFor(text, selection.start));
}

// The reference of the pressure functions' figure (the seed's 4.5).
Curve IsentropicStandard(const Constants& c) {
  return CurveOf(RequireForm("f.isentropic", Slot::kPressure), {}, c, "f",
                 "isentropic standard (4.7)", 0.0, 1.0, 1.0);
}

}  // namespace

ComparisonProblem ThrottleComparison(const ThrottlePoints& points, const Constants& c,
                                     const CandidateSelection& selection,
                                     const ThrottleFitOptions& base) {
  ComparisonProblem problem;
  problem.slot = "throttle";
  const auto data = UsablePoints(points, c, base, &problem);
  ThrottleFitOptions o = base;
  o.max_pressure_ratio = 1.0;  // already applied
  o.physical = false;
  problem.reference_curves.push_back(IsentropicStandard(c));
  const std::vector<const FormInfo*> gs = FormsOf(Slot::kThrottleAngle);
  const std::vector<const FormInfo*> fs = FormsOf(Slot::kPressure);
  for (const FormInfo* g : gs) {
    for (const FormInfo* f : fs) {
      const std::string id = FormParts::Throttle(g->id, f->id).id();
      if (!Selected(selection, id)) continue;
      o.g_form = g->id;
      o.f_form = f->id;
      problem.candidates.push_back(ThrottleCandidate(data, o, id));
    }
  }
  const bool geometry = c.throttle_bore > 0.0;
  if (!geometry) {
    problem.notes.push_back(
        "the physical C_d x area candidates are left out: engine.json gives no throttle "
        "geometry (bore, pin diameter)");
  }
  for (const FormInfo* cd : geometry ? FormsOf(Slot::kDischarge) : std::vector<const FormInfo*>{}) {
    for (const FormInfo* area : FormsOf(Slot::kThrottleArea)) {
      const std::string id = FormParts::Throttle(cd->id, area->id).id();
      if (!Selected(selection, id)) continue;
      ThrottleFitOptions p = o;
      p.physical = true;
      p.cd_form = cd->id;
      p.area_form = area->id;
      problem.candidates.push_back(ThrottleCandidate(data, p, id));
    }
  }
  for (const std::string& text : selection.expressions) {
    if (auto user_g = ExpressionFor(text, 'g', selection)) {
      for (const FormInfo* f : fs) {
        ThrottleFitOptions e = o;
        e.g_custom = user_g;
        e.f_form = f->id;
        problem.candidates.push_back(
            ThrottleCandidate(data, e, FormParts::Throttle(user_g->id, f->id).id()));
      }
    } else if (auto user_f = ExpressionFor(text, 'f', selection)) {
      for (const FormInfo* g : gs) {
        ThrottleFitOptions e = o;
        e.f_custom = user_f;
        e.g_form = g->id;
        problem.candidates.push_back(
            ThrottleCandidate(data, e, FormParts::Throttle(g->id, user_f->id).id()));
      }
    } else {
      throw InputError(fmt::format("--expr: write \"g = ...\" or \"f = ...\", got '{}'", text));
    }
  }
  if (problem.candidates.empty()) {
    throw InputError("--forms: no throttle candidate matches (ids as `mvemcal forms` prints them)");
  }
  return problem;
}

ComparisonProblem PressureComparison(const ThrottlePoints& points, const Constants& c,
                                     const CandidateSelection& selection,
                                     const ThrottleFitOptions& base) {
  ComparisonProblem problem;
  problem.slot = "pressure";
  const auto data = UsablePoints(points, c, base, &problem);
  const FormInfo& g = RequireForm(selection.pressure_g_form, Slot::kThrottleAngle);
  problem.notes.push_back(
      fmt::format("every f is fitted with M_thr and the throttle angle form {} (--g)", g.id));
  ThrottleFitOptions o = base;
  o.max_pressure_ratio = 1.0;
  o.physical = false;
  o.g_form = g.id;
  const Curve standard = IsentropicStandard(c);
  problem.reference_curves.push_back(standard);
  auto add = [&](ThrottleFitOptions e, const FormInfo& f) {
    Candidate cand = ThrottleCandidate(data, e, f.id);
    const size_t kg = g.params.size();
    cand.extras = [data, standard, e, kg](const FitResult& fit) {
      const FormInfo& ff = e.f_custom ? *e.f_custom : RequireForm(e.f_form, Slot::kPressure);
      const std::vector<double> v = Values(fit);
      const std::vector<double> pf(v.begin() + 1 + static_cast<std::ptrdiff_t>(kg), v.end());
      const Curve mine = CurveOf(ff, pf, data->constants, "f", "", 0.0, 1.0, 1.0);
      double sum = 0.0, worst = 0.0;
      for (size_t i = 0; i < mine.y.size(); ++i) {
        const double d = mine.y[i] - standard.y[i];
        sum += d * d;
        worst = std::max(worst, std::abs(d));
      }
      return std::map<std::string, double>{
          {"isentropic_rms", std::sqrt(sum / static_cast<double>(mine.y.size()))},
          {"isentropic_max", worst}};
    };
    problem.candidates.push_back(std::move(cand));
  };
  for (const FormInfo* f : FormsOf(Slot::kPressure)) {
    if (!Selected(selection, f->id)) continue;
    o.f_form = f->id;
    add(o, *f);
  }
  for (const std::string& text : selection.expressions) {
    auto f = ExpressionFor(text, 'f', selection);
    if (!f)
      throw InputError(fmt::format("--expr: the pressure slot takes \"f = ...\": '{}'", text));
    ThrottleFitOptions e = o;
    e.f_custom = f;
    add(e, *f);
  }
  if (problem.candidates.empty()) throw InputError("--forms: no pressure form matches");
  return problem;
}

ComparisonProblem SlotComparison(const std::string& slot, const std::vector<OperatingPoint>& points,
                                 const EngineSpec& engine, const CandidateSelection& selection) {
  return TrySlotComparison(slot, points, engine, selection).OrThrow();
}

namespace {

// The companions of each candidate, noted: eta_i with the loss forms (or the losses held), a
// loss form with the other one.
void AddCompanionsNote(const SlotDescriptor& d, const CandidateSelection& selection,
                       ComparisonProblem* problem) {
  const bool with_losses = d.TakesCompanion(Slot::kFriction) && d.TakesCompanion(Slot::kPumping);
  if (with_losses) {
    problem->notes.push_back(
        selection.fixed_losses.empty()
            ? fmt::format("eta_i fitted jointly with {} and {} on the fired and the motoring "
                          "points in one problem (motoring: brake = -(friction + pumping))",
                          selection.friction_form, selection.pumping_form)
            : "eta_i fitted with the losses held at the given values");
  } else if (d.TakesCompanion(Slot::kPumping)) {
    problem->notes.push_back("each friction form fitted with " + selection.pumping_form);
  } else if (d.TakesCompanion(Slot::kFriction)) {
    problem->notes.push_back("each pumping form fitted with " + selection.friction_form);
  }
}

// A candidate's request: its form (a registered id or a user form) in the slot's own place.
SlotFitRequest RequestOf(const SlotDescriptor& d, const CandidateSelection& selection,
                         const std::string& id, std::shared_ptr<const FormInfo> custom) {
  const bool with_losses = d.TakesCompanion(Slot::kFriction) && d.TakesCompanion(Slot::kPumping);
  SlotFitRequest r;
  r.slot = d.fitted_as;
  r.friction_form = selection.friction_form;
  r.pumping_form = selection.pumping_form;
  if (custom) {
    r.CustomOf(d.family) = std::move(custom);
  } else {
    r.FormOf(d.family) = id;
  }
  if (with_losses) r.fixed = selection.fixed_losses;
  return r;
}

// Every candidate's request: the selected registered forms, then the user's expressions.
std::vector<SlotFitRequest> RequestsOf(const std::string& slot, const SlotDescriptor& d,
                                       const CandidateSelection& selection) {
  std::vector<SlotFitRequest> requests;
  for (const FormInfo* f : FormsOf(d.family)) {
    if (Selected(selection, f->id)) requests.push_back(RequestOf(d, selection, f->id, nullptr));
  }
  // User candidates: "eta_v = ...", "eta_i = ...", "friction_power = ..." (kW) ...
  for (const std::string& text : selection.expressions) {
    requests.push_back(
        RequestOf(d, selection, "",
                  MakeExpressionForm(text, d.family, StartValuesFor(text, selection.start))));
  }
  if (requests.empty()) throw InputError(fmt::format("--forms: no {} form matches", slot));
  return requests;
}

// The response and its weights are the slot's, whichever candidate: the first whose inputs
// the logs have (or why none has); with the axes (engine speed, manifold pressure).
std::optional<InputError> AddObservedAndAxes(const std::vector<OperatingPoint>& points,
                                             const EngineSpec& engine,
                                             const std::vector<SlotFitRequest>& requests,
                                             ComparisonProblem* problem) {
  std::optional<Expected<SlotProblem>> built;
  for (const SlotFitRequest& r : requests) {
    built.emplace(TryBuildSlotProblem(points, engine, r));
    if (built->ok()) break;
  }
  if (!built->ok()) return built->why();
  const SlotProblem& base = built->value();
  for (size_t i = 0; i < points.size(); ++i) {
    problem->observed.push_back(base.model->observed(i));
    problem->weight.push_back(base.model->weight(i));
    problem->axis_value.push_back(points[i].mean.at("engine_speed") * 30.0 / kPi);
  }
  problem->inputs = {{"engine speed [rpm]", problem->axis_value}, {"manifold pressure [kPa]", {}}};
  for (const OperatingPoint& p : points) {
    problem->inputs[1].second.push_back(MeanOr(p, "manifold_pressure", NAN) * 1e-3);
  }
  problem->axis = "engine speed [rpm]";
  return std::nullopt;
}

// The candidate of a request: its fit on any rows, its predictions and its physics checks
// (over `envelope`).
Candidate CandidateOf(SlotFitRequest r,
                      const std::shared_ptr<const std::vector<OperatingPoint>>& shared_points,
                      const std::shared_ptr<const EngineSpec>& engine_copy, const Constants& c,
                      const InputEnvelope& envelope) {
  const std::vector<OperatingPoint>& points = *shared_points;
  const EngineSpec& engine = *engine_copy;
  Candidate cand;
  const SlotProblem shape = BuildSlotProblem({}, engine, r);
  cand.id = shape.form_id;
  // A map's folds and the fit on all rows share one grid: the envelope of all the points.
  if (std::any_of(shape.parts.begin(), shape.parts.end(),
                  [](const SlotProblem::Part& p) { return p.form->is_map(); })) {
    r.map_grid = ChooseMapGrid(points, engine, r).grid;
  }
  // Fold and interior fits are the fit on all rows, on their rows: the same start (one at
  // the full fit's optimum would leak the held-out rows into the fit through the flat
  // directions of an over-parameterised form) and the same limits as `mvemcal fit`.
  cand.fit = [shared_points, engine_copy, r](const std::vector<size_t>& rows, const FitResult*) {
    std::vector<OperatingPoint> subset;
    subset.reserve(rows.size());
    for (size_t i : rows) subset.push_back((*shared_points)[i]);
    return FitSlot(subset, *engine_copy, r);
  };
  cand.predict = [shared_points, engine_copy, r](const FitResult& fit) {
    return PredictSlot(*shared_points, *engine_copy, r, Values(fit));
  };
  cand.check = [engine_copy, r, c, envelope](const FitResult& fit) {
    const SlotProblem p = BuildSlotProblem({}, *engine_copy, r);
    const std::vector<double> v = Values(fit);
    std::vector<std::string> out;
    for (const SlotProblem::Part& part : p.parts) {
      const auto first = v.begin() + static_cast<std::ptrdiff_t>(part.offset);
      const std::vector<std::string> f = Check(
          *part.form,
          std::vector<double>(first, first + static_cast<std::ptrdiff_t>(part.form->params.size())),
          c, envelope);
      out.insert(out.end(), f.begin(), f.end());
    }
    return out;
  };
  return cand;
}

}  // namespace

Expected<ComparisonProblem> TrySlotComparison(const std::string& slot,
                                              const std::vector<OperatingPoint>& points,
                                              const EngineSpec& engine,
                                              const CandidateSelection& selection) {
  ComparisonProblem problem;
  problem.slot = slot;
  auto shared_points = std::make_shared<const std::vector<OperatingPoint>>(points);
  const Constants c = engine.FormConstants();
  // Physics checks over the data's own envelope (a form need not hold where nothing was
  // measured: the gas-exchange pumping is rightly negative above ambient pressure).
  const InputEnvelope envelope = DataEnvelope(points);
  const SlotDescriptor* d = FindSlotDescriptor(slot);
  if (d == nullptr || !d->compared || d->fitter != SlotFitter::kForms) {
    throw InputError(
        fmt::format("compare: unknown slot '{}': expected {}", slot, ComparedSlotNames()));
  }
  problem.response = d->response;
  problem.metric = d->metric;
  AddCompanionsNote(*d, selection, &problem);
  const std::vector<SlotFitRequest> requests = RequestsOf(slot, *d, selection);
  if (std::optional<InputError> why = AddObservedAndAxes(points, engine, requests, &problem)) {
    return *why;
  }
  auto engine_copy = std::make_shared<const EngineSpec>(engine);
  for (const SlotFitRequest& r : requests) {
    problem.candidates.push_back(CandidateOf(r, shared_points, engine_copy, c, envelope));
  }
  return problem;
}

std::vector<OperatingPoint> SlotPointsFromLogs(const std::string& slot,
                                               const std::vector<DynoLog>& logs) {
  return SlotPointsFromLogs(slot, logs, CampaignOfLogs(logs));
}

std::vector<OperatingPoint> SlotPointsFromLogs(const std::string& slot,
                                               const std::vector<DynoLog>& logs,
                                               const Campaign& campaign) {
  const SlotFeed kind = SlotDescriptorOf(slot, "slot points").feed;
  std::vector<OperatingPoint> points;
  for (const DynoLog& log : logs) {
    const bool motoring = IsMotoring(log);
    if (kind == SlotFeed::kMotoring && !motoring) continue;
    for (OperatingPoint p : campaign.PointsOf(log)) {
      if (kind == SlotFeed::kFiredAndMotoring && motoring) {
        // A fuel cut, also where only the metadata says so.
        p.mean["fuel_mass_flow"] = 0.0;
        p.mean.try_emplace("spark_advance", 0.0);
        p.mean.try_emplace("lambda", 1.0);
      }
      points.push_back(std::move(p));
    }
  }
  return points;
}

namespace {

Expected<ComparisonProblem> ProblemOfSlot(const std::string& slot,
                                          const std::vector<DynoLog>& logs,
                                          const Campaign& campaign, const EngineSpec& engine,
                                          CandidateSelection selection,
                                          const ThrottleFitOptions& throttle_base) {
  const Constants c = engine.FormConstants();
  const SlotDescriptor* d = FindSlotDescriptor(slot);
  if (d == nullptr || !d->compared) {
    throw InputError(
        fmt::format("compare: unknown slot '{}': expected {}", slot, ComparedSlotNames()));
  }
  if (d->fitter == SlotFitter::kThrottle) {
    Expected<ThrottlePoints> read = TryThrottlePointsFromLogs(
        logs, campaign, engine.ambient_pressure, engine.ambient_temperature);
    if (!read.ok()) return read.why();
    const ThrottlePoints& points = read.value();
    return d->family == Slot::kPressure ? PressureComparison(points, c, selection, throttle_base)
                                        : ThrottleComparison(points, c, selection, throttle_base);
  }
  const std::vector<OperatingPoint> points = SlotPointsFromLogs(slot, logs, campaign);
  if (d->feed == SlotFeed::kMotoring && points.empty()) {
    return InputError(fmt::format(
        "compare {}: no motoring (fuel cut) log among the data: the losses are compared on "
        "motoring brake torque",
        slot));
  }
  std::string note;
  if (d->feed == SlotFeed::kFiredAndMotoring) {
    const auto motoring = std::count_if(points.begin(), points.end(), [](const OperatingPoint& p) {
      return p.mean.count("fuel_mass_flow") != 0 && p.mean.at("fuel_mass_flow") == 0.0;
    });
    note = fmt::format("{} fired and {} motoring points",
                       points.size() - static_cast<size_t>(motoring), motoring);
  }
  if (points.empty()) {
    return InputError(fmt::format("compare {}: no operating points in the data", slot));
  }
  Expected<ComparisonProblem> problem = TrySlotComparison(slot, points, engine, selection);
  if (problem.ok() && !note.empty()) problem.value().notes.push_back(note);
  return problem;
}

}  // namespace

ComparisonProblem ProblemFromLogs(const std::string& slot, const std::vector<DynoLog>& logs,
                                  const EngineSpec& engine, CandidateSelection selection,
                                  const ThrottleFitOptions& throttle_base) {
  return ProblemFromLogs(slot, logs, CampaignOfLogs(logs, engine), engine, std::move(selection),
                         throttle_base);
}

ComparisonProblem ProblemFromLogs(const std::string& slot, const std::vector<DynoLog>& logs,
                                  const Campaign& campaign, const EngineSpec& engine,
                                  CandidateSelection selection,
                                  const ThrottleFitOptions& throttle_base) {
  return TryProblemFromLogs(slot, logs, campaign, engine, std::move(selection), throttle_base)
      .OrThrow();
}

Expected<ComparisonProblem> TryProblemFromLogs(const std::string& slot,
                                               const std::vector<DynoLog>& logs,
                                               const Campaign& campaign, const EngineSpec& engine,
                                               CandidateSelection selection,
                                               const ThrottleFitOptions& throttle_base) {
  Expected<ComparisonProblem> built =
      ProblemOfSlot(slot, logs, campaign, engine, selection, throttle_base);
  if (!built.ok()) return built;
  const ComparisonProblem& problem = built.value();
  // Every form asked for names a candidate (or a part of one: G or F of G*F), never dropped.
  std::vector<std::string> unknown;
  for (const std::string& f : selection.forms) {
    if (f == "all") continue;
    CandidateSelection one;
    one.forms = {f};
    if (std::none_of(problem.candidates.begin(), problem.candidates.end(),
                     [&](const Candidate& c) { return Selected(one, c.id); })) {
      unknown.push_back(f);
    }
  }
  if (!unknown.empty()) {
    throw InputError(fmt::format("--forms: {} {} no {} candidate (see `mvemcal forms`)",
                                 fmt::join(unknown, ", "), unknown.size() == 1 ? "names" : "name",
                                 slot));
  }
  return built;
}

}  // namespace mvemcal
