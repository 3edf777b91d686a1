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
    faces[slot].points.push_back(s);
  }
  std::sort(faces.begin(), faces.end(),
            [](const FaceSignatures& a, const FaceSignatures& b) {
              return a.face < b.face;
            });
  return faces;
}

}  // namespace isodex
