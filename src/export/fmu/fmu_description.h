#pragma once
// modelDescription.xml of the FMU of a parameter set (export/fmu/fmu_archive.h packs it): its
// variables as FmuLayoutOf lays them out (export/fmu/fmu_model.h), their units, and the model
// structure. Written by the export library; the FMU's shared library does not carry it.

#include <string>

#include "export/fmu/fmu_model.h"
#include "model/params/parameter_set.h"

namespace mvemcal {

// modelDescription.xml for Model Exchange and Co-Simulation, both with model identifier
// `model_identifier` (a C identifier: the binary's name).
std::string FmuModelDescription(const ParameterSet& set, const FmuLayout& layout,
                                const std::string& model_identifier, const std::string& guid,
                                const std::string& generation_tool);

}  // namespace mvemcal
