// What the pictures of a detection show (isodex report, export, render),
// as plain values: a colour per face, a pair of colours per symmetry, the
// geometry of the symmetry elements (tools/scene_elements.h: mirror planes
// cut to the part's box, rotation axes with their order, translation
// arrows) and the overview (tools/report_overview.h: the whole part's
// point group first, then the symmetries and groups covering most of the
// part). Shared by the HTML report and the glTF export.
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
#include "tools/report_overview.h"
#include "tools/scene_elements.h"

namespace isodex::cli {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  std::string Hex() const;  // "#rrggbb"
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

// Faces in no patch.
inline constexpr Rgb kNeutralColor{0xb4, 0xb4, 0xb4};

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
  // The overview colouring: the two sides of the whole part's first
  // generator (the halves a mirror or a half-turn swaps), then the faces of
  // the shown items not yet painted (by rank; a symmetry's in its two
  // sides, a group's in its dark colour); other faces kNeutralColor.
  std::vector<Rgb> face_colors;
  std::vector<int32_t> face_symmetry;  // the symmetry that coloured the face, or -1
  std::vector<SymmetryVisual> symmetries;  // by id
  std::vector<GroupVisual> groups;         // by index
  // What the overview leads with, what it draws and what it collapses.
  Overview overview;
  // The distinct colours of face_colors, in first-face order.
  std::vector<Rgb> declared_colors;
};

// The colour pair of palette entry `k` (nine hues, repeating): 0 is the
// whole part's, 1..8 those of the shown items by rank.
void PaletteColors(int32_t k, Rgb* a, Rgb* b, Rgb* both);

// The area-weighted centroid of each face's triangles (`fallback` for a
// face without any), by face index.
std::vector<Vec3> FaceCentroids(const ModelMesh& mesh, const Vec3& fallback);

ReportScene BuildScene(const ModelInfo& info, const Detection& detection, const ModelMesh& mesh,
                       const OverviewOptions& options = {});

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
