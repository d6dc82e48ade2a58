// A parameter set (`simulate --params`): read, then built into the simulator's model, which
// parses the expr{...} forms and checks every slot's values against its form.
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"
#include "model/params/parameter_set.h"
#include "sim/mvem.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = mvemcal::fuzz::InputFile(data, size, ".json");
  try {
    const mvemcal::ParameterSet set = mvemcal::LoadParameterSet(path);
    mvemcal::Mvem::FromParameterSet(set);
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
