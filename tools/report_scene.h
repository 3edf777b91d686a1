// What the pictures of a detection show (isodex report, export, render),
// as plain values: a colour per face, a pair of colours per symmetry, and
// the geometry of the symmetry elements (mirror-plane quads, rotation axes
// with their order, translation arrows), computed from the model's box and
// the tessellated faces. Shared by the HTML report and the glTF export.
#ifndef ISODEX_TOOLS_REPORT_SCENE_H_
#define ISODEX_TOOLS_REPORT_SCENE_H_

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/detection.h"
#include "core/model_info.h"
#include "core/occt/tessellation.h"

namespace isodex::cli {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  std::string Hex() const;  // "#rrggbb"
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

// Faces in no patch.
inline constexpr Rgb kNeutralColor{0xb4, 0xb4, 0xb4};

struct SceneElement {
  enum class Kind { kPlane, kAxis, kArrow };
  Kind kind = Kind::kAxis;
  std::array<Vec3, 4> corners{};  // kPlane: the quad, in order
  Vec3 from = Vec3::Zero();       // kAxis: one end; kArrow: the tail
  Vec3 to = Vec3::Zero();         // kAxis: the other end; kArrow: the head
  std::string label;              // kAxis: the order ("C4 90°") or angle
};

struct SymmetryVisual {
  int32_t id = 0;
  // The faces of the two sides of the symmetry. A face only in patch_a is
  // on side a, one only in patch_b on side b. A face in both patches (a
  // symmetry of the whole model maps it onto another face of itself) goes
  // to side a, and the face its centroid maps to to side b; a face mapped
  // onto itself (cut by a mirror plane, centred on an axis) is in "both".
  std::vector<int32_t> faces_a, faces_b, faces_both;
  Rgb color_a, color_b, color_both;
  Vec3 centroid_a = Vec3::Zero(), centroid_b = Vec3::Zero();  // of the patches' triangles
  std::string label;  // "reflection", "rotation C4 (90°)", ...
  std::vector<SceneElement> elements;
};

struct GroupVisual {
  int32_t index = 0;  // in Detection::groups
  std::string label;  // "cyclic C4", "linear pattern x5", ...
  std::vector<SceneElement> elements;
};

struct ReportScene {
  // The overview colouring: each face takes the colour of its side in the
  // first symmetry (by decreasing coverage, then id) whose patches hold it;
  // faces in no patch are kNeutralColor.
  std::vector<Rgb> face_colors;
  std::vector<int32_t> face_symmetry;  // the symmetry that coloured the face, or -1
  std::vector<SymmetryVisual> symmetries;  // by id
  std::vector<GroupVisual> groups;         // by index
  // Shown before anything is selected: the elements of every group and of
  // the ungrouped symmetries covering at least kOverviewCoverage of the
  // model (at most kOverviewSymmetries, by coverage).
  std::vector<int32_t> overview_symmetries;
  // The distinct colours of face_colors, in first-face order.
  std::vector<Rgb> declared_colors;
};
inline constexpr int kOverviewSymmetries = 6;
inline constexpr double kOverviewCoverage = 0.25;

// The colour pair of symmetry `id` (a fixed palette, repeating).
void SymmetryColors(int32_t id, Rgb* a, Rgb* b, Rgb* both);

ReportScene BuildScene(const ModelInfo& info, const Detection& detection, const ModelMesh& mesh);

// The JSON the HTML report's script reads: colours, element geometry,
// labels (no mesh: see MeshJson).
nlohmann::json SceneJson(const ReportScene& scene);
// The mesh as base64 little-endian arrays: "positions" (float32 xyz, mm),
// "normals" (int8 xyz, x127), "indices" (uint32), and "faces": per face
// [first vertex, vertex count, first index, index count].
nlohmann::json MeshJson(const ModelMesh& mesh);

std::string Base64(const void* data, size_t size);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_REPORT_SCENE_H_
