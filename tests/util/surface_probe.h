// Test helpers over OpenCASCADE shapes: is a point on the surface (within
// a tolerance), and area-uniform points on the surface. Used to verify
// true symmetries geometrically (mechanical_parts_test,
// evaluate_mechanical_test).
#ifndef ISODEX_TESTS_UTIL_SURFACE_PROBE_H_
#define ISODEX_TESTS_UTIL_SURFACE_PROBE_H_

#include <BRepBndLib.hxx>
#include <BRepClass_FaceClassifier.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <GeomAPI_ProjectPointOnSurf.hxx>
#include <Geom_Surface.hxx>
#include <Poly_Triangulation.hxx>
#include <TopExp.hxx>
#include <TopLoc_Location.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>

#include <algorithm>
#include <random>
#include <vector>

#include "core/geometry.h"

namespace isodex {

// Distance queries against the faces of a shape: faces whose (enlarged)
// box holds the point are projected onto and classified.
class SurfaceProbe {
 public:
  SurfaceProbe(const TopoDS_Shape& shape, double tol) : tol_(tol) {
    TopTools_IndexedMapOfShape m;
    TopExp::MapShapes(shape, TopAbs_FACE, m);
    for (int i = 1; i <= m.Extent(); ++i) {
      Face f;
      f.face = TopoDS::Face(m(i));
      f.surface = BRep_Tool::Surface(f.face);
      BRepBndLib::AddOptimal(f.face, f.box, Standard_False, Standard_False);
      f.box.Enlarge(10 * tol);
      faces_.push_back(f);
    }
  }
  int faces() const { return static_cast<int>(faces_.size()); }

  // True when p lies on the surface within the tolerance.
  bool OnSurface(const Vec3& p) const {
    const gp_Pnt q(p.x(), p.y(), p.z());
    for (const Face& f : faces_) {
      if (f.box.IsOut(q)) continue;
      GeomAPI_ProjectPointOnSurf proj(q, f.surface);
      if (!proj.IsDone() || proj.NbPoints() == 0) continue;
      for (int k = 1; k <= proj.NbPoints(); ++k) {
        if (proj.Distance(k) > tol_) continue;
        double u, v;
        proj.Parameters(k, u, v);
        BRepClass_FaceClassifier cls(f.face, gp_Pnt2d(u, v), 10 * tol_);
        if (cls.State() == TopAbs_IN || cls.State() == TopAbs_ON) return true;
      }
    }
    return false;
  }

 private:
  struct Face {
    TopoDS_Face face;
    Handle(Geom_Surface) surface;
    Bnd_Box box;
  };
  std::vector<Face> faces_;
  double tol_;
};

// `count` points on the surface, uniform in area: random points of the
// mesh triangles (area-weighted, seeded) projected onto their face's
// surface, kept when inside the face.
inline std::vector<Vec3> SurfacePoints(const TopoDS_Shape& shape, double diagonal, int count) {
  BRepMesh_IncrementalMesh mesh(shape, 0.01 * diagonal, Standard_False, 0.5, Standard_False);
  struct Tri {
    int face;
    gp_Pnt a, b, c;
    double area;
  };
  std::vector<Tri> tris;
  std::vector<TopoDS_Face> faces;
  TopTools_IndexedMapOfShape m;
  TopExp::MapShapes(shape, TopAbs_FACE, m);
  double total = 0;
  for (int i = 1; i <= m.Extent(); ++i) {
    const TopoDS_Face face = TopoDS::Face(m(i));
    faces.push_back(face);
    TopLoc_Location loc;
    Handle(Poly_Triangulation) tri = BRep_Tool::Triangulation(face, loc);
    if (tri.IsNull()) continue;
    for (int k = 1; k <= tri->NbTriangles(); ++k) {
      int n1, n2, n3;
      tri->Triangle(k).Get(n1, n2, n3);
      Tri t{i - 1, tri->Node(n1).Transformed(loc.Transformation()),
            tri->Node(n2).Transformed(loc.Transformation()),
            tri->Node(n3).Transformed(loc.Transformation()), 0};
      t.area = 0.5 * gp_Vec(t.a, t.b).Crossed(gp_Vec(t.a, t.c)).Magnitude();
      total += t.area;
      tris.push_back(t);
    }
  }
  std::vector<Vec3> out;
  if (tris.empty()) return out;
  std::vector<double> cumulative;
  double acc = 0;
  for (const Tri& t : tris) cumulative.push_back(acc += t.area);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int attempt = 0; attempt < 4 * count && static_cast<int>(out.size()) < count; ++attempt) {
    const double r = u01(rng) * total;
    const size_t k = std::lower_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin();
    const Tri& t = tris[std::min(k, tris.size() - 1)];
    double s = u01(rng), w = u01(rng);
    if (s + w > 1) {
      s = 1 - s;
      w = 1 - w;
    }
    const gp_Pnt q(t.a.XYZ() + s * (t.b.XYZ() - t.a.XYZ()) + w * (t.c.XYZ() - t.a.XYZ()));
    const TopoDS_Face& face = faces[t.face];
    GeomAPI_ProjectPointOnSurf proj(q, BRep_Tool::Surface(face));
    if (!proj.IsDone() || proj.NbPoints() == 0) continue;
    double u, v;
    proj.LowerDistanceParameters(u, v);
    BRepClass_FaceClassifier cls(face, gp_Pnt2d(u, v), 1e-9);
    if (cls.State() != TopAbs_IN) continue;
    const gp_Pnt p = proj.NearestPoint();
    out.emplace_back(p.X(), p.Y(), p.Z());
  }
  return out;
}

}  // namespace isodex

#endif  // ISODEX_TESTS_UTIL_SURFACE_PROBE_H_
