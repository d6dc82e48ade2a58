#pragma once
// What describes a synthetic campaign beside its logs: engine.json, manifest.json (with the
// validation runs), truth.json and, for a whole campaign, README.md (the campaign, its logs
// and the truth's equations with their coefficients). Internal to data/synth.

#include <cstdint>
#include <string>
#include <vector>

#include "data/synth/reference_engine.h"
#include "data/synth/test_cell.h"

namespace mvemcal::synth {

void WriteDescription(const TruthModel& truth, uint64_t seed, CampaignParts parts,
                      const std::vector<std::string>& validation_files, const Writer& write);

}  // namespace mvemcal::synth
