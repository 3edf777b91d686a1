// Builders of B-rep shapes with known geometry: analytic faces, free-form
// B-spline patches, simple solids, rigid motions. Used by the model
// generator (isodex generate), the demo and the tests as ground truth.
#ifndef ISODEX_EVAL_MODELS_SHAPES_H_
#define ISODEX_EVAL_MODELS_SHAPES_H_

#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>

#include <vector>

#include "core/isometry.h"

namespace isodex::shapes {

// Analytic faces on natural parameter ranges (radians for angles, mm).
// The sphere face spans u in [0, 2pi), v in [v0, v1] (latitude).
TopoDS_Face SphereFace(double radius, double v0, double v1);
TopoDS_Face CylinderFace(double radius, double height);
TopoDS_Face ConeFace(double semi_angle, double ref_radius, double height);
TopoDS_Face TorusFace(double major, double minor);

// The same shape with every surface converted to a (rational) B-spline.
TopoDS_Shape ToBSpline(const TopoDS_Shape& shape);
// The shape moved by a rigid transform (det +1 or -1; a mirror keeps the
// outward normals of solids outward).
TopoDS_Shape Transformed(const TopoDS_Shape& shape, const RigidTransform& t);
// `shape` scaled by `factor` (> 0) about the origin, its geometry copied
// (the same part in another unit).
TopoDS_Shape Scaled(const TopoDS_Shape& shape, double factor);

// A bicubic B-spline patch over [0, sx] x [0, sy] with height
// z = sum of a few bumps (seeded, asymmetric), nu x nv control points.
TopoDS_Face FreeFormPatch(double sx, double sy, double amplitude, uint64_t seed,
                          int nu = 8, int nv = 8);
// A planar B-spline patch [0, size]^2 whose u parameter maps to x = size*u^3:
// uniform parameter steps would crowd points near x = 0.
TopoDS_Face NonUniformPatch(double size);

// A box [0,dx]x[0,dy]x[0,dz] with a through hole of `hole_radius` along z
// at the centre of the top face.
TopoDS_Shape PlateWithHole(double dx, double dy, double dz, double hole_radius);
TopoDS_Shape Box(double dx, double dy, double dz);

// Sews faces into one shell (shared edges become shared topology).
TopoDS_Shape Sew(const std::vector<TopoDS_Shape>& pieces, double tolerance = 1e-6);
// A compound of the pieces (no sewing).
TopoDS_Shape Compound(const std::vector<TopoDS_Shape>& pieces);

// The shape's tight axis-aligned box (BRepBndLib::AddOptimal), mm; empty
// for an empty shape.
Box3 OptimalBox(const TopoDS_Shape& shape);

}  // namespace isodex::shapes

#endif  // ISODEX_EVAL_MODELS_SHAPES_H_
