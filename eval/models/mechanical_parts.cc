#include "eval/models/mechanical_parts.h"

#include <BRepAdaptor_Curve.hxx>
#include <BRepAlgoAPI_Common.hxx>
#include <BRepAlgoAPI_Cut.hxx>
#include <BRepAlgoAPI_Fuse.hxx>
#include <BRepBndLib.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepBuilderAPI_MakePolygon.hxx>
#include <BRepFilletAPI_MakeFillet.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepPrimAPI_MakePrism.hxx>
#include <BRepPrimAPI_MakeRevol.hxx>
#include <BRep_Builder.hxx>
#include <Bnd_Box.hxx>
#include <Standard_Failure.hxx>
#include <TopExp.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Compound.hxx>
#include <TopoDS_Edge.hxx>
#include <gp_Ax1.hxx>
#include <gp_Ax2.hxx>
#include <gp_Pnt.hxx>
#include <gp_Vec.hxx>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "absl/strings/str_cat.h"
#include "eval/models/shapes.h"

namespace isodex {
namespace {

// ---- transforms of the local frame -------------------------------------

RigidTransform RandomPose(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  RigidTransform t;
  t.rotation = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  t.translation = Vec3(g(rng), g(rng), g(rng)) * 50.0;
  return t;
}

// ---- OpenCASCADE builders (local frame) --------------------------------

TopoDS_Shape CenteredBox(double dx, double dy, double dz) {
  return BRepPrimAPI_MakeBox(gp_Pnt(-dx / 2, -dy / 2, -dz / 2), dx, dy, dz).Shape();
}

// A cylinder of radius r along `dir` (a unit axis: 0 x, 1 y, 2 z) through
// (a, b) in the other two coordinates (cyclic order), from c0 to c1.
TopoDS_Shape Cylinder(int dir, double a, double b, double c0, double c1, double r) {
  gp_Pnt p;
  gp_Dir d;
  if (dir == 2) {
    p = gp_Pnt(a, b, c0);
    d = gp_Dir(0, 0, 1);
  } else if (dir == 0) {
    p = gp_Pnt(c0, a, b);
    d = gp_Dir(1, 0, 0);
  } else {
    p = gp_Pnt(b, c0, a);
    d = gp_Dir(0, 1, 0);
  }
  return BRepPrimAPI_MakeCylinder(gp_Ax2(p, d), r, c1 - c0).Shape();
}

TopoDS_Shape Cut(const TopoDS_Shape& a, const std::vector<TopoDS_Shape>& tools) {
  if (tools.empty()) return a;
  TopTools_ListOfShape args, tl;
  args.Append(a);
  for (const TopoDS_Shape& t : tools) tl.Append(t);
  BRepAlgoAPI_Cut op;
  op.SetArguments(args);
  op.SetTools(tl);
  op.SetRunParallel(false);
  op.Build();
  if (!op.IsDone()) return TopoDS_Shape();
  return op.Shape();
}

TopoDS_Shape Fuse(const TopoDS_Shape& a, const TopoDS_Shape& b) {
  BRepAlgoAPI_Fuse op(a, b);
  if (!op.IsDone()) return TopoDS_Shape();
  op.SimplifyResult();
  return op.Shape();
}

TopoDS_Shape Common(const TopoDS_Shape& a, const TopoDS_Shape& b) {
  BRepAlgoAPI_Common op(a, b);
  if (!op.IsDone()) return TopoDS_Shape();
  return op.Shape();
}

// A prism of the closed polygon (x, y) extruded along z from -h/2 to h/2.
TopoDS_Shape PolygonPrism(const std::vector<std::array<double, 2>>& pts, double h) {
  BRepBuilderAPI_MakePolygon poly;
  for (const auto& p : pts) poly.Add(gp_Pnt(p[0], p[1], -h / 2));
  poly.Close();
  const TopoDS_Face face = BRepBuilderAPI_MakeFace(poly.Wire(), Standard_True).Face();
  return BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, h)).Shape();
}

// A solid of revolution about z of the closed polygon (r, z), r >= 0.
TopoDS_Shape Revolved(const std::vector<std::array<double, 2>>& rz) {
  BRepBuilderAPI_MakePolygon poly;
  for (const auto& p : rz) poly.Add(gp_Pnt(p[0], 0, p[1]));
  poly.Close();
  const TopoDS_Face face = BRepBuilderAPI_MakeFace(poly.Wire(), Standard_True).Face();
  return BRepPrimAPI_MakeRevol(face, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2 * M_PI).Shape();
}

// Fillets (radius r) the edges whose midpoint and direction pass `pick`.
TopoDS_Shape FilletEdges(const TopoDS_Shape& s, double r,
                         const std::function<bool(const Vec3& mid, const Vec3& dir)>& pick) {
  BRepFilletAPI_MakeFillet mk(s);
  TopTools_IndexedMapOfShape edges;
  TopExp::MapShapes(s, TopAbs_EDGE, edges);
  int added = 0;
  for (int i = 1; i <= edges.Extent(); ++i) {
    const TopoDS_Edge& e = TopoDS::Edge(edges(i));
    BRepAdaptor_Curve c(e);
    const double t = 0.5 * (c.FirstParameter() + c.LastParameter());
    gp_Pnt p;
    gp_Vec d;
    c.D1(t, p, d);
    if (d.Magnitude() < 1e-12) continue;
    d.Normalize();
    if (pick(Vec3(p.X(), p.Y(), p.Z()), Vec3(d.X(), d.Y(), d.Z()))) {
      mk.Add(r, e);
      ++added;
    }
  }
  if (added == 0) return s;
  mk.Build();
  if (!mk.IsDone()) return TopoDS_Shape();
  return mk.Shape();
}

bool Near(double a, double b) { return std::abs(a - b) < 1e-6; }

// ---- the parts ---------------------------------------------------------

struct LocalPart {
  LocalPart() = default;
  LocalPart(std::string n, std::string f, std::string d, std::string s)
      : name(std::move(n)), family(std::move(f)), description(std::move(d)),
        schoenflies(std::move(s)) {}
  std::string name, family, description, schoenflies;
  TopoDS_Shape shape;
  std::vector<RigidTransform> generators;
  bool continuous = false;  // continuous axis z through the origin
};

std::vector<TopoDS_Shape> HoleGrid(const std::vector<double>& xs, const std::vector<double>& ys,
                                   double r, double h) {
  std::vector<TopoDS_Shape> out;
  for (double x : xs)
    for (double y : ys) out.push_back(Cylinder(2, x, y, -h, h, r));
  return out;
}

void Plates(std::vector<LocalPart>& out) {
  {
    LocalPart p{"plate-grid-3x2", "plate", "80x50x8 plate, 3x2 grid of 8 mm through holes", "D_2h"};
    p.shape = Cut(CenteredBox(80, 50, 8), HoleGrid({-25, 0, 25}, {-12, 12}, 4, 10));
    p.generators = {RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"plate-grid-4x4-square", "plate", "70x70x6 square plate, 4x4 grid of 7 mm holes",
                "D_4h"};
    p.shape = Cut(CenteredBox(70, 70, 6), HoleGrid({-27, -9, 9, 27}, {-27, -9, 9, 27}, 3.5, 10));
    p.generators = {RigidTransform::Rotation(Vec3::UnitZ(), M_PI / 2), RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"plate-grid-asym", "plate",
                "80x50x8 plate, 3x2 hole grid plus one 6 mm hole off the pattern", "C_s"};
    std::vector<TopoDS_Shape> holes = HoleGrid({-25, 0, 25}, {-12, 12}, 4, 10);
    holes.push_back(Cylinder(2, 31, 17, -10, 10, 3));
    p.shape = Cut(CenteredBox(80, 50, 8), holes);
    p.generators = {RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"plate-row-2v", "plate",
                "90x50x8 plate, a row of 3 holes on its mid-line and 2 holes at one end", "C_2v"};
    std::vector<TopoDS_Shape> holes = HoleGrid({-25, 0, 25}, {0}, 4, 10);
    holes.push_back(Cylinder(2, -36, 15, -10, 10, 3));
    holes.push_back(Cylinder(2, -36, -15, -10, 10, 3));
    p.shape = Cut(CenteredBox(90, 50, 8), holes);
    p.generators = {RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
}

// A disk R 40, thickness 10 (z in [-5, 5]), bore 24 mm, n bolt holes of 8
// mm on a 56 mm circle (the first on +x; `skip` leaves hole 0 out), an
// optional hub r 20 up to z = 20.
TopoDS_Shape Flange(int n, bool hub, bool skip) {
  TopoDS_Shape s = Cylinder(2, 0, 0, -5, 5, 40);
  if (hub) s = Fuse(s, Cylinder(2, 0, 0, 0, 20, 20));
  std::vector<TopoDS_Shape> holes = {Cylinder(2, 0, 0, -10, 30, 12)};
  for (int k = skip ? 1 : 0; k < n; ++k) {
    const double a = 2 * M_PI * k / n;
    holes.push_back(Cylinder(2, 28 * std::cos(a), 28 * std::sin(a), -10, 10, 4));
  }
  return Cut(s, holes);
}

void Flanges(std::vector<LocalPart>& out) {
  for (int n : {3, 4, 5, 6, 7, 8}) {
    LocalPart p{absl::StrCat("flange-n", n), "flange",
                absl::StrCat("flange R 40 x 10 with a 24 mm bore and ", n, " bolt holes"),
                absl::StrCat("D_", n, "h")};
    p.shape = Flange(n, false, false);
    p.generators = {RigidTransform::Rotation(Vec3::UnitZ(), 2 * M_PI / n), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  for (int n : {3, 5, 6, 8}) {
    LocalPart p{absl::StrCat("flange-n", n, "-hub"), "flange",
                absl::StrCat("flange with a hub (r 20, 15 high) and ", n, " bolt holes"),
                absl::StrCat("C_", n, "v")};
    p.shape = Flange(n, true, false);
    p.generators = {RigidTransform::Rotation(Vec3::UnitZ(), 2 * M_PI / n), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"flange-n6-missing", "flange", "flange with 5 of 6 bolt holes (one left out)",
                "C_2v"};
    p.shape = Flange(6, false, true);
    p.generators = {RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
}

// n trapezoid teeth between root radius rr and tip radius rr + 6, extruded
// 12 mm, with a bore.
void Gears(std::vector<LocalPart>& out) {
  for (int n : {8, 12, 17, 24}) {
    const double rr = 2.5 * n, rt = rr + 6, pitch = 2 * M_PI / n;
    std::vector<std::array<double, 2>> pts;
    for (int k = 0; k < n; ++k) {
      const double c = k * pitch;
      for (auto [r, a] : {std::pair{rr, c - 0.3 * pitch}, std::pair{rt, c - 0.14 * pitch},
                          std::pair{rt, c + 0.14 * pitch}, std::pair{rr, c + 0.3 * pitch}})
        pts.push_back({r * std::cos(a), r * std::sin(a)});
    }
    LocalPart p{absl::StrCat("gear-z", n), "gear",
                absl::StrCat("spur gear, ", n, " trapezoid teeth, 12 mm wide, bore"),
                absl::StrCat("D_", n, "h")};
    p.shape = Cut(PolygonPrism(pts, 12), {Cylinder(2, 0, 0, -10, 10, 0.35 * rr)});
    p.generators = {RigidTransform::Rotation(Vec3::UnitZ(), pitch), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
}

// An L profile: legs of lengths l1 (along x) and l2 (along y), thickness
// 6, extruded 30 (z in [-15, 15]).
TopoDS_Shape LProfile(double l1, double l2) {
  const double t = 6;
  return PolygonPrism({{{0, 0}}, {{l1, 0}}, {{l1, t}}, {{t, t}}, {{t, l2}}, {{0, l2}}}, 30);
}

void Brackets(std::vector<LocalPart>& out) {
  const Vec3 diag_normal = Vec3(1, -1, 0).normalized();
  {
    LocalPart p{"bracket-equal", "bracket", "L-bracket, equal legs 50, 6 thick, 30 wide (planes only)",
                "C_2v"};
    p.shape = LProfile(50, 50);
    p.generators = {RigidTransform::Mirror(diag_normal, Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"bracket-equal-holes", "bracket", "L-bracket, equal legs 50, one 8 mm hole per leg",
                "C_2v"};
    p.shape = Cut(LProfile(50, 50), {Cylinder(1, 0, 32, -1, 7, 4), Cylinder(0, 32, 0, -1, 7, 4)});
    p.generators = {RigidTransform::Mirror(diag_normal, Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"bracket-unequal", "bracket", "L-bracket, legs 60 and 35 (planes only)", "C_s"};
    p.shape = LProfile(60, 35);
    p.generators = {RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"bracket-unequal-offset-hole", "bracket",
                "L-bracket, legs 60 and 35, one hole off the mid-plane", "C_1"};
    p.shape = Cut(LProfile(60, 35), {Cylinder(1, 7, 40, -1, 7, 4)});
    out.push_back(p);
  }
}

void Boxes(std::vector<LocalPart>& out) {
  const TopoDS_Shape box = CenteredBox(60, 40, 30);
  auto vertical = [](const Vec3&, const Vec3& d) { return std::abs(d.z()) > 0.99; };
  {
    LocalPart p{"box-fillet-all", "box", "60x40x30 box, every edge filleted r 4", "D_2h"};
    p.shape = FilletEdges(box, 4, [](const Vec3&, const Vec3&) { return true; });
    p.generators = {RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"box-fillet-vertical", "box", "60x40x30 box, the 4 vertical edges filleted r 5",
                "D_2h"};
    p.shape = FilletEdges(box, 5, vertical);
    p.generators = {RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"box-fillet-top", "box", "60x40x30 box, the 4 top edges filleted r 4", "C_2v"};
    p.shape = FilletEdges(box, 4, [](const Vec3& m, const Vec3&) { return Near(m.z(), 15); });
    p.generators = {RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"box-fillet-one", "box", "60x40x30 box, one vertical edge filleted r 6", "C_s"};
    p.shape = FilletEdges(box, 6, [&](const Vec3& m, const Vec3& d) {
      return vertical(m, d) && Near(m.x(), 30) && Near(m.y(), 20);
    });
    p.generators = {RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"box-fillet-diagonal", "box",
                "60x40x30 box, two diagonally opposite vertical edges filleted r 6", "C_2h"};
    p.shape = FilletEdges(box, 6, [&](const Vec3& m, const Vec3& d) {
      return vertical(m, d) && Near(m.x() * m.y(), 600);
    });
    p.generators = {RigidTransform::Rotation(Vec3::UnitZ(), M_PI), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"cube-fillet-all", "box", "40 mm cube, every edge filleted r 5", "O_h"};
    p.shape = FilletEdges(CenteredBox(40, 40, 40), 5, [](const Vec3&, const Vec3&) { return true; });
    p.generators = {RigidTransform::Rotation(Vec3::UnitZ(), M_PI / 2), RigidTransform::Rotation(Vec3(1, 1, 1), 2 * M_PI / 3),
                    RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero())};
    out.push_back(p);
  }
}

// Hex nut: 24 across flats (a vertex on +x), 12 high (z in [-6, 6]), 13 mm
// hole; chamfer 0 none, 1 top only, 2 both sides (30 degree cone).
TopoDS_Shape HexNut(int chamfer) {
  const double rc = 12 / std::cos(M_PI / 6);
  std::vector<std::array<double, 2>> pts;
  for (int k = 0; k < 6; ++k) pts.push_back({rc * std::cos(k * M_PI / 3), rc * std::sin(k * M_PI / 3)});
  TopoDS_Shape s = Cut(PolygonPrism(pts, 12), {Cylinder(2, 0, 0, -10, 10, 6.5)});
  if (chamfer == 0) return s;
  const double rs = 12.6, rb = 14.5, c = (rb - rs) * std::tan(M_PI / 6);
  std::vector<std::array<double, 2>> rz;
  if (chamfer == 2) {
    rz = {{{0, -6}}, {{rs, -6}}, {{rb, -6 + c}}, {{rb, 6 - c}}, {{rs, 6}}, {{0, 6}}};
  } else {
    rz = {{{0, -7}}, {{rb, -7}}, {{rb, 6 - c}}, {{rs, 6}}, {{0, 6}}};
  }
  return Common(s, Revolved(rz));
}

void Nuts(std::vector<LocalPart>& out) {
  const RigidTransform r6 = RigidTransform::Rotation(Vec3::UnitZ(), M_PI / 3);
  {
    LocalPart p{"hexnut-plain", "nut", "hex nut 24 AF x 12, 13 mm hole", "D_6h"};
    p.shape = HexNut(0);
    p.generators = {r6, RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"hexnut-chamfer-both", "nut", "hex nut, 30 degree chamfer on both sides", "D_6h"};
    p.shape = HexNut(2);
    p.generators = {r6, RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"hexnut-chamfer-top", "nut", "hex nut, 30 degree chamfer on the top only", "C_6v"};
    p.shape = HexNut(1);
    p.generators = {r6, RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero())};
    out.push_back(p);
  }
}

void Extrusions(std::vector<LocalPart>& out) {
  {
    LocalPart p{"extrusion-asym", "extrusion", "prism 60 long of an asymmetric hexagon profile",
                "C_s"};
    p.shape = PolygonPrism({{{0, 0}}, {{30, 0}}, {{30, 8}}, {{12, 8}}, {{9, 20}}, {{0, 14}}}, 60);
    p.generators = {RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"extrusion-tee", "extrusion", "T profile 30 x 25, 60 long", "C_2v"};
    p.shape = PolygonPrism({{{-15, 0}}, {{15, 0}}, {{15, 5}}, {{3, 5}}, {{3, 25}}, {{-3, 25}},
                            {{-3, 5}}, {{-15, 5}}},
                           60);
    p.generators = {RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
  {
    LocalPart p{"extrusion-ibeam", "extrusion", "I beam 24 x 30, 60 long", "D_2h"};
    p.shape = PolygonPrism({{{-12, -15}}, {{12, -15}}, {{12, -11}}, {{2.5, -11}}, {{2.5, 11}},
                            {{12, 11}}, {{12, 15}}, {{-12, 15}}, {{-12, 11}}, {{-2.5, 11}},
                            {{-2.5, -11}}, {{-12, -11}}},
                           60);
    p.generators = {RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero())};
    out.push_back(p);
  }
}

void Revolutions(std::vector<LocalPart>& out) {
  {
    LocalPart p{"washer", "revolution", "washer 40 x 16 x 3", "D_inf_h"};
    p.shape = Revolved({{{8, -1.5}}, {{20, -1.5}}, {{20, 1.5}}, {{8, 1.5}}});
    // The finite part D_2h (the inversion, not a product of the other two
    // with a rotation in it, is a generator).
    p.generators = {RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero()), RigidTransform::Mirror(Vec3::UnitZ(), Vec3::Zero()), {-Mat3::Identity(), Vec3::Zero()}};
    p.continuous = true;
    out.push_back(p);
  }
  {
    LocalPart p{"shaft-stepped", "revolution", "stepped shaft 20/12 mm, 55 long, chamfered end",
                "C_inf_v"};
    p.shape = Revolved({{{0, -25}}, {{10, -25}}, {{10, 5}}, {{6, 5}}, {{6, 28}}, {{5, 30}}, {{0, 30}}});
    p.generators = {RigidTransform::Mirror(Vec3::UnitY(), Vec3::Zero())};
    p.continuous = true;
    out.push_back(p);
  }
}

void Negatives(std::vector<LocalPart>& out) {
  {
    LocalPart p{"negative-box-holes", "negative",
                "50x35x20 block, an off-centre through hole and a blind hole", "C_1"};
    p.shape = Cut(CenteredBox(50, 35, 20),
                  {Cylinder(2, 7, 5, -12, 12, 5), Cylinder(2, -12, -8, 2, 12, 4)});
    out.push_back(p);
  }
  {
    LocalPart p{"negative-fillet-hole", "negative",
                "40x40x20 block, one top edge filleted r 6 and an off-centre blind hole", "C_1"};
    TopoDS_Shape s = FilletEdges(CenteredBox(40, 40, 20), 6, [](const Vec3& m, const Vec3& d) {
      return std::abs(d.x()) > 0.99 && Near(m.y(), 20) && Near(m.z(), 10);
    });
    p.shape = Cut(s, {Cylinder(2, 10, -5, -2, 12, 4)});
    out.push_back(p);
  }
}

RigidTransform Conjugate(const RigidTransform& pose, const RigidTransform& g) {
  return pose.Compose(g).Compose(pose.Inverse());
}

MechanicalPart Finish(LocalPart&& lp, const RigidTransform& pose) {
  MechanicalPart part;
  part.name = lp.name;
  part.family = lp.family;
  part.description = lp.description;
  part.pose = pose;
  part.truth.schoenflies = lp.schoenflies;
  if (lp.shape.IsNull()) return part;  // the test reports it
  const Box3 local = shapes::OptimalBox(lp.shape);
  absl::StatusOr<std::vector<RigidTransform>> elements =
      GroupClosure(lp.generators, std::max(1.0, local.Diagonal()));
  if (!elements.ok()) return part;
  part.shape = shapes::Transformed(lp.shape, pose);
  const Box3 box = shapes::OptimalBox(part.shape);
  part.center = box.Center();
  part.diagonal = box.Diagonal();
  for (const RigidTransform& g : *elements) part.truth.elements.push_back(Conjugate(pose, g));
  if (lp.continuous) {
    part.truth.continuous_axis = true;
    part.truth.axes.push_back({pose.Apply(Vec3::Zero()), pose.ApplyLinear(Vec3::UnitZ()), 0});
  }
  DeriveTruthLists(part.truth, part.center, part.diagonal);
  return part;
}

bool SameTransform(const RigidTransform& a, const RigidTransform& b, double scale, double tol) {
  return (a.rotation - b.rotation).cwiseAbs().maxCoeff() < tol &&
         (a.translation - b.translation).norm() < tol * scale;
}

nlohmann::json V(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json M(const RigidTransform& t) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    m.push_back({t.rotation(r, 0), t.rotation(r, 1), t.rotation(r, 2), t.translation(r)});
  return m;
}

}  // namespace

absl::StatusOr<std::vector<RigidTransform>> GroupClosure(
    const std::vector<RigidTransform>& generators, double scale, int max_elements,
    double tolerance) {
  const RigidTransform id;
  std::vector<RigidTransform> out;
  auto known = [&](const RigidTransform& t) {
    if (SameTransform(t, id, scale, tolerance)) return true;
    for (const RigidTransform& e : out)
      if (SameTransform(t, e, scale, tolerance)) return true;
    return false;
  };
  for (const RigidTransform& g : generators)
    if (!known(g)) out.push_back(g);
  for (size_t i = 0; i < out.size(); ++i) {
    for (const RigidTransform& g : generators) {
      const RigidTransform c = out[i].Compose(g);
      if (known(c)) continue;
      out.push_back(c);
      if (static_cast<int>(out.size()) > max_elements)
        return absl::InvalidArgumentError(
            absl::StrCat("group closure exceeds ", max_elements, " elements"));
    }
  }
  return out;
}

void DeriveTruthLists(MechanicalTruth& truth, const Vec3& center, double diagonal) {
  ClassifyOptions o;
  o.zero_angle = 1e-6;
  o.zero_shift = 1e-6;
  truth.mirrors.clear();
  truth.rotoreflections.clear();
  truth.inversion = false;
  std::vector<TrueAxis> axes;
  if (truth.continuous_axis && !truth.axes.empty()) axes.push_back(truth.axes[0]);
  const size_t first_finite = axes.size();
  const double tol = 1e-5 * std::max(diagonal, 1.0);
  auto on_line = [&](const Vec3& p, const Vec3& lp, const Vec3& ld) {
    const Vec3 d = p - lp;
    return (d - d.dot(ld) * ld).norm() < tol;
  };
  auto parallel = [](const Vec3& a, const Vec3& b) { return std::abs(a.dot(b)) > 1 - 1e-9; };
  // Per axis: the smallest angle (rotations) / rotoreflection angle.
  std::vector<double> min_angle;
  std::vector<TrueAxis> roto;
  std::vector<double> roto_angle;
  for (const RigidTransform& e : truth.elements) {
    const IsometryParams p = ClassifyIsometry(e, center, diagonal, o);
    if (p.cls == IsometryClass::kReflection) {
      if (truth.continuous_axis) {
        const TrueAxis& c = truth.axes[0];
        const double off = std::abs((c.point - p.plane_point).dot(p.plane_normal));
        if (std::abs(p.plane_normal.dot(c.direction)) < 1e-9 && off < tol) continue;
      }
      truth.mirrors.push_back({p.plane_point, p.plane_normal});
    } else if (p.cls == IsometryClass::kRotation) {
      if (truth.continuous_axis) {
        const TrueAxis& c = truth.axes[0];
        if (parallel(p.axis_direction, c.direction) && on_line(p.axis_point, c.point, c.direction))
          continue;
        // A half-turn perpendicular to the continuous axis through it.
        const Vec3 n = p.axis_direction.cross(c.direction).normalized();
        if (std::abs(p.axis_direction.dot(c.direction)) < 1e-9 &&
            std::abs((p.axis_point - c.point).dot(n)) < tol)
          continue;
      }
      size_t k = first_finite;
      for (; k < axes.size(); ++k)
        if (parallel(axes[k].direction, p.axis_direction) &&
            on_line(p.axis_point, axes[k].point, axes[k].direction))
          break;
      if (k == axes.size()) {
        axes.push_back({p.axis_point, p.axis_direction, 2});
        min_angle.push_back(p.angle);
      } else {
        min_angle[k - first_finite] = std::min(min_angle[k - first_finite], p.angle);
      }
    } else if (p.cls == IsometryClass::kRotoreflection) {
      if (std::abs(p.angle - M_PI) < 1e-6) {
        truth.inversion = true;
        continue;
      }
      size_t k = 0;
      for (; k < roto.size(); ++k)
        if (parallel(roto[k].direction, p.axis_direction) && (roto[k].point - p.axis_point).norm() < tol)
          break;
      if (k == roto.size()) {
        roto.push_back({p.axis_point, p.axis_direction, 0});
        roto_angle.push_back(p.angle);
      } else {
        roto_angle[k] = std::min(roto_angle[k], p.angle);
      }
    }
  }
  for (size_t k = first_finite; k < axes.size(); ++k)
    axes[k].order = static_cast<int32_t>(std::lround(2 * M_PI / min_angle[k - first_finite]));
  for (size_t k = 0; k < roto.size(); ++k) {
    roto[k].order = static_cast<int32_t>(std::lround(2 * M_PI / roto_angle[k]));
    if (roto[k].order > 2) truth.rotoreflections.push_back(roto[k]);
  }
  truth.axes = axes;
}

double IsometryGap(const RigidTransform& a, const RigidTransform& b, const Vec3& center,
                   double diagonal) {
  const double h = 0.5 * diagonal / std::sqrt(3.0);
  double worst = 0.0;
  for (int i = 0; i < 8; ++i) {
    const Vec3 x = center + h * Vec3(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
    worst = std::max(worst, (a.Apply(x) - b.Apply(x)).norm());
  }
  return worst / diagonal;
}

bool InTrueGroup(const MechanicalTruth& truth, const RigidTransform& t, const Vec3& center,
                 double diagonal, double tolerance) {
  std::vector<RigidTransform> candidates = truth.elements;
  candidates.push_back(RigidTransform());
  for (const RigidTransform& g : candidates) {
    const RigidTransform a = g.Inverse().Compose(t);
    if (!truth.continuous_axis || truth.axes.empty()) {
      if (IsometryGap(a, RigidTransform(), center, diagonal) < tolerance) return true;
      continue;
    }
    if (a.rotation.determinant() < 0) continue;
    const TrueAxis& c = truth.axes[0];
    // The axis points nearest the centre, +- diagonal / 2.
    const Vec3 foot = c.point + (center - c.point).dot(c.direction) * c.direction;
    bool fixed = true;
    for (double s : {-0.5, 0.5}) {
      const Vec3 x = foot + s * diagonal * c.direction;
      if ((a.Apply(x) - x).norm() > tolerance * diagonal) fixed = false;
    }
    if (fixed) return true;
  }
  return false;
}

std::vector<MechanicalPart> MakeMechanicalParts(const MechanicalOptions& options) {
  std::vector<LocalPart> local;
  try {
    Plates(local);
    Flanges(local);
    Gears(local);
    Brackets(local);
    Boxes(local);
    Nuts(local);
    Extrusions(local);
    Revolutions(local);
    Negatives(local);
  } catch (const Standard_Failure&) {
    // A builder failed: the parts built so far are returned; the test
    // checks the count.
  }
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ull + 17);
  std::vector<MechanicalPart> out;
  for (LocalPart& lp : local) {
    const RigidTransform pose = RandomPose(rng);
    out.push_back(Finish(std::move(lp), pose));
  }
  if (options.include_large) out.push_back(MakePocketPlate(10, options.seed));
  return out;
}

MechanicalPart MakePocketPlate(int cells, uint64_t seed) {
  LocalPart lp;
  lp.name = absl::StrCat("pocket-plate-", cells, "x", cells);
  lp.family = "benchmark";
  lp.description = absl::StrCat("square plate with a ", cells, "x", cells,
                                " grid of rectangular pockets on its top");
  lp.schoenflies = "C_4v";
  const double pitch = 16, size = cells * pitch + 8, depth = 4, thick = 10;
  std::vector<TopoDS_Shape> pockets;
  try {
    for (int i = 0; i < cells; ++i)
      for (int j = 0; j < cells; ++j) {
        const double x = (i - 0.5 * (cells - 1)) * pitch, y = (j - 0.5 * (cells - 1)) * pitch;
        pockets.push_back(
            BRepPrimAPI_MakeBox(gp_Pnt(x - 5, y - 5, thick / 2 - depth), 10, 10, depth + 1).Shape());
      }
    lp.shape = Cut(CenteredBox(size, size, thick), pockets);
  } catch (const Standard_Failure&) {
    lp.shape = TopoDS_Shape();
  }
  lp.generators = {RigidTransform::Rotation(Vec3::UnitZ(), M_PI / 2), RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero())};
  std::mt19937_64 rng(seed + 99);
  return Finish(std::move(lp), RandomPose(rng));
}

std::string MechanicalTruthJson(const MechanicalPart& part) {
  const MechanicalTruth& t = part.truth;
  nlohmann::json mirrors = nlohmann::json::array(), axes = nlohmann::json::array(),
                 roto = nlohmann::json::array(), elements = nlohmann::json::array();
  for (const TrueMirror& m : t.mirrors) mirrors.push_back({{"point", V(m.point)}, {"normal", V(m.normal)}});
  for (const TrueAxis& a : t.axes)
    axes.push_back({{"point", V(a.point)}, {"direction", V(a.direction)}, {"order", a.order}});
  for (const TrueAxis& a : t.rotoreflections)
    roto.push_back({{"point", V(a.point)}, {"direction", V(a.direction)}, {"order", a.order}});
  for (const RigidTransform& e : t.elements) elements.push_back(M(e));
  const nlohmann::json j = {{"schema", "isodex.mechanical-truth/1"},
                            {"name", part.name},
                            {"family", part.family},
                            {"description", part.description},
                            {"schoenflies", t.schoenflies},
                            {"center", V(part.center)},
                            {"diagonal", part.diagonal},
                            {"continuous_axis", t.continuous_axis},
                            {"inversion", t.inversion},
                            {"mirrors", mirrors},
                            {"axes", axes},
                            {"rotoreflections", roto},
                            {"pose", M(part.pose)},
                            {"elements", elements}};
  return j.dump(1) + "\n";
}

absl::StatusOr<ParsedMechanicalTruth> ParseMechanicalTruthJson(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return absl::InvalidArgumentError("not a JSON object");
  if (j.value("schema", "") != "isodex.mechanical-truth/1")
    return absl::InvalidArgumentError("schema is not isodex.mechanical-truth/1");
  auto vec = [](const nlohmann::json& v, Vec3& out) {
    if (!v.is_array() || v.size() != 3) return false;
    for (int i = 0; i < 3; ++i) {
      if (!v[i].is_number()) return false;
      out[i] = v[i].get<double>();
    }
    return true;
  };
  auto mat = [](const nlohmann::json& m, RigidTransform& out) {
    if (!m.is_array() || m.size() != 3) return false;
    for (int r = 0; r < 3; ++r) {
      if (!m[r].is_array() || m[r].size() != 4) return false;
      for (int c = 0; c < 4; ++c)
        if (!m[r][c].is_number()) return false;
      for (int c = 0; c < 3; ++c) out.rotation(r, c) = m[r][c].get<double>();
      out.translation(r) = m[r][3].get<double>();
    }
    return true;
  };
  ParsedMechanicalTruth out;
  out.name = j.value("name", "");
  out.family = j.value("family", "");
  if (!j.contains("schoenflies") || !j["schoenflies"].is_string())
    return absl::InvalidArgumentError("missing schoenflies");
  out.truth.schoenflies = j["schoenflies"].get<std::string>();
  if (!j.contains("center") || !vec(j["center"], out.center))
    return absl::InvalidArgumentError("missing or bad center");
  if (!j.contains("diagonal") || !j["diagonal"].is_number() || j["diagonal"].get<double>() <= 0)
    return absl::InvalidArgumentError("missing or bad diagonal");
  out.diagonal = j["diagonal"].get<double>();
  out.truth.continuous_axis = j.value("continuous_axis", false);
  out.truth.inversion = j.value("inversion", false);
  for (const char* key : {"mirrors", "axes", "rotoreflections", "elements"})
    if (!j.contains(key) || !j[key].is_array())
      return absl::InvalidArgumentError(absl::StrCat("missing or bad ", key));
  for (const nlohmann::json& m : j["mirrors"]) {
    TrueMirror tm;
    if (!m.is_object() || !m.contains("point") || !m.contains("normal") ||
        !vec(m["point"], tm.point) || !vec(m["normal"], tm.normal))
      return absl::InvalidArgumentError("bad mirror");
    out.truth.mirrors.push_back(tm);
  }
  for (const char* key : {"axes", "rotoreflections"})
    for (const nlohmann::json& a : j[key]) {
      TrueAxis ta;
      if (!a.is_object() || !a.contains("point") || !a.contains("direction") ||
          !a.contains("order") || !vec(a["point"], ta.point) ||
          !vec(a["direction"], ta.direction) || !a["order"].is_number_integer())
        return absl::InvalidArgumentError(absl::StrCat("bad entry in ", key));
      ta.order = a["order"].get<int32_t>();
      (std::string(key) == "axes" ? out.truth.axes : out.truth.rotoreflections).push_back(ta);
    }
  if (out.truth.continuous_axis && (out.truth.axes.empty() || out.truth.axes[0].order != 0))
    return absl::InvalidArgumentError("continuous_axis without a first axis of order 0");
  for (const nlohmann::json& e : j["elements"]) {
    RigidTransform t;
    if (!mat(e, t)) return absl::InvalidArgumentError("bad element matrix");
    out.truth.elements.push_back(t);
  }
  return out;
}

}  // namespace isodex
