#pragma once
// `mvemcal export fmu`: the FMU file (a zip, written with libzip) of a parameter set:
//   modelDescription.xml                  the variables (export/fmu/fmu_description.h)
//   binaries/linux64/<identifier>.so      the model's shared library (fmi2_api.cc)
//   resources/parameters.json             the parameter set, byte for byte
//   resources/mvemcal-fmu.json            the GUID and the mvemcal version that wrote it
// The GUID is the SHA-256 of the identifier, the version and the parameter set's bytes, so
// the same export gives the same FMU and another set another GUID.

#include <map>
#include <string>

namespace mvemcal {

struct FmuSummary {
  std::string guid;
  size_t variables = 0;
  size_t states = 0;
};

// Writes the FMU to `out` (whole or not at all: libzip writes a temporary file and renames
// it). InputError naming the file for a parameter set the FMU cannot take, a model
// identifier that is no C identifier, or a binary or output that cannot be read or written.
FmuSummary WriteFmu(const std::string& params_path, const std::string& model_identifier,
                    const std::string& binary, const std::string& out);

// A model identifier from a name: letters, digits and '_', not starting with a digit.
std::string FmuIdentifierOf(const std::string& name);

// Every entry of a zip file by name (InputError naming the file when it is no zip).
std::map<std::string, std::string> ReadZipEntries(const std::string& path);

}  // namespace mvemcal
