// `mvemcal forms [--slot S] [--json] [--check]` and `mvemcal engine ENGINE.json [--save OUT]`.

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "app/cli/commands.h"
#include "model/common/error.h"
#include "model/engine/engine_spec.h"
#include "model/forms/plausibility.h"
#include "model/forms/registry.h"
#include "mvemcal/version.h"

namespace mvemcal {
namespace {

struct FormsOptions {
  std::string slot;
  bool json = false;
  bool check = false;
  std::string engine;
};

std::vector<const FormInfo*> Selected(const std::string& slot_or_group) {
  std::vector<const FormInfo*> out;
  if (slot_or_group.empty()) {
    for (const FormInfo& f : FormRegistry()) out.push_back(&f);
    return out;
  }
  std::vector<Slot> slots;
  if (auto slot = SlotFromName(slot_or_group)) {
    slots.push_back(*slot);
  } else {
    slots = SlotsOfGroup(slot_or_group);
  }
  if (slots.empty()) {
    std::string names;
    for (Slot s : kAllSlots) names += std::string(names.empty() ? "" : ", ") + SlotName(s);
    throw InputError(
        fmt::format("--slot: unknown slot '{}': expected one of {} (or a group: "
                    "throttle, manifold, engine)",
                    slot_or_group, names));
  }
  for (Slot s : slots) {
    for (const FormInfo* f : FormsOf(s)) out.push_back(f);
  }
  return out;
}

nlohmann::json SignalsJson(const std::vector<Signal>& signals) {
  nlohmann::json out = nlohmann::json::array();
  for (const Signal& s : signals) {
    out.push_back({{"name", s.name},
                   {"unit", s.si_unit},
                   {"form_unit", s.form_unit},
                   {"envelope", {s.lower, s.upper}}});
  }
  return out;
}

// JSON has no infinity: open ends of ranges are written as null.
nlohmann::json Bound(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

void RunForms(const FormsOptions& options) {
  const std::vector<const FormInfo*> forms = Selected(options.slot);
  Constants constants;
  if (!options.engine.empty()) constants = LoadEngineSpec(options.engine).FormConstants();

  if (options.json) {
    nlohmann::json out;
    out["mvemcal_version"] = kVersion;
    out["forms"] = nlohmann::json::array();
    for (const FormInfo* f : forms) {
      nlohmann::json params = nlohmann::json::array();
      for (const Parameter& p : f->params) {
        params.push_back({{"name", p.name},
                          {"unit", p.unit},
                          {"default", p.value},
                          {"lower", Bound(p.lower)},
                          {"upper", Bound(p.upper)}});
      }
      nlohmann::json entry = {{"id", f->id},
                              {"slot", SlotName(f->slot)},
                              {"group", SlotGroup(f->slot)},
                              {"equation", f->equation},
                              {"title", f->title},
                              {"note", f->note},
                              {"parameters", params},
                              {"inputs", SignalsJson(f->inputs)},
                              {"outputs", SignalsJson(f->outputs)}};
      for (auto& o : entry["outputs"]) {
        for (auto& b : o["envelope"]) {
          if (b.is_number() && !std::isfinite(b.get<double>())) b = nullptr;
        }
      }
      if (f->slot == Slot::kThrottleAngle) entry["normalised"] = f->normalised;
      if (f->is_map()) {
        entry["axes"] = {{"engine_speed", f->axis_x}, {"manifold_pressure", f->axis_y}};
      }
      if (options.check) {
        nlohmann::json findings = nlohmann::json::array();
        for (const Finding& finding :
             CheckPlausibility(*f, f->DefaultParams(), constants).findings) {
          findings.push_back({{"check", finding.check}, {"message", finding.message}});
        }
        entry["plausibility"] = findings;
      }
      out["forms"].push_back(entry);
    }
    std::cout << out.dump(2) << '\n';
    return;
  }

  std::string current_slot;
  for (const FormInfo* f : forms) {
    if (current_slot != SlotName(f->slot)) {
      current_slot = SlotName(f->slot);
      std::cout << fmt::format("\n== {} ({}) ==\n", current_slot, SlotGroup(f->slot));
    }
    std::cout << fmt::format("{:<32} eq {:<14} {}\n", f->id, f->equation, f->title);
    std::string inputs;
    for (const Signal& s : f->inputs) {
      inputs += fmt::format("{}{} [{}{}]", inputs.empty() ? "" : ", ", s.name, s.si_unit,
                            s.form_unit != s.si_unit ? ", as " + s.form_unit : "");
    }
    std::string outputs;
    for (const Signal& s : f->outputs) {
      outputs += fmt::format("{}{} [{}]", outputs.empty() ? "" : ", ", s.name, s.si_unit);
    }
    std::cout << fmt::format("    in:  {}\n    out: {}\n", inputs.empty() ? "(none)" : inputs,
                             outputs);
    if (!f->note.empty()) std::cout << fmt::format("    note: {}\n", f->note);
    if (f->is_map()) {
      std::cout << fmt::format(
          "    {} cells over {} speeds x {} pressures (defaults from the "
          "literature regression)\n",
          f->params.size(), f->axis_x.size(), f->axis_y.size());
    } else if (!f->params.empty()) {
      std::cout << fmt::format("    {:<10} {:>12} {:>12} {:>12}  {}\n", "param", "default", "lower",
                               "upper", "unit");
      for (const Parameter& p : f->params) {
        std::cout << fmt::format("    {:<10} {:>12.6g} {:>12.6g} {:>12.6g}  {}\n", p.name, p.value,
                                 p.lower, p.upper, p.unit);
      }
    }
    if (options.check) {
      const PlausibilityReport report = CheckPlausibility(*f, f->DefaultParams(), constants);
      if (report.plausible()) {
        std::cout << "    plausibility: ok with the literature defaults\n";
      }
      for (const Finding& finding : report.findings) {
        std::cout << fmt::format("    plausibility [{}]: {}\n", finding.check, finding.message);
      }
    }
  }
  std::cout << fmt::format("\n{} forms\n", forms.size());
}

}  // namespace

void RegisterFormsCommand(CLI::App& app) {
  auto options = std::make_shared<FormsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "forms", "List every built-in sub-model form with its equation number and parameters");
  cmd->add_option("--slot", options->slot,
                  "Only this slot (throttle_angle, pressure, ve, thermal, ...) or group "
                  "(throttle, manifold, engine)");
  cmd->add_flag("--json", options->json, "Machine-readable output");
  cmd->add_flag("--check", options->check,
                "Run the plausibility checks on each form's literature defaults");
  cmd->add_option("--engine", options->engine,
                  "engine.json whose geometry the checks use (default: the seed's engine)")
      ->check(CLI::ExistingFile);
  cmd->callback([options]() { RunForms(*options); });
}

void RegisterEngineCommand(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto save = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "engine", "Validate an engine.json and print it in SI (optionally save it normalised)");
  cmd->add_option("ENGINE", *path, "engine.json")->required();
  cmd->add_option("--save", *save, "Write the validated engine, all values in SI, to this file")
      ->check(OutputFile());
  cmd->callback([path, save]() {
    const EngineSpec engine = LoadEngineSpec(*path);
    std::cout << EngineSpecToJson(engine).dump(2) << '\n';
    std::cout << fmt::format("displacement {:.4g} L, Otto limit computed from r = {:g}\n",
                             engine.DisplacedVolume() * 1e3, engine.compression_ratio);
    for (const std::string& key : engine.defaulted) {
      std::cout << fmt::format("default used for '{}'\n", key);
    }
    if (!save->empty()) SaveEngineSpec(engine, *save);
  });
}

}  // namespace mvemcal
