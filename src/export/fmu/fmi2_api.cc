// The FMI 2.0 C API over FmuModel (export/fmu/fmu_model.h): the shared library an FMU's
// binaries/linux64/<model identifier>.so is. Model Exchange and Co-Simulation, no events,
// no FMU state, no directional derivatives (modelDescription.xml says so). Every call checks
// the instance's state against the standard's state machine and its arguments, and reports
// what it refuses through the importer's logger with fmi2Error; no exception leaves a call.
// The parameter set comes from resources/parameters.json and the GUID from
// resources/mvemcal-fmu.json, both written by `mvemcal export fmu`.

#include <fmt/format.h>

#include <cstring>
#include <exception>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "export/fmu/fmi2.h"
#include "export/fmu/fmu_model.h"
#include "model/params/parameter_set.h"

namespace {

using mvemcal::FmuError;
using mvemcal::FmuModel;

enum class Phase {
  kInstantiated,
  kInitialising,
  kEvent,
  kContinuous,
  kStepComplete,
  kTerminated,
  kError
};

struct Instance {
  std::string name;
  fmi2Type type = fmi2CoSimulation;
  fmi2CallbackLogger logger = nullptr;
  fmi2ComponentEnvironment environment = nullptr;
  bool logging = false;
  Phase phase = Phase::kInstantiated;
  mvemcal::ParameterSet set;  // as read from resources/ (fmi2Reset starts over from it)
  std::unique_ptr<FmuModel> model;
  double start_time = 0.0;
  double last_successful_time = 0.0;

  void Log(fmi2Status status, const char* category, const std::string& message) const noexcept {
    if (logger == nullptr) return;
    if (status == fmi2OK && !logging) return;
    logger(environment, name.c_str(), status, category, "%s", message.c_str());
  }
  fmi2Status Fail(const char* function, const char* what) noexcept {
    try {
      Log(fmi2Error, "logStatusError", fmt::format("{}: {}", function, what));
    } catch (...) {
    }
    phase = Phase::kError;
    return fmi2Error;
  }
  // A call the importer made out of turn or with bad arguments: refused, the instance goes on.
  fmi2Status Refuse(const char* function, const char* why, fmi2Status status = fmi2Error) noexcept {
    try {
      Log(status, status == fmi2Error ? "logStatusError" : "logStatusDiscard",
          fmt::format("{}: {}", function, why));
    } catch (...) {
    }
    return status;
  }
};

const char* PhaseName(Phase p) {
  switch (p) {
    case Phase::kInstantiated:
      return "instantiated";
    case Phase::kInitialising:
      return "initialization mode";
    case Phase::kEvent:
      return "event mode";
    case Phase::kContinuous:
      return "continuous-time mode";
    case Phase::kStepComplete:
      return "step complete";
    case Phase::kTerminated:
      return "terminated";
    case Phase::kError:
      return "error (fmi2Reset, fmi2FreeInstance and the fmi2Get functions remain)";
  }
  return "?";
}

// Runs `body` for instance `c` when it is in one of `allowed`, turning exceptions into a
// status with a logger message: a refused call (FmuError) is fmi2Error and the instance goes
// on; a step the stepper could not finish is fmi2Discard; anything else puts the instance in
// the error state.
template <typename Body>
fmi2Status Guarded(fmi2Component c, const char* function, std::initializer_list<Phase> allowed,
                   Body&& body) {
  if (c == nullptr) return fmi2Error;
  Instance& in = *static_cast<Instance*>(c);
  bool ok = false;
  for (Phase p : allowed) ok = ok || in.phase == p;
  try {
    if (!ok) throw FmuError(fmt::format("not allowed in {}", PhaseName(in.phase)));
    return body(in);
  } catch (const mvemcal::FmuStepFailed& e) {
    return in.Refuse(function, e.what(), fmi2Discard);  // the state stays at the step's start
  } catch (const FmuError& e) {
    return in.Refuse(function, e.what());
  } catch (const std::exception& e) {
    return in.Fail(function, e.what());
  } catch (...) {
    return in.Fail(function, "an unknown error");
  }
}

// The phases the standard's state tables allow a call in: every live one; those where values
// can be read (not Instantiated; Error too, for debugging); those after initialisation.
constexpr std::initializer_list<Phase> kAnyLive = {Phase::kInstantiated, Phase::kInitialising,
                                                   Phase::kEvent,        Phase::kContinuous,
                                                   Phase::kStepComplete, Phase::kTerminated};
constexpr std::initializer_list<Phase> kReadable = {Phase::kInitialising, Phase::kEvent,
                                                    Phase::kContinuous,   Phase::kStepComplete,
                                                    Phase::kTerminated,   Phase::kError};
constexpr std::initializer_list<Phase> kRunning = {Phase::kEvent, Phase::kContinuous,
                                                   Phase::kStepComplete};

// file:///a/b, file://localhost/a/b or file:/a/b, percent-decoded; "" for anything else.
std::string PathOfUri(const std::string& uri) {
  std::string rest;
  if (uri.rfind("file://localhost/", 0) == 0) {
    rest = uri.substr(16);
  } else if (uri.rfind("file:///", 0) == 0) {
    rest = uri.substr(7);
  } else if (uri.rfind("file://", 0) == 0) {
    return "";  // another host's file
  } else if (uri.rfind("file:/", 0) == 0) {
    rest = uri.substr(5);
  } else {
    return "";
  }
  std::string out;
  for (size_t i = 0; i < rest.size(); ++i) {
    if (rest[i] == '%' && i + 2 < rest.size()) {
      const std::string hex = rest.substr(i + 1, 2);
      char* end = nullptr;
      const long v = std::strtol(hex.c_str(), &end, 16);
      if (end == hex.c_str() + 2) {
        out += static_cast<char>(v);
        i += 2;
        continue;
      }
    }
    out += rest[i];
  }
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  return out;
}

}  // namespace

extern "C" {

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t, const fmi2String[]) {
  if (c == nullptr) return fmi2Error;
  static_cast<Instance*>(c)->logging = loggingOn != fmi2False;
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions* functions, fmi2Boolean,
                              fmi2Boolean loggingOn) {
  std::unique_ptr<Instance> in;
  try {
    in = std::make_unique<Instance>();
    in->name = instanceName != nullptr ? instanceName : "";
    in->type = fmuType;
    if (functions != nullptr) {
      in->logger = functions->logger;
      in->environment = functions->componentEnvironment;
    }
    in->logging = loggingOn != fmi2False;
    if (instanceName == nullptr || *instanceName == '\0') {
      throw FmuError("the instance name is empty");
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
      throw FmuError(fmt::format("unknown FMU type {}", static_cast<int>(fmuType)));
    }
    const std::string dir = PathOfUri(fmuResourceLocation != nullptr ? fmuResourceLocation : "");
    if (dir.empty()) {
      throw FmuError(fmt::format("the resource location '{}' is not a file: URI",
                                 fmuResourceLocation != nullptr ? fmuResourceLocation : ""));
    }
    std::ifstream meta(dir + "/mvemcal-fmu.json");
    if (!meta) throw FmuError(fmt::format("cannot read {}/mvemcal-fmu.json", dir));
    const nlohmann::json m = nlohmann::json::parse(meta, nullptr, /*allow_exceptions=*/false);
    if (!m.is_object() || !m.contains("guid") || !m["guid"].is_string()) {
      throw FmuError(fmt::format("{}/mvemcal-fmu.json has no guid", dir));
    }
    const std::string guid = m["guid"].get<std::string>();
    if (fmuGUID == nullptr || guid != fmuGUID) {
      throw FmuError(fmt::format(
          "the GUID {} is not this FMU's ({}): the modelDescription.xml and the binary's "
          "resources come from different exports",
          fmuGUID != nullptr ? fmuGUID : "(null)", guid));
    }
    in->set = mvemcal::LoadParameterSet(dir + "/parameters.json");
    in->model = std::make_unique<FmuModel>(in->set);
  } catch (const std::exception& e) {
    if (in) in->Refuse("fmi2Instantiate", e.what());
    return nullptr;
  } catch (...) {
    return nullptr;
  }
  in->Log(fmi2OK, "logAll", "instantiated");
  return in.release();
}

void fmi2FreeInstance(fmi2Component c) { delete static_cast<Instance*>(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean, fmi2Real) {
  return Guarded(c, "fmi2SetupExperiment", {Phase::kInstantiated}, [&](Instance& in) {
    if (toleranceDefined != fmi2False) {
      if (!(tolerance > 0.0 && tolerance < 0.1)) {
        throw FmuError(fmt::format("tolerance: expected a number in (0, 0.1), got {}", tolerance));
      }
      in.model->SetTolerance(tolerance);
    }
    in.model->SetTime(startTime);
    in.start_time = startTime;
    in.last_successful_time = startTime;
    return fmi2OK;
  });
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  return Guarded(c, "fmi2EnterInitializationMode", {Phase::kInstantiated}, [](Instance& in) {
    in.model->BeginInitialisation();
    in.phase = Phase::kInitialising;
    return fmi2OK;
  });
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return Guarded(c, "fmi2ExitInitializationMode", {Phase::kInitialising}, [](Instance& in) {
    const std::string warning = in.model->EndInitialisation();
    in.phase = in.type == fmi2ModelExchange ? Phase::kEvent : Phase::kStepComplete;
    if (!warning.empty()) {
      in.Log(fmi2Warning, "logStatusWarning", warning);
      return fmi2Warning;
    }
    return fmi2OK;
  });
}

fmi2Status fmi2Terminate(fmi2Component c) {
  return Guarded(c, "fmi2Terminate", kRunning, [](Instance& in) {
    in.phase = Phase::kTerminated;
    return fmi2OK;
  });
}

fmi2Status fmi2Reset(fmi2Component c) {
  if (c == nullptr) return fmi2Error;
  Instance& in = *static_cast<Instance*>(c);
  try {
    in.model = std::make_unique<FmuModel>(in.set);
    in.start_time = 0.0;
    in.last_successful_time = 0.0;
    in.phase = Phase::kInstantiated;
    return fmi2OK;
  } catch (const std::exception& e) {
    return in.Fail("fmi2Reset", e.what());
  } catch (...) {
    return in.Fail("fmi2Reset", "an unknown error");
  }
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
  return Guarded(c, "fmi2GetReal", kReadable, [&](Instance& in) {
    if (nvr > 0 && (vr == nullptr || value == nullptr)) throw FmuError("null array");
    for (size_t i = 0; i < nvr; ++i) value[i] = in.model->GetReal(vr[i]);
    return fmi2OK;
  });
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference[], size_t nvr, fmi2Integer[]) {
  return Guarded(c, "fmi2GetInteger", kReadable, [&](Instance&) {
    if (nvr > 0) throw FmuError("the FMU has no Integer variables");
    return fmi2OK;
  });
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
  return Guarded(c, "fmi2GetBoolean", kReadable, [&](Instance& in) {
    if (nvr > 0 && (vr == nullptr || value == nullptr)) throw FmuError("null array");
    for (size_t i = 0; i < nvr; ++i) value[i] = in.model->GetBoolean(vr[i]) ? fmi2True : fmi2False;
    return fmi2OK;
  });
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], size_t nvr, fmi2String[]) {
  return Guarded(c, "fmi2GetString", kReadable, [&](Instance&) {
    if (nvr > 0) throw FmuError("the FMU has no String variables");
    return fmi2OK;
  });
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
  return Guarded(c, "fmi2SetReal",
                 {Phase::kInstantiated, Phase::kInitialising, Phase::kEvent, Phase::kContinuous,
                  Phase::kStepComplete},
                 [&](Instance& in) {
                   if (nvr > 0 && (vr == nullptr || value == nullptr)) {
                     throw FmuError("null array");
                   }
                   const bool init =
                       in.phase == Phase::kInstantiated || in.phase == Phase::kInitialising;
                   const bool parameters = in.phase != Phase::kContinuous;
                   for (size_t i = 0; i < nvr; ++i) {
                     in.model->SetReal(vr[i], value[i], init, parameters);
                   }
                   return fmi2OK;
                 });
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference[], size_t nvr,
                          const fmi2Integer[]) {
  return Guarded(c, "fmi2SetInteger", kAnyLive, [&](Instance&) {
    if (nvr > 0) throw FmuError("the FMU has no Integer variables");
    return fmi2OK;
  });
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
  return Guarded(c, "fmi2SetBoolean",
                 {Phase::kInstantiated, Phase::kInitialising, Phase::kEvent, Phase::kContinuous,
                  Phase::kStepComplete},
                 [&](Instance& in) {
                   if (nvr > 0 && (vr == nullptr || value == nullptr)) {
                     throw FmuError("null array");
                   }
                   const bool init =
                       in.phase == Phase::kInstantiated || in.phase == Phase::kInitialising;
                   for (size_t i = 0; i < nvr; ++i) {
                     in.model->SetBoolean(vr[i], value[i] != fmi2False, init);
                   }
                   return fmi2OK;
                 });
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], size_t nvr,
                         const fmi2String[]) {
  return Guarded(c, "fmi2SetString", kAnyLive, [&](Instance&) {
    if (nvr > 0) throw FmuError("the FMU has no String variables");
    return fmi2OK;
  });
}

#define MVEMCAL_FMI2_UNSUPPORTED(call, what)                          \
  return Guarded(c, call, kAnyLive, [](Instance&) -> fmi2Status {     \
    throw FmuError(what " (modelDescription.xml declares it false)"); \
  })

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate*) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2GetFMUstate", "the FMU cannot get and set its state");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2SetFMUstate", "the FMU cannot get and set its state");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate*) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2FreeFMUstate", "the FMU cannot get and set its state");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, size_t*) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2SerializedFMUstateSize", "the FMU cannot serialize its state");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[], size_t) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2SerializeFMUstate", "the FMU cannot serialize its state");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], size_t, fmi2FMUstate*) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2DeSerializeFMUstate", "the FMU cannot serialize its state");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], size_t,
                                        const fmi2ValueReference[], size_t, const fmi2Real[],
                                        fmi2Real[]) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2GetDirectionalDerivative",
                           "the FMU provides no directional derivatives");
}

// Model Exchange.

fmi2Status fmi2EnterEventMode(fmi2Component c) {
  return Guarded(c, "fmi2EnterEventMode", {Phase::kEvent, Phase::kContinuous}, [](Instance& in) {
    if (in.type != fmi2ModelExchange) throw FmuError("a Co-Simulation instance has no events");
    in.phase = Phase::kEvent;
    return fmi2OK;
  });
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* info) {
  return Guarded(c, "fmi2NewDiscreteStates", {Phase::kEvent}, [&](Instance&) {
    if (info == nullptr) throw FmuError("null eventInfo");
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
  });
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
  return Guarded(c, "fmi2EnterContinuousTimeMode", {Phase::kEvent}, [](Instance& in) {
    in.phase = Phase::kContinuous;
    return fmi2OK;
  });
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean, fmi2Boolean* enterEventMode,
                                       fmi2Boolean* terminateSimulation) {
  return Guarded(c, "fmi2CompletedIntegratorStep", {Phase::kContinuous}, [&](Instance&) {
    if (enterEventMode != nullptr) *enterEventMode = fmi2False;
    if (terminateSimulation != nullptr) *terminateSimulation = fmi2False;
    return fmi2OK;
  });
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
  return Guarded(c, "fmi2SetTime", {Phase::kEvent, Phase::kContinuous}, [&](Instance& in) {
    if (in.type != fmi2ModelExchange) throw FmuError("a Co-Simulation instance steps its own time");
    in.model->SetTime(time);
    return fmi2OK;
  });
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
  return Guarded(c, "fmi2SetContinuousStates", {Phase::kContinuous}, [&](Instance& in) {
    if (nx != in.model->state_count() || x == nullptr) {
      throw FmuError(fmt::format("expected {} states, got {}", in.model->state_count(), nx));
    }
    in.model->SetStates(x);
    return fmi2OK;
  });
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
  return Guarded(
      c, "fmi2GetDerivatives",
      {Phase::kInitialising, Phase::kEvent, Phase::kContinuous, Phase::kTerminated, Phase::kError},
      [&](Instance& in) {
        if (in.type != fmi2ModelExchange)
          throw FmuError("a Co-Simulation instance has no derivatives");
        if (nx != in.model->state_count() || derivatives == nullptr) {
          throw FmuError(fmt::format("expected {} states, got {}", in.model->state_count(), nx));
        }
        in.model->GetDerivatives(derivatives);
        return fmi2OK;
      });
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real[], size_t ni) {
  return Guarded(c, "fmi2GetEventIndicators", kReadable, [&](Instance&) {
    if (ni != 0) throw FmuError(fmt::format("the FMU has no event indicators, asked for {}", ni));
    return fmi2OK;
  });
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
  return Guarded(c, "fmi2GetContinuousStates", kReadable, [&](Instance& in) {
    if (in.type != fmi2ModelExchange)
      throw FmuError("a Co-Simulation instance has no states to get");
    if (nx != in.model->state_count() || x == nullptr) {
      throw FmuError(fmt::format("expected {} states, got {}", in.model->state_count(), nx));
    }
    in.model->GetStates(x);
    return fmi2OK;
  });
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
  return Guarded(
      c, "fmi2GetNominalsOfContinuousStates",
      {Phase::kInstantiated, Phase::kInitialising, Phase::kEvent, Phase::kContinuous,
       Phase::kTerminated, Phase::kError},
      [&](Instance& in) {
        if (nx != in.model->state_count() || x_nominal == nullptr) {
          throw FmuError(fmt::format("expected {} states, got {}", in.model->state_count(), nx));
        }
        in.model->GetNominals(x_nominal);
        return fmi2OK;
      });
}

// Co-Simulation.

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t,
                                       const fmi2Integer[], const fmi2Real[]) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2SetRealInputDerivatives", "the FMU cannot interpolate inputs");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t,
                                        const fmi2Integer[], fmi2Real[]) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2GetRealOutputDerivatives",
                           "the FMU gives no output derivatives (maxOutputDerivativeOrder 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean) {
  return Guarded(c, "fmi2DoStep", {Phase::kStepComplete}, [&](Instance& in) {
    if (in.type != fmi2CoSimulation) throw FmuError("a Model Exchange instance does not step");
    in.model->DoStep(currentCommunicationPoint, communicationStepSize);
    in.last_successful_time = in.model->time();
    return fmi2OK;
  });
}

fmi2Status fmi2CancelStep(fmi2Component c) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2CancelStep", "the FMU steps synchronously");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind, fmi2Status*) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2GetStatus", "the FMU steps synchronously (no pending status)");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  return Guarded(c, "fmi2GetRealStatus", kReadable, [&](Instance& in) {
    if (s != fmi2LastSuccessfulTime || value == nullptr) {
      throw FmuError("only fmi2LastSuccessfulTime is a Real status");
    }
    *value = in.last_successful_time;
    return fmi2OK;
  });
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind, fmi2Integer*) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2GetIntegerStatus", "the FMU has no Integer status");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  return Guarded(c, "fmi2GetBooleanStatus", kReadable, [&](Instance&) {
    if (s != fmi2Terminated || value == nullptr) {
      throw FmuError("only fmi2Terminated is a Boolean status");
    }
    *value = fmi2False;
    return fmi2OK;
  });
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind, fmi2String*) {
  MVEMCAL_FMI2_UNSUPPORTED("fmi2GetStringStatus", "the FMU has no String status");
}

}  // extern "C"
