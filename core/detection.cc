#include "core/detection.h"

namespace isodex {

std::string_view GroupTypeName(GroupType t) {
  switch (t) {
    case GroupType::kMirror:
      return "mirror";
    case GroupType::kCyclic:
      return "cyclic";
    case GroupType::kDihedral:
      return "dihedral";
    case GroupType::kLinearPattern:
      return "linear_pattern";
    case GroupType::kRevolution:
      return "revolution";
    case GroupType::kExtrusion:
      return "extrusion";
  }
  return "unknown";
}

}  // namespace isodex
