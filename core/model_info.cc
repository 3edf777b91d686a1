#include "core/model_info.h"

namespace isodex {

std::string_view SurfaceTypeName(SurfaceType t) {
  switch (t) {
    case SurfaceType::kPlane: return "plane";
    case SurfaceType::kCylinder: return "cylinder";
    case SurfaceType::kCone: return "cone";
    case SurfaceType::kSphere: return "sphere";
    case SurfaceType::kTorus: return "torus";
    case SurfaceType::kBezier: return "bezier";
    case SurfaceType::kBSpline: return "bspline";
    case SurfaceType::kRevolution: return "revolution";
    case SurfaceType::kExtrusion: return "extrusion";
    case SurfaceType::kOffset: return "offset";
    case SurfaceType::kOther: return "other";
  }
  return "other";
}

std::string_view ModelFormatName(ModelFormat f) {
  switch (f) {
    case ModelFormat::kStep: return "step";
    case ModelFormat::kIges: return "iges";
    case ModelFormat::kBrep: return "brep";
  }
  return "brep";
}

}  // namespace isodex
