// The FMU of the bundled engine's fitted parameter set (reports/reference-engine), loaded as
// an importer loads it: unzipped, its binary dlopen'ed, driven through the FMI 2.0 C API.
// modelDescription.xml is checked against the standard's rules (FMI 2.0 sections 2.2.7 and
// 2.2.8: unique names and value references, the causality x variability x initial table,
// derivatives of continuous states, the model structure); the co-simulation of the
// chapter-6 scenario against the simulator's own run of it (what `mvemcal simulate` runs, to
// 1e-6, and its CSV to the digits it prints); Model Exchange by an independent RK4 over
// fmi2GetDerivatives against the simulator at a tight tolerance; bad calls return
// fmi2Error with a logger message.

#include <dlfcn.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <libxml/parser.h>
#include <libxml/tree.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "common/test_util.h"
#include "export/fmu/fmi2.h"
#include "export/fmu/fmu_archive.h"
#include "export/fmu/fmu_description.h"
#include "export/fmu/fmu_model.h"
#include "model/common/error.h"
#include "model/forms/form.h"
#include "model/params/parameter_set.h"
#include "model/scenario/scenario.h"
#include "sim/mvem.h"
#include "sim/simulator.h"

namespace mvemcal {
namespace {

using testing::FileExists;
using testing::ReadFile;

const std::string kParams =
    std::string(MVEMCAL_TEST_DATA_DIR) + "/../reports/reference-engine/parameters.json";
constexpr const char* kIdentifier = "reference_engine";

// The importer's side: the logger's messages.
std::vector<std::string> g_messages;
void Logger(fmi2ComponentEnvironment, fmi2String, fmi2Status status, fmi2String category,
            fmi2String message, ...) {
  char buffer[4096];
  va_list args;
  va_start(args, message);
  std::vsnprintf(buffer, sizeof(buffer), message, args);
  va_end(args);
  g_messages.push_back(fmt::format("[{}] {}: {}", static_cast<int>(status), category, buffer));
}
const fmi2CallbackFunctions kCallbacks = {Logger, nullptr, nullptr, nullptr, nullptr};

bool Logged(const std::string& part) {
  return std::any_of(g_messages.begin(), g_messages.end(),
                     [&](const std::string& m) { return m.find(part) != std::string::npos; });
}

struct Api {
  void* handle = nullptr;
  template <typename F>
  F Get(const char* name) {
    void* f = dlsym(handle, name);
    EXPECT_NE(f, nullptr) << name;
    return reinterpret_cast<F>(f);
  }
#define FMI2_FN(name) decltype(&::name) name = nullptr
  FMI2_FN(fmi2GetVersion);
  FMI2_FN(fmi2Instantiate);
  FMI2_FN(fmi2FreeInstance);
  FMI2_FN(fmi2SetupExperiment);
  FMI2_FN(fmi2EnterInitializationMode);
  FMI2_FN(fmi2ExitInitializationMode);
  FMI2_FN(fmi2Terminate);
  FMI2_FN(fmi2Reset);
  FMI2_FN(fmi2GetReal);
  FMI2_FN(fmi2SetReal);
  FMI2_FN(fmi2GetBoolean);
  FMI2_FN(fmi2SetBoolean);
  FMI2_FN(fmi2DoStep);
  FMI2_FN(fmi2GetFMUstate);
  FMI2_FN(fmi2EnterContinuousTimeMode);
  FMI2_FN(fmi2SetTime);
  FMI2_FN(fmi2SetContinuousStates);
  FMI2_FN(fmi2GetContinuousStates);
  FMI2_FN(fmi2GetDerivatives);
  FMI2_FN(fmi2NewDiscreteStates);
#undef FMI2_FN
};

// Unpacks an FMU into dir as an importer does; returns the path of its binary.
std::string Unpack(const std::map<std::string, std::string>& entries, const std::string& dir,
                   const std::string& identifier) {
  for (const auto& [name, bytes] : entries) {
    if (name.back() == '/') continue;
    const std::filesystem::path p = std::filesystem::path(dir) / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
  }
  return dir + "/binaries/linux64/" + identifier + ".so";
}

// The FMU, written once for the suite and unpacked as an importer does.
class Fmu : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(::testing::TempDir() + "/fmu_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(*dir_);
    const std::string fmu = *dir_ + "/engine.fmu";
    guid_ = new std::string(WriteFmu(kParams, kIdentifier, MVEMCAL_FMU_BINARY, fmu).guid);
    entries_ = new std::map<std::string, std::string>(ReadZipEntries(fmu));
    const std::string so = Unpack(*entries_, *dir_ + "/unpacked", kIdentifier);
    api_ = new Api;
    api_->handle = dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
    ASSERT_NE(api_->handle, nullptr) << dlerror();
#define FMI2_GET(name) api_->name = api_->Get<decltype(&::name)>(#name)
    FMI2_GET(fmi2GetVersion);
    FMI2_GET(fmi2Instantiate);
    FMI2_GET(fmi2FreeInstance);
    FMI2_GET(fmi2SetupExperiment);
    FMI2_GET(fmi2EnterInitializationMode);
    FMI2_GET(fmi2ExitInitializationMode);
    FMI2_GET(fmi2Terminate);
    FMI2_GET(fmi2Reset);
    FMI2_GET(fmi2GetReal);
    FMI2_GET(fmi2SetReal);
    FMI2_GET(fmi2GetBoolean);
    FMI2_GET(fmi2SetBoolean);
    FMI2_GET(fmi2DoStep);
    FMI2_GET(fmi2GetFMUstate);
    FMI2_GET(fmi2EnterContinuousTimeMode);
    FMI2_GET(fmi2SetTime);
    FMI2_GET(fmi2SetContinuousStates);
    FMI2_GET(fmi2GetContinuousStates);
    FMI2_GET(fmi2GetDerivatives);
    FMI2_GET(fmi2NewDiscreteStates);
#undef FMI2_GET
  }
  static void TearDownTestSuite() {
    if (api_ != nullptr && api_->handle != nullptr) dlclose(api_->handle);
    delete api_;
    delete entries_;
    delete guid_;
    delete dir_;
  }
  void SetUp() override {
    ASSERT_NE(api_, nullptr);
    ASSERT_NE(api_->handle, nullptr);
    g_messages.clear();
  }

  static std::string ResourceUri() { return "file://" + *dir_ + "/unpacked/resources"; }
  fmi2Component Instantiate(fmi2Type type, const std::string& guid) {
    return api_->fmi2Instantiate("engine", type, guid.c_str(), ResourceUri().c_str(), &kCallbacks,
                                 fmi2False, fmi2False);
  }
  static double Real(fmi2Component c, fmi2ValueReference vr) {
    double v = NAN;
    EXPECT_EQ(api_->fmi2GetReal(c, &vr, 1, &v), fmi2OK);
    return v;
  }
  static fmi2Status SetReal(fmi2Component c, fmi2ValueReference vr, double v) {
    return api_->fmi2SetReal(c, &vr, 1, &v);
  }

  static std::string* dir_;
  static std::string* guid_;
  static std::map<std::string, std::string>* entries_;
  static Api* api_;
};
std::string* Fmu::dir_ = nullptr;
std::string* Fmu::guid_ = nullptr;
std::map<std::string, std::string>* Fmu::entries_ = nullptr;
Api* Fmu::api_ = nullptr;

// modelDescription.xml, parsed.
struct Variable {
  std::string name, causality, variability, initial, type, unit, display_unit;
  unsigned vr = 0;
  bool has_start = false;
  double start = NAN;
  int derivative = 0;  // 1-based index of the state, 0 none
};
struct Description {
  std::map<std::string, std::string> root, me, cs;
  std::vector<Variable> variables;
  std::map<std::string, std::set<std::string>> units;  // unit -> its display units
  std::map<std::string, std::vector<int>> structure;   // Outputs, Derivatives, InitialUnknowns
};

std::map<std::string, std::string> Attributes(xmlNode* n) {
  std::map<std::string, std::string> out;
  for (xmlAttr* a = n->properties; a != nullptr; a = a->next) {
    xmlChar* v = xmlNodeListGetString(n->doc, a->children, 1);
    out[reinterpret_cast<const char*>(a->name)] = v != nullptr ? reinterpret_cast<char*>(v) : "";
    xmlFree(v);
  }
  return out;
}
bool Is(xmlNode* n, const char* name) {
  return n->type == XML_ELEMENT_NODE && xmlStrcmp(n->name, BAD_CAST name) == 0;
}

Description Parse(const std::string& xml) {
  Description d;
  xmlDoc* doc = xmlReadMemory(xml.data(), static_cast<int>(xml.size()), "modelDescription.xml",
                              nullptr, XML_PARSE_NONET);
  EXPECT_NE(doc, nullptr) << "modelDescription.xml is not well-formed XML";
  if (doc == nullptr) return d;
  xmlNode* root = xmlDocGetRootElement(doc);
  EXPECT_TRUE(Is(root, "fmiModelDescription"));
  d.root = Attributes(root);
  for (xmlNode* n = root->children; n != nullptr; n = n->next) {
    if (Is(n, "ModelExchange")) d.me = Attributes(n);
    if (Is(n, "CoSimulation")) d.cs = Attributes(n);
    if (Is(n, "UnitDefinitions")) {
      for (xmlNode* u = n->children; u != nullptr; u = u->next) {
        if (!Is(u, "Unit")) continue;
        std::set<std::string>& display = d.units[Attributes(u)["name"]];
        for (xmlNode* du = u->children; du != nullptr; du = du->next) {
          if (Is(du, "DisplayUnit")) display.insert(Attributes(du)["name"]);
        }
      }
    }
    if (Is(n, "ModelVariables")) {
      for (xmlNode* v = n->children; v != nullptr; v = v->next) {
        if (!Is(v, "ScalarVariable")) continue;
        std::map<std::string, std::string> a = Attributes(v);
        Variable var;
        var.name = a["name"];
        var.vr = static_cast<unsigned>(std::stoul(a.at("valueReference")));
        var.causality = a.count("causality") ? a["causality"] : "local";
        var.variability = a.count("variability") ? a["variability"] : "continuous";
        var.initial = a["initial"];
        for (xmlNode* t = v->children; t != nullptr; t = t->next) {
          if (t->type != XML_ELEMENT_NODE) continue;
          var.type = reinterpret_cast<const char*>(t->name);
          std::map<std::string, std::string> ta = Attributes(t);
          var.unit = ta["unit"];
          var.display_unit = ta["displayUnit"];
          if (ta.count("start")) {
            var.has_start = true;
            var.start = ta["start"] == "true"    ? 1.0
                        : ta["start"] == "false" ? 0.0
                                                 : std::stod(ta["start"]);
          }
          if (ta.count("derivative")) var.derivative = std::stoi(ta["derivative"]);
        }
        d.variables.push_back(var);
      }
    }
    if (Is(n, "ModelStructure")) {
      for (xmlNode* s = n->children; s != nullptr; s = s->next) {
        if (s->type != XML_ELEMENT_NODE) continue;
        std::vector<int>& list = d.structure[reinterpret_cast<const char*>(s->name)];
        for (xmlNode* u = s->children; u != nullptr; u = u->next) {
          if (Is(u, "Unknown")) list.push_back(std::stoi(Attributes(u)["index"]));
        }
      }
    }
  }
  xmlFreeDoc(doc);
  return d;
}

// The causality x variability combinations FMI 2.0 allows (table in section 2.2.7), and
// for each the values `initial` may take ("" where it must be absent).
std::set<std::string> AllowedInitial(const std::string& causality, const std::string& variability) {
  const std::string c = causality, v = variability;
  if (v == "constant" && (c == "output" || c == "local")) return {"exact"};
  if ((v == "fixed" || v == "tunable") && c == "parameter") return {"exact"};
  if ((v == "fixed" || v == "tunable") && c == "calculatedParameter") {
    return {"calculated", "approx"};
  }
  if ((v == "fixed" || v == "tunable") && c == "local") return {"calculated", "approx"};
  if ((v == "discrete" || v == "continuous") && c == "input") return {""};
  if ((v == "discrete" || v == "continuous") && (c == "output" || c == "local")) {
    return {"exact", "approx", "calculated"};
  }
  if (v == "continuous" && c == "independent") return {""};
  return {};  // not a combination the standard allows
}

const Variable* Find(const Description& d, const std::string& name) {
  for (const Variable& v : d.variables) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

TEST_F(Fmu, ArchiveHoldsTheBinaryTheSetAndTheDescription) {
  ASSERT_TRUE(entries_->count("modelDescription.xml"));
  ASSERT_TRUE(entries_->count(std::string("binaries/linux64/") + kIdentifier + ".so"));
  EXPECT_EQ(entries_->at("resources/parameters.json"), ReadFile(kParams));
  EXPECT_EQ(entries_->at(std::string("binaries/linux64/") + kIdentifier + ".so"),
            ReadFile(MVEMCAL_FMU_BINARY));
  const nlohmann::json meta = nlohmann::json::parse(entries_->at("resources/mvemcal-fmu.json"));
  EXPECT_EQ(meta.at("guid"), *guid_);
  EXPECT_EQ(std::string(api_->fmi2GetVersion()), "2.0");
  // The same set gives the same GUID; another identifier another.
  const std::string again = *dir_ + "/again.fmu";
  EXPECT_EQ(WriteFmu(kParams, kIdentifier, MVEMCAL_FMU_BINARY, again).guid, *guid_);
  EXPECT_NE(WriteFmu(kParams, "other", MVEMCAL_FMU_BINARY, again).guid, *guid_);
}

TEST_F(Fmu, ModelDescriptionFollowsTheStandardsRules) {
  const Description d = Parse(entries_->at("modelDescription.xml"));
  ASSERT_FALSE(d.variables.empty());
  EXPECT_EQ(d.root.at("fmiVersion"), "2.0");
  EXPECT_EQ(d.root.at("guid"), *guid_);
  EXPECT_EQ(d.me.at("modelIdentifier"), kIdentifier);
  EXPECT_EQ(d.cs.at("modelIdentifier"), kIdentifier);
  EXPECT_EQ(d.root.at("numberOfEventIndicators"), "0");

  std::set<std::string> names;
  std::map<std::string, std::set<unsigned>> vrs;  // unique per base type
  for (const Variable& v : d.variables) {
    SCOPED_TRACE(v.name);
    EXPECT_TRUE(names.insert(v.name).second) << "duplicate name";
    EXPECT_TRUE(vrs[v.type].insert(v.vr).second) << "duplicate value reference";
    const std::set<std::string> allowed = AllowedInitial(v.causality, v.variability);
    ASSERT_FALSE(allowed.empty()) << v.causality << " x " << v.variability;
    EXPECT_TRUE(allowed.count(v.initial)) << "initial '" << v.initial << "'";
    // The default initial where the attribute is absent (the standard's table).
    std::string initial = v.initial;
    if (initial.empty() && v.causality != "input" && v.causality != "independent") {
      initial = v.causality == "parameter" || v.variability == "constant" ? "exact" : "calculated";
    }
    const bool start_required = v.causality == "input" || initial == "exact" || initial == "approx";
    EXPECT_EQ(v.has_start, start_required);
    if (v.variability == "continuous") {
      EXPECT_EQ(v.type, "Real");
    }
    if (!v.unit.empty()) {
      ASSERT_TRUE(d.units.count(v.unit)) << "unit " << v.unit << " is not defined";
      if (!v.display_unit.empty()) {
        EXPECT_TRUE(d.units.at(v.unit).count(v.display_unit));
      }
    }
    if (v.derivative != 0) {
      ASSERT_GE(v.derivative, 1);
      ASSERT_LE(v.derivative, static_cast<int>(d.variables.size()));
      const Variable& state = d.variables[static_cast<size_t>(v.derivative - 1)];
      EXPECT_EQ(state.type, "Real");
      EXPECT_EQ(state.variability, "continuous");
      EXPECT_EQ(v.name, "der(" + state.name + ")");
    }
  }
  // Outputs: exactly the output variables; Derivatives: exactly those with a derivative;
  // InitialUnknowns: the outputs, the derivatives and the calculated states; all ascending.
  std::vector<int> outputs, derivatives, initial;
  for (size_t i = 0; i < d.variables.size(); ++i) {
    const Variable& v = d.variables[i];
    const int index = static_cast<int>(i + 1);
    if (v.causality == "output") outputs.push_back(index);
    if (v.derivative != 0) derivatives.push_back(index);
    const bool is_state = std::any_of(d.variables.begin(), d.variables.end(),
                                      [&](const Variable& w) { return w.derivative == index; });
    if (v.causality == "output" || v.derivative != 0 || (is_state && v.initial == "calculated")) {
      initial.push_back(index);
    }
  }
  EXPECT_EQ(d.structure.at("Outputs"), outputs);
  EXPECT_EQ(d.structure.at("Derivatives"), derivatives);
  EXPECT_EQ(d.structure.at("InitialUnknowns"), initial);
  EXPECT_EQ(derivatives.size(), 4u);  // Pm, speed, the PID's integral and filter

  // Every fitted value is a tunable parameter with its value as start, read independently
  // from the parameter set's JSON.
  const nlohmann::json set = nlohmann::json::parse(ReadFile(kParams));
  size_t parameters = 0;
  for (const auto& [slot, record] : set.at("slots").items()) {
    for (const nlohmann::json& p : record.at("parameters")) {
      SCOPED_TRACE(slot + "." + p.at("name").get<std::string>());
      const Variable* v = Find(d, slot + "." + p.at("name").get<std::string>());
      ASSERT_NE(v, nullptr);
      EXPECT_EQ(v->causality, "parameter");
      EXPECT_EQ(v->variability, "tunable");
      EXPECT_EQ(v->start, p.at("value").get<double>());
      const std::string unit = p.value("unit", "");
      EXPECT_EQ(v->unit, unit == "-" ? "" : unit);
      ++parameters;
    }
  }
  EXPECT_GT(parameters, 100u);  // the ve and spark maps' cells among them
  for (const char* input :
       {"throttle_angle", "speed_setpoint", "load_step", "ambient_pressure", "inlet_pressure"}) {
    ASSERT_NE(Find(d, input), nullptr) << input;
    EXPECT_EQ(Find(d, input)->causality, "input");
  }
  for (const char* output :
       {"manifold_pressure", "engine_speed", "air_mass_flow", "brake_torque", "brake_power"}) {
    ASSERT_NE(Find(d, output), nullptr) << output;
    EXPECT_EQ(Find(d, output)->causality, "output");
  }
}

// The value references by name, from the description (as an importer finds them).
std::map<std::string, fmi2ValueReference> References(const std::string& xml) {
  std::map<std::string, fmi2ValueReference> out;
  for (const Variable& v : Parse(xml).variables) out[v.name] = v.vr;
  return out;
}

TEST_F(Fmu, CoSimulationOfChapterSixMatchesTheSimulator) {
  const auto vr = References(entries_->at("modelDescription.xml"));
  const Mvem model = Mvem::FromParameterSet(LoadParameterSet(kParams));
  for (const Scenario& scenario : DefaultScenarios()) {
    SCOPED_TRACE(scenario.name);
    const Trace trace = Simulate(model, scenario);
    fmi2Component c = Instantiate(fmi2CoSimulation, *guid_);
    ASSERT_NE(c, nullptr);
    ASSERT_EQ(api_->fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 120.0), fmi2OK);
    ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
    ASSERT_EQ(SetReal(c, vr.at("speed_setpoint"), scenario.initial_speed), fmi2OK);
    ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
    const double h = scenario.output_interval;
    double worst = 0.0;
    for (size_t k = 0; k < trace.samples.size(); ++k) {
      const TraceSample& s = trace.samples[k];
      const double t = static_cast<double>(k) * h;
      ASSERT_NEAR(s.time, t, 1e-9);
      const std::pair<const char*, double> expected[] = {
          {"manifold_pressure", s.state[kPm]},
          {"engine_speed", s.state[kSpeed]},
          {"air_mass_flow", s.signals.throttle_flow},
          {"brake_torque", s.signals.brake_torque},
          {"brake_power", s.signals.brake_power},
          {"throttle_position", s.signals.throttle_angle}};
      for (const auto& [name, value] : expected) {
        const double got = Real(c, vr.at(name));
        worst = std::max(worst, std::abs(got - value) / std::abs(value));
        ASSERT_TRUE(testing::Near(got, value, 1e-6)) << name << " at t = " << t;
      }
      if (k + 1 == trace.samples.size()) break;
      // The outputs at t are those of the inputs up to t (the simulator records a segment's
      // end by its own law); then the scenario's inputs over the step from t (its steps fall
      // on communication points).
      ASSERT_EQ(SetReal(c, vr.at("speed_setpoint"), scenario.SpeedReference(t, t)), fmi2OK);
      ASSERT_EQ(SetReal(c, vr.at("load_step"), scenario.LoadStepPower(t, t)), fmi2OK);
      ASSERT_EQ(api_->fmi2DoStep(c, t, h, fmi2True), fmi2OK);
    }
    std::cout << fmt::format(
        "{}: {} communication steps of {} s, worst relative deviation {:.2g}\n", scenario.name,
        trace.samples.size() - 1, h, worst);
    EXPECT_EQ(api_->fmi2Terminate(c), fmi2OK);
    api_->fmi2FreeInstance(c);
  }
}

TEST_F(Fmu, CoSimulationMatchesTheSimulateCommandsCsv) {
  const std::string csv = *dir_ + "/trace.csv";
  const testing::CommandResult r =
      testing::RunMvemcal(fmt::format("simulate --params {} --out {}", kParams, csv), "fmu_sim");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = testing::ParseCsvRfc4180(ReadFile(csv));
  ASSERT_GT(rows.size(), 2u);
  const auto column = [&](const std::string& name) {
    const auto it = std::find(rows[0].begin(), rows[0].end(), name);
    EXPECT_NE(it, rows[0].end()) << name;
    return static_cast<size_t>(it - rows[0].begin());
  };
  const size_t c_case = column("case"), c_time = column("time[s]"),
               c_speed = column("engine_speed[rpm]"), c_pm = column("manifold_pressure[kPa]");
  const auto vr = References(entries_->at("modelDescription.xml"));
  fmi2Component c = Instantiate(fmi2CoSimulation, *guid_);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(api_->fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
  // The 3000 rpm case: a step at 60 s, 5 kW more load at 100 s; 1 ms communication steps.
  size_t compared = 0;
  const double h = 1e-3;
  size_t k = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    if (rows[i][c_case] != "3000 rpm") continue;
    const double t_row = std::stod(rows[i][c_time]);
    const size_t target = static_cast<size_t>(std::llround(t_row / h));
    for (; k < target; ++k) {
      const double t = static_cast<double>(k) * h;
      ASSERT_EQ(SetReal(c, vr.at("speed_setpoint"), (t < 60.0 ? 2000.0 : 3000.0) / kRadPerSecToRpm),
                fmi2OK);
      ASSERT_EQ(SetReal(c, vr.at("load_step"), t < 100.0 ? 0.0 : 5000.0), fmi2OK);
      ASSERT_EQ(api_->fmi2DoStep(c, t, h, fmi2True), fmi2OK);
    }
    // The CSV prints 7 significant digits of the speed and 6 of Pm.
    EXPECT_TRUE(testing::Near(Real(c, vr.at("engine_speed")) * kRadPerSecToRpm,
                              std::stod(rows[i][c_speed]), 1e-6, 1e-3))
        << "t = " << t_row;
    EXPECT_TRUE(testing::Near(Real(c, vr.at("manifold_pressure")) * 1e-3, std::stod(rows[i][c_pm]),
                              1e-5, 1e-4))
        << "t = " << t_row;
    ++compared;
  }
  EXPECT_EQ(compared, 2401u);  // 0 to 120 s every 0.05 s
  api_->fmi2FreeInstance(c);
}

TEST_F(Fmu, ModelExchangeDerivativesIntegrateToTheSimulatorsRun) {
  // An independent integrator over fmi2GetDerivatives (classical RK4, 0.5 ms: the manifold's
  // fastest mode, ~-65 1/s, is far inside its stability region) against the simulator at a
  // tolerance of 1e-9, through the 3000 rpm step.
  Scenario scenario = DefaultScenarios().front();
  scenario.end_time = 63.0;
  scenario.relative_tolerance = 1e-9;
  const Trace trace = Simulate(Mvem::FromParameterSet(LoadParameterSet(kParams)), scenario);
  const auto vr = References(entries_->at("modelDescription.xml"));
  fmi2Component c = Instantiate(fmi2ModelExchange, *guid_);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(api_->fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
  fmi2EventInfo info{};
  ASSERT_EQ(api_->fmi2NewDiscreteStates(c, &info), fmi2OK);
  EXPECT_EQ(info.nextEventTimeDefined, fmi2False);
  ASSERT_EQ(api_->fmi2EnterContinuousTimeMode(c), fmi2OK);
  constexpr size_t n = 4;
  double x[n], k1[n], k2[n], k3[n], k4[n], xs[n];
  ASSERT_EQ(api_->fmi2GetContinuousStates(c, x, n), fmi2OK);
  EXPECT_DOUBLE_EQ(x[0], trace.samples.front().state[kPm]);  // the same steady start
  auto f = [&](double t, const double* state, double* d) {
    ASSERT_EQ(api_->fmi2SetTime(c, t), fmi2OK);
    ASSERT_EQ(api_->fmi2SetContinuousStates(c, state, n), fmi2OK);
    ASSERT_EQ(api_->fmi2GetDerivatives(c, d, n), fmi2OK);
  };
  const double dt = 5e-4;
  const size_t steps = static_cast<size_t>(std::llround(scenario.end_time / dt));
  for (size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    // The setpoint steps at 60 s, on a step boundary.
    ASSERT_EQ(
        SetReal(c, vr.at("speed_setpoint"), (t < 60.0 - 1e-9 ? 2000.0 : 3000.0) / kRadPerSecToRpm),
        fmi2OK);
    f(t, x, k1);
    for (size_t i = 0; i < n; ++i) xs[i] = x[i] + 0.5 * dt * k1[i];
    f(t + 0.5 * dt, xs, k2);
    for (size_t i = 0; i < n; ++i) xs[i] = x[i] + 0.5 * dt * k2[i];
    f(t + 0.5 * dt, xs, k3);
    for (size_t i = 0; i < n; ++i) xs[i] = x[i] + dt * k3[i];
    f(t + dt, xs, k4);
    for (size_t i = 0; i < n; ++i) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    if (HasFatalFailure()) return;
  }
  const TraceSample& end = trace.samples.back();
  ASSERT_NEAR(end.time, scenario.end_time, 1e-9);
  EXPECT_TRUE(testing::Near(x[0], end.state[kPm], 1e-5)) << x[0] << " vs " << end.state[kPm];
  EXPECT_TRUE(testing::Near(x[1], end.state[kSpeed], 1e-5)) << x[1] << " vs " << end.state[kSpeed];
  EXPECT_GT(x[1] * kRadPerSecToRpm, 2900.0);  // it followed the step
  api_->fmi2FreeInstance(c);
}

TEST_F(Fmu, InitializationModeShowsTheStartItWillRunFrom) {
  // Values read in initialization mode follow the inputs set there, and are those the run
  // starts from: the steady state at 3000 rpm, not the 2000 rpm of the start values.
  const auto vr = References(entries_->at("modelDescription.xml"));
  fmi2Component c = Instantiate(fmi2CoSimulation, *guid_);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  const double pm_2000 = Real(c, vr.at("manifold_pressure"));
  ASSERT_EQ(SetReal(c, vr.at("speed_setpoint"), 3000.0 / kRadPerSecToRpm), fmi2OK);
  const double pm_3000 = Real(c, vr.at("manifold_pressure"));
  const double torque = Real(c, vr.at("brake_torque"));
  EXPECT_GT(pm_3000, pm_2000 + 1e3);  // the load curve takes more at 3000 rpm
  ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
  EXPECT_EQ(Real(c, vr.at("manifold_pressure")), pm_3000);
  EXPECT_EQ(Real(c, vr.at("brake_torque")), torque);
  EXPECT_NEAR(Real(c, vr.at("engine_speed")) * kRadPerSecToRpm, 3000.0, 1e-9);
  api_->fmi2FreeInstance(c);
}

TEST_F(Fmu, InletPressureFollowsTheAmbientUntilSet) {
  const auto vr = References(entries_->at("modelDescription.xml"));
  fmi2Component c = Instantiate(fmi2CoSimulation, *guid_);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  const double angle_100 = Real(c, vr.at("throttle_position"));
  ASSERT_EQ(SetReal(c, vr.at("ambient_pressure"), 90e3), fmi2OK);  // at altitude
  EXPECT_EQ(Real(c, vr.at("inlet_pressure")), 90e3);
  // The same load from a lower upstream pressure: the throttle opens further.
  const double angle_90 = Real(c, vr.at("throttle_position"));
  EXPECT_GT(angle_90, angle_100 + 0.1 * kDegToRad);
  // Setting the inlet to its start value (the engine's ambient) takes it off the 90 kPa.
  // The exhaust stays at the 90 kPa ambient: less pumping work than at 100 kPa, so the
  // throttle closes even below its 100 kPa angle.
  const double start = LoadParameterSet(kParams).engine.ambient_pressure;
  ASSERT_EQ(SetReal(c, vr.at("inlet_pressure"), start), fmi2OK);
  EXPECT_EQ(Real(c, vr.at("inlet_pressure")), start);
  EXPECT_LT(Real(c, vr.at("throttle_position")), angle_100);
  ASSERT_EQ(SetReal(c, vr.at("inlet_pressure"), 150e3), fmi2OK);  // boost
  ASSERT_EQ(SetReal(c, vr.at("ambient_pressure"), 95e3), fmi2OK);
  EXPECT_EQ(Real(c, vr.at("inlet_pressure")), 150e3);
  EXPECT_LT(Real(c, vr.at("throttle_position")), angle_100);
  api_->fmi2FreeInstance(c);
}

TEST_F(Fmu, ModelExchangeTakesOnlyInputsInContinuousTimeMode) {
  const auto vr = References(entries_->at("modelDescription.xml"));
  fmi2Component c = Instantiate(fmi2ModelExchange, *guid_);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
  ASSERT_EQ(api_->fmi2EnterContinuousTimeMode(c), fmi2OK);
  EXPECT_EQ(SetReal(c, vr.at("load_step"), 1000.0), fmi2OK);
  EXPECT_EQ(SetReal(c, vr.at("throttle.M_thr"), 1.0), fmi2Error);
  EXPECT_TRUE(Logged("in continuous-time mode only inputs can be set"));
  EXPECT_EQ(api_->fmi2DoStep(c, 0.0, 1e-3, fmi2True), fmi2Error);  // a CS call
  api_->fmi2FreeInstance(c);
}

TEST_F(Fmu, TunableParameterChangesTheModel) {
  // A larger M_thr passes the same air at a smaller angle: the PID holds 3000 rpm with the
  // throttle less open.
  const auto vr = References(entries_->at("modelDescription.xml"));
  const double m_thr = LoadParameterSet(kParams).at("throttle").value("M_thr");
  fmi2Component c = Instantiate(fmi2CoSimulation, *guid_);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(api_->fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  ASSERT_EQ(SetReal(c, vr.at("speed_setpoint"), 3000.0 / kRadPerSecToRpm), fmi2OK);
  ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
  auto settle = [&](double from) {
    for (int k = 0; k < 200; ++k) {
      EXPECT_EQ(api_->fmi2DoStep(c, from + 0.1 * k, 0.1, fmi2True), fmi2OK);
    }
    return Real(c, vr.at("throttle_position"));
  };
  const double before = settle(0.0);
  EXPECT_EQ(Real(c, vr.at("throttle.M_thr")), m_thr);
  ASSERT_EQ(SetReal(c, vr.at("throttle.M_thr"), 1.5 * m_thr), fmi2OK);
  const double after = settle(20.0);
  EXPECT_LT(after, before - 0.5 * kDegToRad) << before * kRadToDeg << " -> " << after * kRadToDeg;
  EXPECT_NEAR(Real(c, vr.at("engine_speed")) * kRadPerSecToRpm, 3000.0, 5.0);
  // Reset: the start values again.
  ASSERT_EQ(api_->fmi2Reset(c), fmi2OK);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  EXPECT_EQ(Real(c, vr.at("throttle.M_thr")), m_thr);
  api_->fmi2FreeInstance(c);
}

TEST_F(Fmu, OpenLoopFollowsTheThrottleInput) {
  const auto vr = References(entries_->at("modelDescription.xml"));
  fmi2Component c = Instantiate(fmi2CoSimulation, *guid_);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  const fmi2ValueReference control = 0;
  const fmi2Boolean off = fmi2False;
  ASSERT_EQ(api_->fmi2SetBoolean(c, &control, 1, &off), fmi2OK);
  ASSERT_EQ(SetReal(c, vr.at("throttle_angle"), 20.0 * kDegToRad), fmi2OK);
  ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
  EXPECT_DOUBLE_EQ(Real(c, vr.at("throttle_position")), 20.0 * kDegToRad);
  const double pm_20 = Real(c, vr.at("manifold_pressure"));
  ASSERT_EQ(SetReal(c, vr.at("throttle_angle"), 40.0 * kDegToRad), fmi2OK);
  for (int k = 0; k < 20; ++k) ASSERT_EQ(api_->fmi2DoStep(c, 0.05 * k, 0.05, fmi2True), fmi2OK);
  EXPECT_GT(Real(c, vr.at("manifold_pressure")), pm_20 + 5e3);  // the manifold fills
  // A fixed parameter cannot change after initialisation.
  const fmi2Boolean on = fmi2True;
  EXPECT_EQ(api_->fmi2SetBoolean(c, &control, 1, &on), fmi2Error);
  EXPECT_TRUE(Logged("fixed parameter"));
  api_->fmi2FreeInstance(c);
}

TEST_F(Fmu, BadCallsReturnErrorsWithALoggerMessage) {
  // A wrong GUID: no instance, and the logger says why.
  EXPECT_EQ(Instantiate(fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}"), nullptr);
  EXPECT_TRUE(Logged("GUID")) << (g_messages.empty() ? "" : g_messages.back());
  g_messages.clear();
  EXPECT_EQ(api_->fmi2Instantiate("engine", fmi2CoSimulation, guid_->c_str(), "http://x/",
                                  &kCallbacks, fmi2False, fmi2False),
            nullptr);
  EXPECT_TRUE(Logged("not a file: URI"));
  EXPECT_EQ(api_->fmi2Instantiate("engine", fmi2CoSimulation, guid_->c_str(),
                                  ("file://" + *dir_ + "/nowhere").c_str(), &kCallbacks, fmi2False,
                                  fmi2False),
            nullptr);

  const auto vr = References(entries_->at("modelDescription.xml"));
  fmi2Component c = Instantiate(fmi2CoSimulation, *guid_);
  ASSERT_NE(c, nullptr);
  // A step before initialisation.
  g_messages.clear();
  EXPECT_EQ(api_->fmi2DoStep(c, 0.0, 1e-3, fmi2True), fmi2Error);
  EXPECT_TRUE(Logged("fmi2DoStep: not allowed in instantiated"));
  // A NaN input, an output set, a value reference that does not exist.
  g_messages.clear();
  EXPECT_EQ(SetReal(c, vr.at("speed_setpoint"), NAN), fmi2Error);
  EXPECT_TRUE(Logged("speed_setpoint: expected a finite number"));
  EXPECT_EQ(SetReal(c, vr.at("ambient_pressure"), -1.0), fmi2Error);
  EXPECT_EQ(SetReal(c, vr.at("brake_power"), 1.0), fmi2Error);
  EXPECT_TRUE(Logged("only inputs and parameters can be set"));
  EXPECT_EQ(SetReal(c, 100000, 1.0), fmi2Error);
  double v = 0.0;
  const fmi2ValueReference missing = 100000, pm = vr.at("manifold_pressure");
  EXPECT_EQ(api_->fmi2GetReal(c, &pm, 1, &v), fmi2Error);  // nothing to read before init
  EXPECT_TRUE(Logged("fmi2GetReal: not allowed in instantiated"));
  fmi2FMUstate state = nullptr;
  EXPECT_EQ(api_->fmi2GetFMUstate(c, &state), fmi2Error);
  // The refused calls left the instance usable.
  ASSERT_EQ(api_->fmi2EnterInitializationMode(c), fmi2OK);
  EXPECT_EQ(api_->fmi2GetReal(c, &missing, 1, &v), fmi2Error);
  EXPECT_TRUE(Logged("no Real variable has value reference 100000"));
  EXPECT_EQ(api_->fmi2Terminate(c), fmi2Error);  // not in initialization mode
  ASSERT_EQ(api_->fmi2ExitInitializationMode(c), fmi2OK);
  // A step too short for the stepper holds the state.
  const double before = Real(c, pm);
  EXPECT_EQ(api_->fmi2DoStep(c, 0.0, 1e-13, fmi2True), fmi2OK);
  EXPECT_EQ(Real(c, pm), before);
  EXPECT_EQ(api_->fmi2DoStep(c, 1e-13, 1e-13, fmi2True), fmi2OK);
  EXPECT_EQ(Real(c, pm), before);
  EXPECT_EQ(api_->fmi2DoStep(c, 2e-13, 1e-3 - 2e-13, fmi2True), fmi2OK);
  EXPECT_TRUE(std::isfinite(Real(c, pm)));
  // A step the model cannot take (an absurd tunable M_thr drives the state to inf) is
  // fmi2Discard, with the state left at the step's start; the run goes on after a fix.
  const double m_thr = Real(c, vr.at("throttle.M_thr"));
  const double at_start = Real(c, pm);
  ASSERT_EQ(SetReal(c, vr.at("throttle.M_thr"), 1e300), fmi2OK);
  EXPECT_EQ(api_->fmi2DoStep(c, 1e-3, 1e-3, fmi2True), fmi2Discard);
  EXPECT_EQ(Real(c, pm), at_start);
  ASSERT_EQ(SetReal(c, vr.at("throttle.M_thr"), m_thr), fmi2OK);
  EXPECT_EQ(api_->fmi2DoStep(c, 1e-3, 1e-3, fmi2True), fmi2OK);
  EXPECT_EQ(api_->fmi2DoStep(c, 1e-3, 1e-3, fmi2True), fmi2Error);  // the FMU is at 2 ms now
  EXPECT_EQ(api_->fmi2DoStep(c, 5.0, 1e-3, fmi2True), fmi2Error);  // not where the FMU is
  EXPECT_TRUE(Logged("the step starts at t = 5"));
  EXPECT_EQ(api_->fmi2DoStep(c, 2e-3, -1.0, fmi2True), fmi2Error);
  EXPECT_EQ(api_->fmi2DoStep(c, 2e-3, 1e-3, fmi2True), fmi2OK);
  EXPECT_EQ(api_->fmi2EnterInitializationMode(c), fmi2Error);  // out of turn
  // Model Exchange calls on a Co-Simulation instance.
  EXPECT_EQ(api_->fmi2SetTime(c, 1.0), fmi2Error);
  EXPECT_EQ(api_->fmi2DoStep(nullptr, 0.0, 1e-3, fmi2True), fmi2Error);
  api_->fmi2FreeInstance(c);
  api_->fmi2FreeInstance(nullptr);
}

// An engine named with markup, quotes and control characters: modelDescription.xml is still
// well-formed XML 1.0 (which cannot carry most control characters at all), and its
// description reads back with the markup as text and the control characters as \xNN.
TEST(FmuExport, DescriptionEscapesTheEngineName) {
  ParameterSet set = LoadParameterSet(kParams);
  set.engine.name = "<script>alert('x')</script> \"q\" & \x1b[2J\x01";
  const std::string xml =
      FmuModelDescription(set, FmuLayoutOf(set), "engine", "{guid}", "mvemcal test");
  EXPECT_EQ(xml.find("<script"), std::string::npos);
  EXPECT_EQ(xml.find('\x1b'), std::string::npos);
  EXPECT_EQ(xml.find('\x01'), std::string::npos);
  xmlDoc* doc = xmlReadMemory(xml.data(), static_cast<int>(xml.size()), "modelDescription.xml",
                              nullptr, XML_PARSE_NONET);
  ASSERT_NE(doc, nullptr) << "not well-formed XML";
  const std::string description = Attributes(xmlDocGetRootElement(doc))["description"];
  xmlFreeDoc(doc);
  EXPECT_NE(description.find("<script>alert('x')</script> \"q\" & \\x1b[2J\\x01"),
            std::string::npos)
      << description;
}

TEST(FmuExport, FuelFilmGivesLambdaActualAndAFilmState) {
  // The bundled set with Aquino's fuel film (its literature values) added: the FMU gets the
  // film's state and lambda_actual, which runs lean on a throttle tip-in (the film takes up
  // fuel as the manifold pressure rises) and returns to the injectors' lambda 1.
  const std::string dir = ::testing::TempDir() + "/fmu_film_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  nlohmann::json set = nlohmann::json::parse(ReadFile(kParams));
  nlohmann::json film = {{"form", "fuel_film.aquino"}, {"parameters", nlohmann::json::array()}};
  for (const auto& [name, value] : std::vector<std::pair<const char*, double>>{
           {"f1", 5e6}, {"f2", 0.0473}, {"f3", 46.0}, {"f4", -0.106}}) {
    film["parameters"].push_back({{"name", name}, {"value", value}});
  }
  set["slots"]["fuel_film"] = film;
  const std::string params = dir + "/film.json";
  std::ofstream(params) << set.dump();
  const FmuSummary summary = WriteFmu(params, "film_engine", MVEMCAL_FMU_BINARY, dir + "/f.fmu");
  EXPECT_EQ(summary.states, 5u);
  const auto entries = ReadZipEntries(dir + "/f.fmu");
  const auto vr = References(entries.at("modelDescription.xml"));
  ASSERT_TRUE(vr.count("lambda_actual"));
  ASSERT_TRUE(vr.count("der(fuel_film)"));
  void* so = dlopen(Unpack(entries, dir + "/unpacked", "film_engine").c_str(), RTLD_NOW);
  ASSERT_NE(so, nullptr) << dlerror();
  auto instantiate = reinterpret_cast<decltype(&fmi2Instantiate)>(dlsym(so, "fmi2Instantiate"));
  auto enter = reinterpret_cast<decltype(&fmi2EnterInitializationMode)>(
      dlsym(so, "fmi2EnterInitializationMode"));
  auto exit = reinterpret_cast<decltype(&fmi2ExitInitializationMode)>(
      dlsym(so, "fmi2ExitInitializationMode"));
  auto set_real = reinterpret_cast<decltype(&fmi2SetReal)>(dlsym(so, "fmi2SetReal"));
  auto get_real = reinterpret_cast<decltype(&fmi2GetReal)>(dlsym(so, "fmi2GetReal"));
  auto set_boolean = reinterpret_cast<decltype(&fmi2SetBoolean)>(dlsym(so, "fmi2SetBoolean"));
  auto do_step = reinterpret_cast<decltype(&fmi2DoStep)>(dlsym(so, "fmi2DoStep"));
  auto free_instance = reinterpret_cast<decltype(&fmi2FreeInstance)>(dlsym(so, "fmi2FreeInstance"));
  const nlohmann::json meta = nlohmann::json::parse(entries.at("resources/mvemcal-fmu.json"));
  fmi2Component c = instantiate(
      "film", fmi2CoSimulation, meta.at("guid").get<std::string>().c_str(),
      ("file://" + dir + "/unpacked/resources").c_str(), &kCallbacks, fmi2False, fmi2False);
  ASSERT_NE(c, nullptr) << (g_messages.empty() ? "" : g_messages.back());
  auto real = [&](const char* name) {
    double v = NAN;
    const fmi2ValueReference r = vr.at(name);
    EXPECT_EQ(get_real(c, &r, 1, &v), fmi2OK);
    return v;
  };
  auto set_input = [&](const char* name, double v) {
    const fmi2ValueReference r = vr.at(name);
    ASSERT_EQ(set_real(c, &r, 1, &v), fmi2OK);
  };
  ASSERT_EQ(enter(c), fmi2OK);
  const fmi2ValueReference control = 0;
  const fmi2Boolean off = fmi2False;
  ASSERT_EQ(set_boolean(c, &control, 1, &off), fmi2OK);
  set_input("throttle_angle", 12.0 * kDegToRad);
  ASSERT_EQ(exit(c), fmi2OK);
  EXPECT_NEAR(real("lambda_actual"), 1.0, 1e-3);  // the steady start
  set_input("throttle_angle", 30.0 * kDegToRad);  // the tip-in
  double leanest = 0.0;
  for (int k = 0; k < 30000; ++k) {
    ASSERT_EQ(do_step(c, 1e-3 * k, 1e-3, fmi2True), fmi2OK);
    leanest = std::max(leanest, real("lambda_actual"));
  }
  EXPECT_GT(leanest, 1.02);
  EXPECT_NEAR(real("lambda_actual"), 1.0, 0.01) << "after 30 s";
  free_instance(c);
  dlclose(so);
}

TEST(FmuExport, RefusesWhatItCannotWrite) {
  const std::string out = ::testing::TempDir() + "/refused.fmu";
  std::remove(out.c_str());
  EXPECT_NE(testing::ErrorOf<InputError>([&] {
              WriteFmu(kParams, "2engine", MVEMCAL_FMU_BINARY, out);
            }).find("is not a model identifier"),
            std::string::npos);
  EXPECT_NE(testing::ErrorOf<InputError>([&] {
              WriteFmu(kParams, "e", "/nonexistent.so", out);
            }).find("cannot open the FMU binary"),
            std::string::npos);
  EXPECT_FALSE(testing::FileExists(out));
  EXPECT_EQ(FmuIdentifierOf("Reference engine (2.0 l)"), "Reference_engine__2_0_l_");
  EXPECT_EQ(FmuIdentifierOf("4A-GE"), "mvem_4A_GE");
}

}  // namespace
}  // namespace mvemcal
