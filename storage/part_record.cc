#include "storage/part_record.h"

#include <algorithm>

namespace isodex {

std::string_view PartStatusName(PartStatus s) {
  switch (s) {
    case PartStatus::kIndexed:
      return "indexed";
    case PartStatus::kFailed:
      return "failed";
  }
  return "failed";
}

bool ParsePartStatus(std::string_view name, PartStatus* out) {
  if (name == "indexed") {
    *out = PartStatus::kIndexed;
    return true;
  }
  if (name == "failed") {
    *out = PartStatus::kFailed;
    return true;
  }
  return false;
}

std::vector<FaceSignatures> SignaturesFromNet(const SampleNet& net) {
  std::vector<FaceSignatures> faces;
  // Points are stored face by face, but do not rely on it: group by face.
  std::vector<int32_t> slot_of_face;
  for (const SamplePoint& p : net.points) {
    if (p.face < 0) continue;
    if (static_cast<size_t>(p.face) >= slot_of_face.size())
      slot_of_face.resize(p.face + 1, -1);
    int32_t& slot = slot_of_face[p.face];
    if (slot < 0) {
      slot = static_cast<int32_t>(faces.size());
      faces.push_back({p.face, {}});
    }
    StoredSignature s;
    s.position = p.position.cast<float>();
    s.normal = p.normal.cast<float>();
    s.t1 = p.t1.cast<float>();
    s.k1 = static_cast<float>(p.k1);
    s.k2 = static_cast<float>(p.k2);
    s.umbilic = p.umbilic;
    s.oriented = p.oriented;
    faces[slot].points.push_back(s);
  }
  std::sort(faces.begin(), faces.end(),
            [](const FaceSignatures& a, const FaceSignatures& b) {
              return a.face < b.face;
            });
  return faces;
}

PartSummary SummaryOf(const PartRecord& r) {
  PartSummary s;
  s.part_id = r.part_id;
  s.source_path = r.source_path;
  s.sha256 = r.sha256;
  s.detector_version = r.detector_version;
  s.status = r.status;
  s.error = r.error;
  s.indexed_at_unix = r.indexed_at_unix;
  s.format = r.model.format;
  s.source_unit = r.model.source_unit;
  s.unit_to_mm = r.model.unit_to_mm;
  s.bbox = r.model.bbox;
  s.diagonal = r.model.diagonal;
  s.area = r.model.area;
  s.face_count = static_cast<int32_t>(r.model.faces.size());
  s.symmetry_count = static_cast<int32_t>(r.detection.symmetries.size());
  s.group_count = static_cast<int32_t>(r.detection.groups.size());
  for (const FaceSignatures& f : r.signatures) s.signature_count += f.points.size();
  return s;
}

}  // namespace isodex
