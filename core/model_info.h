// What a read B-rep model is, as plain values: faces with their surface
// types, areas and boxes, face adjacency, size. Filled by core/occt.
#ifndef ISODEX_CORE_MODEL_INFO_H_
#define ISODEX_CORE_MODEL_INFO_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/geometry.h"

namespace isodex {

// Persistent values: do not renumber.
enum class SurfaceType : int {
  kPlane = 0,
  kCylinder = 1,
  kCone = 2,
  kSphere = 3,
  kTorus = 4,
  kBezier = 5,
  kBSpline = 6,
  kRevolution = 7,
  kExtrusion = 8,
  kOffset = 9,
  kOther = 10,
};
inline constexpr int kSurfaceTypeCount = 11;

// "plane", "cylinder", "cone", "sphere", "torus", "bezier", "bspline",
// "revolution", "extrusion", "offset", "other".
std::string_view SurfaceTypeName(SurfaceType t);

// Persistent values: do not renumber.
enum class ModelFormat : int { kStep = 0, kIges = 1, kBrep = 2 };
// "step", "iges", "brep".
std::string_view ModelFormatName(ModelFormat f);
// The one table of model file extensions, case-insensitive: .step/.stp,
// .iges/.igs, .brep/.brp. nullopt for any other extension, for none, and
// for a name that is only an extension (".step").
std::optional<ModelFormat> FormatFromExtension(std::string_view path);
// The extension isodex writes for a format: ".step", ".iges", ".brep".
std::string_view FormatExtension(ModelFormat f);

struct FaceInfo {
  int32_t index = 0;         // 0-based, TopExp::MapShapes(shape, FACE) order
  SurfaceType surface = SurfaceType::kOther;
  bool reversed = false;     // the normal is -(Su x Sv): TopAbs_REVERSED, or
                             // a face of a closed shell turned inside out
  // The face is part of a closed, consistently oriented shell: its normal
  // points out of the solid (issue 14, item 3). Otherwise (a sheet, an
  // IGES trimmed surface, a shell with a face the wrong way) the normal's
  // sign is arbitrary and detection treats it as either.
  bool oriented = false;
  double area = 0.0;         // mm^2
  Box3 bbox;                 // mm

  // Continuous invariance (issue 9; our extension, docs/method.md section
  // 10). Found from the exact B-rep at read time; not stored.
  //
  // The underlying surface is one of revolution about the line
  // (axis_point, axis_direction): cylinder, cone, sphere, torus, surface
  // of revolution. The trimmed face need not be.
  bool revolution_surface = false;
  // The face itself is mapped onto itself by every rotation about the
  // axis: its edges are circles about the axis (or arcs), degenerate
  // edges, seams, and meridian edges shared with faces on a surface of
  // revolution about the same axis (a cylinder split in two halves counts
  // with its other half). Planar discs and annuli bounded by circles about
  // one axis along their normal count too.
  bool revolution_face = false;
  Vec3 axis_point = Vec3::Zero();       // revolution_surface or revolution_face
  Vec3 axis_direction = Vec3::UnitZ();  // unit
  // The underlying surface is invariant under translation along
  // extrusion_direction (unit): cylinder (its axis), linear extrusion.
  bool extrusion_surface = false;
  Vec3 extrusion_direction = Vec3::UnitZ();
  // Unit directions d along which the face is a prism face: every edge is
  // a straight line along d or a curve in a plane normal to d, so a small
  // translation along d maps the face onto itself up to its two ends
  // (cylinders and extrusions along their direction, rectangles of planes
  // along their sides).
  std::vector<Vec3> prism_directions;
};

struct ModelInfo {
  std::string path;          // as given; empty for a model built in memory
  ModelFormat format = ModelFormat::kBrep;
  std::string source_unit;   // length unit declared by the file ("mm", "inch"..)
  double unit_to_mm = 1.0;   // factor applied to the file's lengths
  std::vector<FaceInfo> faces;
  // Unordered pairs of distinct faces that share at least one edge, sorted.
  std::vector<std::pair<int32_t, int32_t>> adjacency;
  Box3 bbox;                 // mm
  double diagonal = 0.0;     // bbox diagonal, mm
  double area = 0.0;         // total face area, mm^2
  Vec3 centroid = Vec3::Zero();  // area-weighted centroid of the faces
};

}  // namespace isodex

#endif  // ISODEX_CORE_MODEL_INFO_H_
