#include "eval/models/part_families.h"

#include <BRepAlgoAPI_Cut.hxx>
#include <BRepFilletAPI_MakeFillet.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRep_Tool.hxx>
#include <Standard_Failure.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Edge.hxx>
#include <gp_Ax2.hxx>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>

#include "eval/models/shapes.h"

namespace isodex {
namespace {

TopoDS_Shape Block(const FamilyPartParams& p) {
  TopoDS_Shape block = BRepPrimAPI_MakeBox(p.dx, p.dy, p.dz).Shape();
  if (p.fillet > 0) {
    try {
      BRepFilletAPI_MakeFillet fillet(block);
      for (TopExp_Explorer e(block, TopAbs_EDGE); e.More(); e.Next()) {
        const TopoDS_Edge edge = TopoDS::Edge(e.Current());
        double f = 0, l = 0;
        (void)f;
        (void)l;
        // Vertical edges: both ends at the same (x, y).
        TopExp_Explorer v(edge, TopAbs_VERTEX);
        const gp_Pnt a = BRep_Tool::Pnt(TopoDS::Vertex(v.Current()));
        v.Next();
        const gp_Pnt b = BRep_Tool::Pnt(TopoDS::Vertex(v.Current()));
        if (std::abs(a.X() - b.X()) < 1e-9 && std::abs(a.Y() - b.Y()) < 1e-9)
          fillet.Add(p.fillet, edge);
      }
      fillet.Build();
      if (fillet.IsDone()) block = fillet.Shape();
    } catch (const Standard_Failure&) {
      // Keep the sharp block: the builder is deterministic, so the same
      // parameters give the same part either way.
    }
  }
  for (const auto& h : p.holes) {
    gp_Ax2 axis(gp_Pnt(h[0], h[1], -1.0), gp_Dir(0, 0, 1));
    TopoDS_Shape tool = BRepPrimAPI_MakeCylinder(axis, h[2], p.dz + 2.0).Shape();
    BRepAlgoAPI_Cut cut(block, tool);
    if (cut.IsDone()) block = cut.Shape();
  }
  return block;
}

RigidTransform RandomMotion(std::mt19937_64& rng, double shift) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.3, M_PI);
  const Vec3 axis = Vec3(n(rng), n(rng), n(rng)).normalized();
  RigidTransform t;
  t.rotation = Eigen::AngleAxisd(u(rng), axis).toRotationMatrix();
  t.translation = shift * Vec3(n(rng), n(rng), n(rng));
  return t;
}

RigidTransform RandomMirror(std::mt19937_64& rng, double shift) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Vec3 m = Vec3(n(rng), n(rng), n(rng)).normalized();
  RigidTransform t;
  t.rotation = MirrorMatrix(m);
  t.translation = 2.0 * shift * n(rng) * m;  // a pure reflection in a plane
  return t;
}

std::string Name(const char* fmt, int i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), fmt, i);
  return buf;
}

}  // namespace

TopoDS_Shape BuildFamilyBlock(const FamilyPartParams& p) { return Block(p); }

TopoDS_Shape BuildFamilyPart(const FamilyPartParams& p) {
  TopoDS_Shape block = Block(p);
  TopoDS_Shape cap = shapes::FreeFormPatch(p.cap_x, p.cap_y, p.cap_amplitude, p.cap_seed);
  cap = shapes::Transformed(
      cap, RigidTransform{Mat3::Identity(), Vec3(p.cap_x0, p.cap_y0, p.dz + p.cap_gap)});
  return shapes::Compound({block, cap});
}

std::string FamilyRelationName(FamilyRelation r) {
  switch (r) {
    case FamilyRelation::kBase: return "base";
    case FamilyRelation::kMoved: return "moved";
    case FamilyRelation::kMirror: return "mirror";
    case FamilyRelation::kHoleAdded: return "hole_added";
    case FamilyRelation::kFilletChanged: return "fillet_changed";
    case FamilyRelation::kPatchDeformed: return "patch_deformed";
    case FamilyRelation::kContains: return "contains";
    case FamilyRelation::kDistractor: return "distractor";
  }
  return "unknown";
}

std::vector<FamilyPart> MakePartFamilies(const FamilyOptions& options) {
  std::mt19937_64 rng(options.seed * 7919 + 17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto random_params = [&](uint64_t cap_seed) {
    FamilyPartParams p;
    p.dx = 40 + 40 * u(rng);
    p.dy = 30 + 30 * u(rng);
    p.dz = 6 + 10 * u(rng);
    p.fillet = 2 + 4 * u(rng);
    const int holes = 1 + static_cast<int>(3 * u(rng));
    for (int k = 0; k < holes; ++k)
      p.holes.push_back({p.dx * (0.2 + 0.6 * u(rng)), p.dy * (0.25 + 0.5 * u(rng)),
                         2 + 3 * u(rng)});
    p.cap_x = p.dx * (0.5 + 0.3 * u(rng));
    p.cap_y = p.dy * (0.5 + 0.3 * u(rng));
    p.cap_x0 = (p.dx - p.cap_x) * u(rng);
    p.cap_y0 = (p.dy - p.cap_y) * u(rng);
    p.cap_gap = 3 + 3 * u(rng);
    p.cap_amplitude = 4 + 6 * u(rng);
    p.cap_seed = cap_seed;
    return p;
  };
  std::vector<FamilyPart> out;
  for (int b = 0; b < options.bases; ++b) {
    const FamilyPartParams p = random_params(options.seed * 1000 + b);
    const std::string base = Name("b%02d", b);
    const TopoDS_Shape shape = BuildFamilyPart(p);
    const double size = std::hypot(p.dx, p.dy);
    out.push_back({base, base, FamilyRelation::kBase, {}, shape});
    const RigidTransform moved = RandomMotion(rng, size);
    out.push_back({base + "-moved", base, FamilyRelation::kMoved, moved,
                   shapes::Transformed(shape, moved)});
    const RigidTransform mirror = RandomMirror(rng, size);
    out.push_back({base + "-mirror", base, FamilyRelation::kMirror, mirror,
                   shapes::Transformed(shape, mirror)});
    FamilyPartParams hole = p;
    hole.holes.push_back({p.dx * (0.1 + 0.8 * u(rng)), p.dy * (0.15 + 0.7 * u(rng)), 1.5});
    out.push_back({base + "-hole", base, FamilyRelation::kHoleAdded, {},
                   shapes::Transformed(BuildFamilyPart(hole), RandomMotion(rng, size))});
    FamilyPartParams fillet = p;
    fillet.fillet = p.fillet * 1.5;
    out.push_back({base + "-fillet", base, FamilyRelation::kFilletChanged, {},
                   shapes::Transformed(BuildFamilyPart(fillet), RandomMotion(rng, size))});
    FamilyPartParams deformed = p;
    deformed.cap_amplitude = p.cap_amplitude * 1.03;
    out.push_back({base + "-deformed", base, FamilyRelation::kPatchDeformed, {},
                   shapes::Transformed(BuildFamilyPart(deformed), RandomMotion(rng, size))});
    // The base beside other bodies: a second block and a cylinder.
    const RigidTransform place = RandomMotion(rng, size);
    const TopoDS_Shape container = shapes::Compound(
        {shapes::Transformed(shape, place),
         shapes::Transformed(shapes::Box(p.dx, 2 * p.dy, p.dz),
                             RigidTransform{Mat3::Identity(), place.Apply(Vec3(0, 0, 0)) +
                                                                  Vec3(2 * size, 0, 0)}),
         shapes::Transformed(shapes::CylinderFace(p.dy / 3, p.dz * 2),
                             RigidTransform{Mat3::Identity(), place.Apply(Vec3(0, 0, 0)) +
                                                                  Vec3(-size, size, 0)})});
    out.push_back({base + "-contains", base, FamilyRelation::kContains, place, container});
  }
  for (int d = 0; d < options.distractors; ++d) {
    const std::string name = Name("d%02d", d);
    TopoDS_Shape shape;
    switch (d % 4) {
      case 0:  // another block of the same kind: the hardest distractor
      case 1:
        shape = BuildFamilyPart(random_params(options.seed * 1000 + 900 + d));
        break;
      case 2: {
        const double r = 10 + 20 * u(rng);
        shape = shapes::TorusFace(r, r * (0.15 + 0.3 * u(rng)));
        break;
      }
      default:
        shape = shapes::PlateWithHole(30 + 50 * u(rng), 20 + 40 * u(rng), 4 + 8 * u(rng),
                                      3 + 5 * u(rng));
        break;
    }
    out.push_back({name, "", FamilyRelation::kDistractor, {},
                   shapes::Transformed(shape, RandomMotion(rng, 50))});
  }
  return out;
}

}  // namespace isodex
