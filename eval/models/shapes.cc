#include "eval/models/shapes.h"

#include <BRepAdaptor_Surface.hxx>
#include <BRepBndLib.hxx>
#include <Bnd_Box.hxx>
#include <BRepAlgoAPI_Cut.hxx>
#include <BRepTools.hxx>
#include <BRepTools_ReShape.hxx>
#include <TopExp.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopoDS.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepBuilderAPI_NurbsConvert.hxx>
#include <BRepBuilderAPI_Sewing.hxx>
#include <BRepBuilderAPI_Transform.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRep_Builder.hxx>
#include <Geom_BSplineSurface.hxx>
#include <TColStd_Array1OfInteger.hxx>
#include <TColStd_Array1OfReal.hxx>
#include <TColgp_Array2OfPnt.hxx>
#include <TopoDS_Compound.hxx>
#include <gp_Ax2.hxx>
#include <gp_Ax3.hxx>
#include <gp_Cone.hxx>
#include <gp_Cylinder.hxx>
#include <gp_Sphere.hxx>
#include <gp_Torus.hxx>
#include <gp_Trsf.hxx>

#include <cmath>
#include <random>

namespace isodex::shapes {

TopoDS_Face SphereFace(double radius, double v0, double v1) {
  return BRepBuilderAPI_MakeFace(gp_Sphere(gp_Ax3(), radius), 0.0, 2 * M_PI, v0, v1);
}

TopoDS_Face CylinderFace(double radius, double height) {
  return BRepBuilderAPI_MakeFace(gp_Cylinder(gp_Ax3(), radius), 0.0, 2 * M_PI, 0.0, height);
}

TopoDS_Face ConeFace(double semi_angle, double ref_radius, double height) {
  return BRepBuilderAPI_MakeFace(gp_Cone(gp_Ax3(), semi_angle, ref_radius), 0.0, 2 * M_PI,
                                 0.0, height / std::cos(semi_angle));
}

TopoDS_Face TorusFace(double major, double minor) {
  return BRepBuilderAPI_MakeFace(gp_Torus(gp_Ax3(), major, minor), 0.0, 2 * M_PI, 0.0,
                                 2 * M_PI);
}

TopoDS_Shape ToBSpline(const TopoDS_Shape& shape) {
  BRepBuilderAPI_NurbsConvert convert(shape, Standard_True);
  return convert.Shape();
}

namespace {

// Unit normal of a face at (u, v), its orientation respected.
Vec3 FaceNormal(const TopoDS_Face& face, double u, double v) {
  BRepAdaptor_Surface surf(face, Standard_False);
  gp_Pnt p;
  gp_Vec du, dv;
  surf.D1(u, v, p, du, dv);
  gp_Vec n = du.Crossed(dv);
  if (n.Magnitude() < 1e-300) return Vec3::Zero();
  n.Normalize();
  if (face.Orientation() == TopAbs_REVERSED) n.Reverse();
  return Vec3(n.X(), n.Y(), n.Z());
}

}  // namespace

TopoDS_Shape Scaled(const TopoDS_Shape& shape, double factor) {
  gp_Trsf trsf;
  trsf.SetScale(gp_Pnt(0, 0, 0), factor);
  BRepBuilderAPI_Transform op(shape, trsf, Standard_True);
  return op.Shape();
}

TopoDS_Shape Transformed(const TopoDS_Shape& shape, const RigidTransform& t) {
  gp_Trsf trsf;
  const Mat3& r = t.rotation;
  // SetValues accepts orthogonal matrices of either sign; gp_Trsf keeps
  // det -1 as a negative scale factor, applied by copying the geometry.
  trsf.SetValues(r(0, 0), r(0, 1), r(0, 2), t.translation.x(), r(1, 0), r(1, 1), r(1, 2),
                 t.translation.y(), r(2, 0), r(2, 1), r(2, 2), t.translation.z());
  BRepBuilderAPI_Transform op(shape, trsf, Standard_True);
  const TopoDS_Shape moved = op.Shape();
  if (t.rotation.determinant() > 0) return moved;
  // A mirrored surface has Su x Sv = -M n. Whether the copy's face flags
  // compensate depends on how OpenCASCADE rebuilt each face, so check every
  // face: its normal must be the mirror image of the original's (so that a
  // mirrored solid's normals point out of its material again); reverse the
  // faces where it is not.
  TopTools_IndexedMapOfShape before, after;
  TopExp::MapShapes(shape, TopAbs_FACE, before);
  TopExp::MapShapes(moved, TopAbs_FACE, after);
  if (before.Extent() != after.Extent()) return moved;
  BRepTools_ReShape reshape;
  bool changed = false;
  for (int i = 1; i <= before.Extent(); ++i) {
    const TopoDS_Face& f0 = TopoDS::Face(before(i));
    const TopoDS_Face& f1 = TopoDS::Face(after(i));
    double u0, u1, v0, v1;
    BRepTools::UVBounds(f0, u0, u1, v0, v1);
    const double u = 0.5 * (u0 + u1), v = 0.5 * (v0 + v1);
    if (FaceNormal(f1, u, v).dot(t.rotation * FaceNormal(f0, u, v)) < 0) {
      // A lone face is the shape itself: ReShape would keep its orientation.
      if (moved.ShapeType() == TopAbs_FACE) return moved.Reversed();
      reshape.Replace(f1, f1.Reversed());
      changed = true;
    }
  }
  return changed ? reshape.Apply(moved) : moved;
}

TopoDS_Face FreeFormPatch(double sx, double sy, double amplitude, uint64_t seed, int nu,
                          int nv) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Skewed bumps: a round Gaussian bump would be locally symmetric about
  // its peak (a real, if small, symmetry); the linear and cross terms break
  // every local mirror and rotation.
  struct Bump {
    double x, y, w, a, cx, cy, cxy;
  };
  std::vector<Bump> bumps;
  for (int k = 0; k < 3; ++k)
    bumps.push_back({unit(rng), unit(rng), 0.25 + 0.3 * unit(rng), (unit(rng) - 0.3),
                     unit(rng) - 0.5, unit(rng) - 0.5, 1.5 * (unit(rng) - 0.5)});
  TColgp_Array2OfPnt poles(1, nu, 1, nv);
  for (int i = 1; i <= nu; ++i) {
    for (int j = 1; j <= nv; ++j) {
      const double x = static_cast<double>(i - 1) / (nu - 1);
      const double y = static_cast<double>(j - 1) / (nv - 1);
      double z = 0.15 * x * x * x + 0.1 * x * y;  // asymmetric third-order term
      for (const Bump& b : bumps) {
        const double dx = (x - b.x) / b.w, dy = (y - b.y) / b.w;
        z += b.a * std::exp(-(dx * dx + dy * dy)) * (1 + b.cx * dx + b.cy * dy + b.cxy * dx * dy);
      }
      poles(i, j) = gp_Pnt(x * sx, y * sy, amplitude * z);
    }
  }
  const int degree = 3;
  auto knots = [&](int n, TColStd_Array1OfReal& k, TColStd_Array1OfInteger& m) {
    const int count = n - degree + 1;
    k.Resize(1, count, false);
    m.Resize(1, count, false);
    for (int i = 1; i <= count; ++i) {
      k(i) = static_cast<double>(i - 1) / (count - 1);
      m(i) = (i == 1 || i == count) ? degree + 1 : 1;
    }
  };
  TColStd_Array1OfReal uk(1, 2), vk(1, 2);
  TColStd_Array1OfInteger um(1, 2), vm(1, 2);
  knots(nu, uk, um);
  knots(nv, vk, vm);
  Handle(Geom_BSplineSurface) surface =
      new Geom_BSplineSurface(poles, uk, vk, um, vm, degree, degree);
  return BRepBuilderAPI_MakeFace(surface, 1e-7);
}

TopoDS_Face NonUniformPatch(double size) {
  // Degree 3 in u with poles at x = size * (i/3)^... chosen so x(u) = size*u^3
  // exactly: the cubic Bernstein form of u^3 has poles 0, 0, 0, 1.
  const int nu = 4, nv = 2;
  TColgp_Array2OfPnt poles(1, nu, 1, nv);
  const double xs[4] = {0.0, 0.0, 0.0, 1.0};
  for (int i = 1; i <= nu; ++i)
    for (int j = 1; j <= nv; ++j)
      poles(i, j) = gp_Pnt(size * xs[i - 1], size * (j - 1), 0.0);
  TColStd_Array1OfReal uk(1, 2), vk(1, 2);
  TColStd_Array1OfInteger um(1, 2), vm(1, 2);
  uk(1) = 0; uk(2) = 1; um(1) = 4; um(2) = 4;
  vk(1) = 0; vk(2) = 1; vm(1) = 2; vm(2) = 2;
  Handle(Geom_BSplineSurface) surface = new Geom_BSplineSurface(poles, uk, vk, um, vm, 3, 1);
  // Trim off u < 0.1 where x'(u) -> 0 (a singular parameterisation).
  return BRepBuilderAPI_MakeFace(surface, 0.1, 1.0, 0.0, 1.0, 1e-7);
}

TopoDS_Shape Box(double dx, double dy, double dz) {
  return BRepPrimAPI_MakeBox(dx, dy, dz).Shape();
}

TopoDS_Shape PlateWithHole(double dx, double dy, double dz, double hole_radius) {
  TopoDS_Shape box = Box(dx, dy, dz);
  gp_Ax2 axis(gp_Pnt(dx / 2, dy / 2, -1.0), gp_Dir(0, 0, 1));
  TopoDS_Shape tool = BRepPrimAPI_MakeCylinder(axis, hole_radius, dz + 2.0).Shape();
  BRepAlgoAPI_Cut cut(box, tool);
  return cut.Shape();
}

TopoDS_Shape Sew(const std::vector<TopoDS_Shape>& pieces, double tolerance) {
  BRepBuilderAPI_Sewing sewing(tolerance);
  for (const TopoDS_Shape& p : pieces) sewing.Add(p);
  sewing.Perform();
  return sewing.SewedShape();
}

TopoDS_Shape Compound(const std::vector<TopoDS_Shape>& pieces) {
  TopoDS_Compound compound;
  BRep_Builder builder;
  builder.MakeCompound(compound);
  for (const TopoDS_Shape& p : pieces) builder.Add(compound, p);
  return compound;
}

Box3 OptimalBox(const TopoDS_Shape& shape) {
  Bnd_Box b;
  BRepBndLib::AddOptimal(shape, b, Standard_False, Standard_False);
  Box3 box;
  if (b.IsVoid()) return box;
  double x0, y0, z0, x1, y1, z1;
  b.Get(x0, y0, z0, x1, y1, z1);
  box.Add(Vec3(x0, y0, z0));
  box.Add(Vec3(x1, y1, z1));
  return box;
}

}  // namespace isodex::shapes
