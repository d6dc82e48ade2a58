// A DCM file (export/dcm.h's ReadDcm, the reader of what `mvemcal export dcm` writes): any
// bytes, read; and what it reads, written and read again (the writer refuses what a DCM
// cannot hold, the reader then takes all it wrote).
#include "export/dcm.h"
#include "fuzz/fuzz_input.h"
#include "model/common/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<mvemcal::DcmEntry> entries;
  try {
    entries = mvemcal::ReadDcm(mvemcal::fuzz::Text(data, size), "fuzz.dcm");
  } catch (const mvemcal::InputError&) {
    return 0;
  }
  std::string text;
  try {
    text = mvemcal::WriteDcm(entries, {mvemcal::fuzz::Text(data, size > 64 ? 64 : size)});
  } catch (const mvemcal::InputError&) {
    return 0;  // a name the writer does not take
  }
  // What the writer wrote the reader reads, entry for entry.
  if (mvemcal::ReadDcm(text, "rewritten.dcm").size() != entries.size()) std::abort();
  return 0;
}
