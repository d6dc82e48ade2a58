#pragma once
// What every log gets once its rows are read, from a CSV file or from columns: the row
// count checks, then the columns derived from others or defaulted from the engine.

#include <string>

#include "data/dynolog/dyno_log.h"

namespace mvemcal::dynolog {

// The throttle angle from a position, the fuel flow from the injection time (with the
// engine's injectors), and the engine's defaults for absent ambient and manifold temperature
// columns.
void AddDerivedColumns(const EngineSpec* engine, DynoLog* log);

// What every log must have once read: rows, at least min_rows, then its derived columns.
void FinishLog(const std::string& path, int header_line, const ReadOptions& options,
               DynoLog* log_out);

}  // namespace mvemcal::dynolog
