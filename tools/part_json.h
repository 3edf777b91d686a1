// The JSON of a stored part's summary (`isodex parts --json`, `isodex
// query part/parts`).
#ifndef ISODEX_TOOLS_PART_JSON_H_
#define ISODEX_TOOLS_PART_JSON_H_

#include <nlohmann/json.hpp>

#include "storage/part_record.h"

namespace isodex::cli {

nlohmann::json PartSummaryJson(const PartSummary& s);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_PART_JSON_H_
