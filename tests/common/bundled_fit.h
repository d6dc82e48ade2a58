#pragma once
// The bundled campaign (datasets/reference-engine) and its `fit all`, computed once per test
// process and shared by every test of the binary that needs them: a test costs its own
// assertions, not a refit. ctest runs the binaries that use them as one process each
// (tests/CMakeLists.txt: mvemcal_test_whole), as scripts/asan-tests does every binary.

#include <string>

#include "data/dynolog/campaign.h"
#include "data/dynolog/dataset.h"
#include "fitters/slots/fit_all.h"
#include "model/params/parameter_set.h"

namespace mvemcal::testing {

inline const std::string& BundledDatasetDir() {
  static const std::string dir =
      std::string(MVEMCAL_TEST_DATA_DIR) + "/../datasets/reference-engine";
  return dir;
}

inline const Dataset& BundledDataset() {
  static const Dataset d = LoadDataset(BundledDatasetDir());
  return d;
}

// Its logs' steady points (default steady-state options).
inline const Campaign& BundledCampaign() {
  static const Campaign c = BuildCampaign(BundledDataset());
  return c;
}

// `mvemcal fit all` of the bundled campaign.
inline const ParameterSet& BundledFitAll() {
  static const ParameterSet set = FitAll(BundledCampaign()).parameter_set;
  return set;
}

}  // namespace mvemcal::testing
