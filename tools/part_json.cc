#include "tools/part_json.h"

#include "tools/model_input.h"

namespace isodex::cli {

nlohmann::json PartSummaryJson(const PartSummary& s) {
  nlohmann::json j = {{"part_id", s.part_id},
                      {"status", std::string(PartStatusName(s.status))},
                      {"source_path", s.source_path},
                      {"sha256", s.sha256},
                      {"detector_version", s.detector_version},
                      {"indexed_at", s.indexed_at_unix}};
  if (s.status == PartStatus::kFailed) {
    j["error"] = s.error;
  } else {
    j["format"] = std::string(ModelFormatName(s.format));
    j["faces"] = s.face_count;
    j["area"] = s.area;
    j["diagonal"] = s.diagonal;
    j["bbox"] = BoxJson(s.bbox);
    j["symmetries"] = s.symmetry_count;
    j["groups"] = s.group_count;
    j["signatures"] = s.signature_count;
  }
  return j;
}

}  // namespace isodex::cli
