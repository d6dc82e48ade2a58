// Units and quantities with units ("45 kPa", "3.5 g/s"), in every dimension.
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"
#include "model/units/units.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string text = mvemcal::fuzz::Text(data + 1, size - 1);
  const auto dimension = static_cast<mvemcal::Dimension>(data[0] % (static_cast<int>(mvemcal::Dimension::kSpecificGasConstant) + 1));
  try {
    const mvemcal::Unit& unit = mvemcal::ParseUnit(text, dimension, "fuzz");
    unit.FromSi(unit.ToSi(1.0));
  } catch (const mvemcal::InputError&) {
  }
  try {
    mvemcal::ParseQuantity(text, dimension, "fuzz");
  } catch (const mvemcal::InputError&) {
  }
  return 0;
}
