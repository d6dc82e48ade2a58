// `mvemcal fit custom --data CSV --expr "y = ..." --start b1=..,b2=.. --out FIT.json`.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli/commands.h"
#include "common/error.h"
#include "fitters/custom/custom_fit.h"
#include "mvemcal/version.h"

namespace mvemcal {
namespace {

struct FitCustomOptions {
  std::string data;
  std::string expr;
  std::string start;
  std::string fix;
  std::string bounds;
  std::string weights;
  std::string loss = "none";
  double loss_scale = 1.0;
  std::string method = "lm";
  int max_iterations = 1000;
  bool nonmonotonic = false;
  double initial_radius = 1e4;
  double tolerance = 1e-15;
  std::string out;
};

// Writes text to path through a temporary file and a rename: never half a file.
void WriteAtomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path, 0, 0, "cannot write the output file");
    out << text;
    if (!out) {
      std::remove(temporary.c_str());
      throw InputError(path, 0, 0, "failed while writing the output file");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    throw InputError(path, 0, 0, "cannot move the output file into place");
  }
}

}  // namespace

void RegisterFitCommand(CLI::App& app, const std::string& command_line) {
  CLI::App* fit = app.add_subcommand("fit", "Fit a slot's form (or any expression) to data");
  fit->require_subcommand(1);
  auto o = std::make_shared<FitCustomOptions>();
  CLI::App* custom = fit->add_subcommand(
      "custom", "Fit any expression over named CSV columns, with exact derivatives");
  custom->add_option("--data", o->data, "CSV with a header of column names")->required();
  custom->add_option("--expr", o->expr, "Model, e.g. \"y = b1*(1-exp(-b2*x))\"")->required();
  custom->add_option("--start", o->start, "Starting values, e.g. b1=500,b2=1e-4")->required();
  custom->add_option("--fix", o->fix, "Hold parameters at a value, e.g. b2=1e-4");
  custom->add_option("--bound", o->bounds, "Bounds, e.g. b1=0:1000,b2=:1 (empty side: none)");
  custom->add_option("--weights", o->weights, "Column of observation weights");
  custom->add_option("--loss", o->loss, "Robust loss: none, huber, soft_l1, cauchy")
      ->capture_default_str();
  custom->add_option("--loss-scale", o->loss_scale, "Scale of the robust loss (residual units)")
      ->capture_default_str();
  custom->add_option("--method", o->method, "Trust region: lm (Levenberg-Marquardt) or dogleg")
      ->capture_default_str();
  custom->add_option("--max-iterations", o->max_iterations, "Solver iteration limit")
      ->capture_default_str();
  custom->add_flag("--nonmonotonic", o->nonmonotonic,
                   "Allow non-monotonic trust-region steps (can escape shallow valleys)");
  custom->add_option("--initial-radius", o->initial_radius, "Initial trust-region radius")
      ->capture_default_str();
  custom->add_option("--tolerance", o->tolerance,
                     "Relative function, gradient and parameter tolerance of the solver")
      ->capture_default_str();
  custom->add_option("--out", o->out, "Fit result JSON")->required();
  custom->callback([o, command_line]() {
    CustomFitRequest request;
    request.data = o->data;
    request.expression = o->expr;
    request.start = ParseAssignments(o->start, "--start");
    for (const auto& [name, value] : ParseAssignments(o->fix, "--fix")) request.fixed[name] = value;
    request.bounds = ParseBounds(o->bounds);
    request.weights = o->weights;
    request.options.loss = o->loss;
    request.options.loss_scale = o->loss_scale;
    request.options.max_iterations = o->max_iterations;
    request.options.nonmonotonic_steps = o->nonmonotonic;
    request.options.initial_trust_region_radius = o->initial_radius;
    request.options.function_tolerance = o->tolerance;
    request.options.gradient_tolerance = o->tolerance;
    request.options.parameter_tolerance = o->tolerance;
    if (o->method == "lm") {
      request.options.method = LeastSquaresOptions::Method::kLevenbergMarquardt;
    } else if (o->method == "dogleg") {
      request.options.method = LeastSquaresOptions::Method::kDogleg;
    } else {
      throw InputError(fmt::format("--method: unknown '{}': expected lm or dogleg", o->method));
    }
    FitResult result = FitCustom(request);
    result.version = kVersion;
    result.command_line = command_line;
    WriteAtomically(o->out, ToJson(result).dump(2) + "\n");
    std::cout << Report(result);
  });
}

}  // namespace mvemcal
