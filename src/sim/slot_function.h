#pragma once
// One calibrated scalar function of the simulator: a registered form with parameter values
// (a built-in form, a map form, or a user expression) or a lookup table over one or two of
// the simulator's signals. Forms and tables are interchangeable in every slot (DESIGN.md
// section 5): the simulator only asks for the value at its signals, in double or under the
// fitters' Jet (the steady-state solver's derivatives). Inputs are bound by name once.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "model/forms/registry.h"

namespace mvemcal {

// The signals a slot function may read (SI).
enum class SimSignal {
  kEngineSpeed,
  kManifoldPressure,
  kManifoldTemperature,
  kLambda,
  kSparkAdvance,
  kAmbientPressure,
  kAmbientTemperature,
  kThrottleAngle,
  kPressureRatio,
  kEngineFlow,             // the engine's air mass flow (a log's air_mass_flow at a steady point)
  kThrottleInletPressure,  // the ambient's where none is given
  kThrottleInletTemperature,  // ditto
  kExhaustPressure,           // ditto
  kCount
};
inline constexpr int kSimSignals = static_cast<int>(SimSignal::kCount);

// "engine_speed" -> kEngineSpeed ...; throws InputError for a name the simulator lacks.
SimSignal SimSignalFromName(const std::string& name, const std::string& form_id);

class SlotFunction {
 public:
  SlotFunction() = default;
  // A form (kept alive by `owner` for user expressions) with its parameter values.
  static SlotFunction FromForm(const FormInfo& form, std::vector<double> params,
                               std::shared_ptr<const FormInfo> owner = nullptr);
  // Bilinear over (x, y) nodes, cells row-major (x outer), clamped at the edges.
  static SlotFunction Table2D(std::string id, SimSignal x, SimSignal y, std::vector<double> xs,
                              std::vector<double> ys, std::vector<double> cells);
  static SlotFunction Table1D(std::string id, SimSignal x, std::vector<double> xs,
                              std::vector<double> values);

  double operator()(const Constants& c, const double* signals) const;
  FitJet operator()(const Constants& c, const FitJet* signals) const;

  bool empty() const { return kind_ == Kind::kNone; }
  const std::string& id() const { return id_; }
  const FormInfo* form() const { return form_; }
  const std::vector<double>& params() const { return params_; }
  const std::vector<FitJet>& params_jet() const { return params_jet_; }
  void set_params(std::vector<double> params);

  // Where the parameters come from in the parameter set: slot and the first one's position in
  // its values (empty slot: not from a parameter set).
  void set_source(std::string slot, size_t offset) {
    source_slot_ = std::move(slot);
    source_offset_ = offset;
  }
  // Exact derivatives (the delta method): parameter i carries the Jet direction
  // direction(slot, offset + i) when that is >= 0, else none.
  void SeedJet(const std::function<int(const std::string&, size_t)>& direction);

 private:
  enum class Kind { kNone, kForm, kTable1D, kTable2D };
  template <typename T>
  T Eval(const Constants& c, const T* signals) const;
  Kind kind_ = Kind::kNone;
  std::string id_;
  const FormInfo* form_ = nullptr;
  std::shared_ptr<const FormInfo> owner_;
  std::vector<double> params_;
  std::vector<FitJet> params_jet_;
  std::vector<int> inputs_;
  std::vector<double> xs_, ys_, cells_;
  size_t outputs_ = 1;
  std::string source_slot_;
  size_t source_offset_ = 0;
};

}  // namespace mvemcal
