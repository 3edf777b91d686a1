// The isodex.detect/1 JSON of a detection (the contract of `isodex detect`,
// `isodex show` and the stored detections).
#ifndef ISODEX_TOOLS_DETECTION_JSON_H_
#define ISODEX_TOOLS_DETECTION_JSON_H_

#include <nlohmann/json.hpp>

#include "core/detection.h"
#include "core/model_info.h"

namespace isodex::cli {

// `with_timings` false writes every timing as 0, so that two runs with the
// same seed give byte-identical JSON.
nlohmann::json DetectionJson(const ModelInfo& info, const Detection& detection,
                             bool with_timings = true);

// 3 rows of [r0, r1, r2, t].
nlohmann::json MatrixJson(const RigidTransform& t);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_DETECTION_JSON_H_
