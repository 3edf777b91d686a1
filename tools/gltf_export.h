// Binary glTF 2.0 (.glb) of a tessellated model with its detection
// (isodex export): one primitive per face, its material the face's patch
// colour (the report's overview colouring), and the isodex.detect/1 JSON
// with the colouring in the scene's "extras". Positions are millimetres in
// the model's frame; the root node scales them to metres and turns Z-up
// into glTF's Y-up.
#ifndef ISODEX_TOOLS_GLTF_EXPORT_H_
#define ISODEX_TOOLS_GLTF_EXPORT_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/detection.h"
#include "core/model_info.h"
#include "core/occt/tessellation.h"
#include "tools/report_scene.h"

namespace isodex::cli {

// The .glb bytes.
std::string WriteGlb(const ModelInfo& info, const Detection& detection, const ModelMesh& mesh,
                     const ReportScene& scene);

// What a .glb holds, read back and checked.
struct GlbContents {
  nlohmann::json gltf;          // the JSON chunk
  int64_t triangles = 0;        // over all primitives
  int64_t vertices = 0;
  // Per primitive: the face of its extras and its material's base colour
  // as "#rrggbb" (sRGB).
  std::vector<int32_t> primitive_faces;
  std::vector<std::string> primitive_colors;
  nlohmann::json isodex;        // scenes[0].extras.isodex
};

// Parses and validates a .glb: header (magic, version 2, total length),
// the JSON chunk and the BIN chunk (types, 4-byte alignment, lengths),
// buffer and buffer-view bounds, accessor sizes against their views,
// triangle-list index counts and index ranges. InvalidArgument naming the
// first violation.
absl::StatusOr<GlbContents> ReadGlb(const std::string& bytes);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_GLTF_EXPORT_H_
