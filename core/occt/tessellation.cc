#include "core/occt/tessellation.h"

#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <Poly_Triangulation.hxx>
#include <Standard_Failure.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>
#include <gp_Pnt.hxx>
#include <gp_Trsf.hxx>

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

std::string ModelName(const BrepModel& model) {
  return model.info().path.empty() ? std::string("model") : model.info().path;
}

// Area-weighted vertex normals from the (already oriented) triangles.
void ComputeNormals(FaceMesh& m) {
  m.normals.assign(m.positions.size(), Eigen::Vector3f::Zero());
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f n =
        (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
    for (uint32_t v : t) m.normals[v] += n;
  }
  for (Eigen::Vector3f& n : m.normals) {
    const float len = n.norm();
    n = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
  }
}

}  // namespace

int64_t ModelMesh::TriangleCount() const {
  int64_t n = 0;
  for (const FaceMesh& f : faces) n += static_cast<int64_t>(f.triangles.size());
  return n;
}

int64_t ModelMesh::VertexCount() const {
  int64_t n = 0;
  for (const FaceMesh& f : faces) n += static_cast<int64_t>(f.positions.size());
  return n;
}

absl::StatusOr<ModelMesh> TessellateModel(const BrepModel& model,
                                          const TessellationOptions& options) {
  const double diagonal = model.info().diagonal > 0 ? model.info().diagonal : 1.0;
  const double deflection = std::max(options.relative_deflection, 1e-5) * diagonal;
  ModelMesh mesh;
  try {
    // The constructor meshes the shape.
    BRepMesh_IncrementalMesh mesher(model.shape(), deflection, /*isRelative=*/Standard_False,
                                    options.angular_deflection, /*isInParallel=*/Standard_False);
    mesh.faces.resize(model.face_count());
    for (int i = 0; i < model.face_count(); ++i) {
      FaceMesh& out = mesh.faces[i];
      out.face = i;
      const TopoDS_Face& face = model.face(i);
      TopLoc_Location location;
      const Handle(Poly_Triangulation) tri = BRep_Tool::Triangulation(face, location);
      if (tri.IsNull() || tri->NbTriangles() == 0) {
        ++mesh.empty_faces;
        continue;
      }
      const gp_Trsf trsf = location.Transformation();
      out.positions.reserve(tri->NbNodes());
      for (int n = 1; n <= tri->NbNodes(); ++n) {
        const gp_Pnt p = tri->Node(n).Transformed(trsf);
        out.positions.emplace_back(static_cast<float>(p.X()), static_cast<float>(p.Y()),
                                   static_cast<float>(p.Z()));
      }
      // The triangulation is oriented like the surface; a reversed face (and
      // a mirroring location) flips it.
      bool flip = face.Orientation() == TopAbs_REVERSED;
      if (trsf.IsNegative()) flip = !flip;
      out.triangles.reserve(tri->NbTriangles());
      for (int t = 1; t <= tri->NbTriangles(); ++t) {
        int a, b, c;
        tri->Triangle(t).Get(a, b, c);
        if (flip) std::swap(b, c);
        out.triangles.push_back({static_cast<uint32_t>(a - 1), static_cast<uint32_t>(b - 1),
                                 static_cast<uint32_t>(c - 1)});
      }
      ComputeNormals(out);
    }
  } catch (const Standard_Failure& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(ModelName(model), ": meshing failed: ", e.GetMessageString()));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(ModelName(model), ": meshing failed: ", e.what()));
  }
  if (mesh.TriangleCount() == 0)
    return absl::InvalidArgumentError(
        absl::StrCat(ModelName(model), ": the mesher produced no triangles"));
  return mesh;
}

}  // namespace isodex
