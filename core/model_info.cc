#include "core/model_info.h"

#include <cctype>
#include <string>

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

std::optional<ModelFormat> FormatFromExtension(std::string_view path) {
  const size_t slash = path.find_last_of('/');
  const std::string_view name = slash == std::string_view::npos ? path : path.substr(slash + 1);
  const size_t dot = name.rfind('.');
  if (dot == std::string_view::npos || dot == 0) return std::nullopt;
  std::string ext(name.substr(dot + 1));
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == "step" || ext == "stp") return ModelFormat::kStep;
  if (ext == "iges" || ext == "igs") return ModelFormat::kIges;
  if (ext == "brep" || ext == "brp") return ModelFormat::kBrep;
  return std::nullopt;
}

std::string_view FormatExtension(ModelFormat f) {
  switch (f) {
    case ModelFormat::kStep: return ".step";
    case ModelFormat::kIges: return ".iges";
    case ModelFormat::kBrep: return ".brep";
  }
  return ".brep";
}

}  // namespace isodex
