// modelDescription.xml of an FMU (FmuModelDescription): the XML the archive carries beside the
// runtime, written from the variables' layout.
#include "export/fmu/fmu_description.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <utility>
#include <vector>

#include "model/common/text_escape.h"

namespace mvemcal {
namespace {

using Causality = FmuVariable::Causality;
using Variability = FmuVariable::Variability;

// The units the XML defines with their SI base and display units.
struct UnitDefinition {
  const char* name;
  int kg, m, s, K, rad;
  double factor;
  std::vector<std::pair<const char*, double>> display;  // name, factor (offset 0)
};
const std::vector<UnitDefinition>& KnownUnits() {
  static const std::vector<UnitDefinition> units = {
      {"Pa", 1, -1, -2, 0, 0, 1.0, {{"kPa", 1e-3}, {"bar", 1e-5}}},
      {"Pa/s", 1, -1, -3, 0, 0, 1.0, {{"kPa/s", 1e-3}}},
      {"rad/s", 0, 0, -1, 0, 1, 1.0, {{"rpm", 30.0 / kPi}}},
      {"rad/s2", 0, 0, -2, 0, 1, 1.0, {{"rpm/s", 30.0 / kPi}}},
      {"rad", 0, 0, 0, 0, 1, 1.0, {{"deg", 180.0 / kPi}}},
      {"deg", 0, 0, 0, 0, 1, kPi / 180.0, {}},
      {"deg/s", 0, 0, -1, 0, 1, kPi / 180.0, {}},
      {"rpm", 0, 0, -1, 0, 1, kPi / 30.0, {}},
      {"rpm/s", 0, 0, -2, 0, 1, kPi / 30.0, {}},
      {"W", 1, 2, -3, 0, 0, 1.0, {{"kW", 1e-3}}},
      {"K", 0, 0, 0, 1, 0, 1.0, {}},
      {"kg", 1, 0, 0, 0, 0, 1.0, {{"mg", 1e6}}},
      {"kg/s", 1, 0, -1, 0, 0, 1.0, {{"g/s", 1e3}}},
      {"kg/s2", 1, 0, -2, 0, 0, 1.0, {}},
      {"N.m", 1, 2, -2, 0, 0, 1.0, {}},
      {"m^3", 0, 3, 0, 0, 0, 1.0, {}},
      {"kg*m^2", 1, 2, 0, 0, 0, 1.0, {}},
  };
  return units;
}

const char* DisplayUnitOf(const std::string& unit) {
  if (unit == "Pa") return "kPa";
  if (unit == "rad/s") return "rpm";
  if (unit == "rad") return "deg";
  if (unit == "W") return "kW";
  return nullptr;
}

const char* VariabilityName(Variability v) {
  switch (v) {
    case Variability::kFixed:
      return "fixed";
    case Variability::kTunable:
      return "tunable";
    case Variability::kContinuous:
      return "continuous";
  }
  return "continuous";
}

// The root element's opening tag and the Model Exchange and Co-Simulation elements.
std::string DescriptionHead(const ParameterSet& set, const std::string& model_identifier,
                            const std::string& guid, const std::string& generation_tool) {
  std::string x;
  x += fmt::format(
      "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" "
      "generationTool=\"{}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">\n",
      MarkupEscape(model_identifier), MarkupEscape(guid),
      MarkupEscape("Mean value engine model of " + set.engine.name +
          " (throttle, manifold, crankshaft, PID speed controller, dyno load)"),
      MarkupEscape(generation_tool));
  const char* common =
      "canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" "
      "providesDirectionalDerivative=\"false\" canNotUseMemoryManagementFunctions=\"true\" "
      "canBeInstantiatedOnlyOncePerProcess=\"false\" needsExecutionTool=\"false\"";
  x += fmt::format(
      "  <ModelExchange modelIdentifier=\"{}\" completedIntegratorStepNotNeeded=\"true\" {}/>\n",
      MarkupEscape(model_identifier), common);
  x += fmt::format(
      "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" "
      "canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" {}/>\n",
      MarkupEscape(model_identifier), common);
  return x;
}

// The units the variables use: the known ones with their SI base, the others by name.
std::string UnitDefinitions(const FmuLayout& layout) {
  std::string x;
  std::set<std::string> used;
  for (const FmuVariable& v : layout.reals) {
    if (!v.unit.empty()) used.insert(v.unit);
  }
  x += "  <UnitDefinitions>\n";
  for (const std::string& u : used) {
    const auto& known = KnownUnits();
    const auto it = std::find_if(known.begin(), known.end(),
                                 [&](const UnitDefinition& d) { return u == d.name; });
    if (it == known.end()) {
      x += fmt::format("    <Unit name=\"{}\"/>\n", MarkupEscape(u));
      continue;
    }
    x += fmt::format("    <Unit name=\"{}\">\n      <BaseUnit", MarkupEscape(u));
    auto exponent = [&](const char* name, int e) {
      if (e != 0) x += fmt::format(" {}=\"{}\"", name, e);
    };
    exponent("kg", it->kg);
    exponent("m", it->m);
    exponent("s", it->s);
    exponent("K", it->K);
    exponent("rad", it->rad);
    if (it->factor != 1.0) x += fmt::format(" factor=\"{:.17g}\"", it->factor);
    x += "/>\n";
    for (const auto& [name, factor] : it->display) {
      x += fmt::format("      <DisplayUnit name=\"{}\" factor=\"{:.17g}\"/>\n", name, factor);
    }
    x += "    </Unit>\n";
  }
  x += "  </UnitDefinitions>\n";
  return x;
}

// Every variable, the reals then the Booleans, each numbered in a comment by its 1-based
// position (the index ModelStructure refers to it by).
std::string ModelVariables(const FmuLayout& layout) {
  std::string x;
  x += "  <ModelVariables>\n";
  size_t index = 0;
  auto variable = [&](const FmuVariable& v, size_t vr) {
    ++index;
    x += fmt::format(
        "    <!-- {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" "
        "description=\"{}\" causality=\"{}\" variability=\"{}\"",
        index, MarkupEscape(v.name), vr, MarkupEscape(v.description), CausalityName(v.causality),
        VariabilityName(v.variability));
    if (v.causality == Causality::kParameter) {
      x += " initial=\"exact\"";
    } else if (v.causality != Causality::kInput) {
      x += " initial=\"calculated\"";
    }
    x += ">\n      ";
    if (v.boolean) {
      x += fmt::format("<Boolean start=\"{}\"/>", v.start != 0.0 ? "true" : "false");
    } else {
      x += "<Real";
      if (!v.unit.empty()) x += fmt::format(" unit=\"{}\"", MarkupEscape(v.unit));
      if (const char* d = DisplayUnitOf(v.unit)) x += fmt::format(" displayUnit=\"{}\"", d);
      if (v.derivative_of >= 0) x += fmt::format(" derivative=\"{}\"", v.derivative_of + 1);
      if (v.has_start) x += fmt::format(" start=\"{:.17g}\"", v.start);
      x += "/>";
    }
    x += "\n    </ScalarVariable>\n";
  };
  for (size_t vr = 0; vr < layout.reals.size(); ++vr) variable(layout.reals[vr], vr);
  for (size_t vr = 0; vr < layout.booleans.size(); ++vr) variable(layout.booleans[vr], vr);
  x += "  </ModelVariables>\n";
  return x;
}

// Indices are 1-based positions in ModelVariables (the reals come first); no dependencies
// are listed, which declares that every unknown may depend on every known.
std::string ModelStructure(const FmuLayout& layout) {
  std::string x;
  std::vector<size_t> outputs, derivatives, initial;
  for (size_t i = 0; i < layout.reals.size(); ++i) {
    const FmuVariable& v = layout.reals[i];
    if (v.causality == Causality::kOutput) outputs.push_back(i + 1);
    if (v.derivative_of >= 0) derivatives.push_back(i + 1);
    if (v.causality == Causality::kOutput || v.derivative_of >= 0 || v.state >= 0) {
      initial.push_back(i + 1);
    }
  }
  auto unknowns = [&](const char* element, const std::vector<size_t>& list) {
    x += fmt::format("    <{}>\n", element);
    for (size_t i : list) x += fmt::format("      <Unknown index=\"{}\"/>\n", i);
    x += fmt::format("    </{}>\n", element);
  };
  x += "  <ModelStructure>\n";
  unknowns("Outputs", outputs);
  unknowns("Derivatives", derivatives);
  unknowns("InitialUnknowns", initial);
  x += "  </ModelStructure>\n";
  return x;
}

}  // namespace

std::string FmuModelDescription(const ParameterSet& set, const FmuLayout& layout,
                                const std::string& model_identifier, const std::string& guid,
                                const std::string& generation_tool) {
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  x += DescriptionHead(set, model_identifier, guid, generation_tool);
  x += UnitDefinitions(layout);
  x += "  <DefaultExperiment startTime=\"0\" stopTime=\"120\" tolerance=\"0.0001\" "
       "stepSize=\"0.001\"/>\n";
  x += ModelVariables(layout);
  x += ModelStructure(layout);
  x += "</fmiModelDescription>\n";
  return x;
}

}  // namespace mvemcal
