// Triangle meshes of a model's faces, for pictures (isodex report, export,
// render): OpenCASCADE's mesher (BRepMesh_IncrementalMesh) run over the
// shape, each face's triangulation returned as plain values. No
// OpenCASCADE type leaves this file.
#ifndef ISODEX_CORE_OCCT_TESSELLATION_H_
#define ISODEX_CORE_OCCT_TESSELLATION_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/occt/brep_model.h"

namespace isodex {

// The triangles of one face, in model coordinates (mm). Vertices belong to
// this face only, so that edges between faces stay sharp.
struct FaceMesh {
  int32_t face = -1;                      // FaceInfo::index
  std::vector<Eigen::Vector3f> positions;  // mm
  std::vector<Eigen::Vector3f> normals;    // unit, pointing out of the material
  // Counter-clockwise seen from the side the normals point to.
  std::vector<std::array<uint32_t, 3>> triangles;
};

struct ModelMesh {
  std::vector<FaceMesh> faces;  // one per face, in face order
  // Faces the mesher left without triangles (their FaceMesh is empty).
  int32_t empty_faces = 0;
  int64_t TriangleCount() const;
  int64_t VertexCount() const;
};

struct TessellationOptions {
  // Chordal deflection relative to the model's bounding-box diagonal.
  double relative_deflection = 0.002;
  // Angular deflection in radians.
  double angular_deflection = 0.35;
};

// Meshes the model. The triangulation is stored on the model's shape (as
// OpenCASCADE does) and read back per face. InvalidArgument, naming the
// model, when the mesher throws or gives no triangle at all.
absl::StatusOr<ModelMesh> TessellateModel(const BrepModel& model,
                                          const TessellationOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_OCCT_TESSELLATION_H_
