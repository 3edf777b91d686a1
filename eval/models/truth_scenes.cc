#include "eval/models/truth_scenes.h"

#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepTools.hxx>
#include <BRep_Tool.hxx>
#include <Geom_BSplineSurface.hxx>
#include <TopExp.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "eval/models/shapes.h"

namespace isodex {
namespace {

constexpr double kSize = 40.0;  // patch extent, mm

// The rotation about the line along `axis` through the origin, then the
// shift `shift` (a screw when the shift is along the axis).
RigidTransform Screw(const Vec3& axis, double angle, const Vec3& shift) {
  RigidTransform t = RigidTransform::Rotation(axis, angle);
  t.translation = shift;
  return t;
}

RigidTransform RandomPose(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  RigidTransform t;
  t.rotation = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  t.translation = Vec3(g(rng), g(rng), g(rng)) * 50.0;
  return t;
}

int FaceCount(const TopoDS_Shape& s) {
  TopTools_IndexedMapOfShape m;
  TopExp::MapShapes(s, TopAbs_FACE, m);
  return m.Extent();
}

// A free-form patch, optionally split into three sewn faces.
TopoDS_Shape MakePatch(uint64_t seed, bool three_faces) {
  const TopoDS_Face face = shapes::FreeFormPatch(kSize, 0.75 * kSize, 0.25 * kSize, seed);
  if (!three_faces) return face;
  Handle(Geom_Surface) surface = BRep_Tool::Surface(face);
  std::vector<TopoDS_Shape> parts;
  for (int k = 0; k < 3; ++k)
    parts.push_back(BRepBuilderAPI_MakeFace(surface, k / 3.0, (k + 1) / 3.0, 0.0, 1.0, 1e-7).Face());
  return shapes::Sew(parts);
}

// The same geometry with another parameterisation (u reversed and/or u, v
// swapped); the face is reversed where that flips Su x Sv, so the normal
// stays. Only for single-face patches.
TopoDS_Shape Reparameterise(const TopoDS_Shape& shape, int variant) {
  TopTools_IndexedMapOfShape m;
  TopExp::MapShapes(shape, TopAbs_FACE, m);
  if (m.Extent() != 1 || variant == 0) return shape;
  const TopoDS_Face face = TopoDS::Face(m(1));
  Handle(Geom_BSplineSurface) s =
      Handle(Geom_BSplineSurface)::DownCast(BRep_Tool::Surface(face)->Copy());
  if (s.IsNull()) return shape;
  bool flipped = face.Orientation() == TopAbs_REVERSED;
  if (variant & 1) {
    s->UReverse();
    flipped = !flipped;
  }
  if (variant & 2) {
    s->ExchangeUV();
    flipped = !flipped;
  }
  TopoDS_Face out = BRepBuilderAPI_MakeFace(s, 1e-7).Face();
  if (flipped) out.Reverse();
  return out;
}

// The same geometry with its normal the other way: for copy k of a single
// B-spline face, odd k reverse the surface's u (the face keeps its
// orientation flag, so Su x Sv, and the normal, turn over), even k the
// face (TopoDS Reversed); several faces are reversed as a whole.
TopoDS_Shape Flip(const TopoDS_Shape& shape, int k) {
  TopTools_IndexedMapOfShape m;
  TopExp::MapShapes(shape, TopAbs_FACE, m);
  if (m.Extent() == 1 && k % 2 == 1) {
    const TopoDS_Face face = TopoDS::Face(m(1));
    Handle(Geom_BSplineSurface) s =
        Handle(Geom_BSplineSurface)::DownCast(BRep_Tool::Surface(face)->Copy());
    if (!s.IsNull()) {
      s->UReverse();
      TopoDS_Face out = BRepBuilderAPI_MakeFace(s, 1e-7).Face();
      if (face.Orientation() == TopAbs_REVERSED) out.Reverse();
      return out;
    }
  }
  return shape.Reversed();
}

// Deforms every B-spline face smoothly: control points move along z (the
// patch's height axis) by amount * sin(pi x / L + a) cos(0.8 pi y / L + b),
// random phases. A smooth field keeps the copy an approximate copy in the
// sense that matters (positions and curvatures close); moving each control
// point independently would change curvatures by far more than a fraction
// of a percent. Every face gets the same field, so faces cut from one
// surface stay edge-compatible and sew again.
TopoDS_Shape Perturb(const TopoDS_Shape& shape, double amount, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2 * M_PI);
  const double a = phase(rng), b = phase(rng);
  TopTools_IndexedMapOfShape m;
  TopExp::MapShapes(shape, TopAbs_FACE, m);
  std::vector<TopoDS_Shape> faces;
  for (int i = 1; i <= m.Extent(); ++i) {
    const TopoDS_Face face = TopoDS::Face(m(i));
    Handle(Geom_BSplineSurface) s =
        Handle(Geom_BSplineSurface)::DownCast(BRep_Tool::Surface(face)->Copy());
    if (s.IsNull()) {
      faces.push_back(face);
      continue;
    }
    for (int pu = 1; pu <= s->NbUPoles(); ++pu)
      for (int pv = 1; pv <= s->NbVPoles(); ++pv) {
        const gp_Pnt p = s->Pole(pu, pv);
        const double dz = amount * std::sin(M_PI * p.X() / kSize + a) *
                          std::cos(0.8 * M_PI * p.Y() / kSize + b);
        s->SetPole(pu, pv, gp_Pnt(p.X(), p.Y(), p.Z() + dz));
      }
    double u0, u1, v0, v1;
    BRepTools::UVBounds(face, u0, u1, v0, v1);
    TopoDS_Face out = BRepBuilderAPI_MakeFace(s, u0, u1, v0, v1, 1e-7).Face();
    if (face.Orientation() == TopAbs_REVERSED) out.Reverse();
    faces.push_back(out);
  }
  return faces.size() == 1 ? faces[0] : shapes::Sew(faces);
}

IsometryClass ClassOf(const RigidTransform& t, double diagonal) {
  ClassifyOptions o;
  o.zero_angle = 1e-9;
  o.zero_shift = 1e-9;
  return ClassifyIsometry(t, Vec3::Zero(), diagonal, o).cls;
}

// Builds a scene from a base patch and copies base_k = copies[k](base)
// (copies[0] is the identity), with the given true symmetries between
// copies: (transform, source copies, target copies).
struct CopyMap {
  RigidTransform transform;
  std::vector<std::pair<int, int>> copy_pairs;  // (source copy, target copy)
};

// How the copies of a scene differ from the base patch.
struct CopyStyle {
  bool approximate = false;     // perturbed
  bool reparameterise = false;  // another parameterisation, same normal
  bool flipped = false;         // the normal the other way (Flip)
};

TruthScene Assemble(const std::string& name, const std::string& family,
                    const TopoDS_Shape& base, const std::vector<RigidTransform>& copies,
                    const std::vector<CopyMap>& maps, std::mt19937_64& rng, double perturbation,
                    const CopyStyle& style) {
  TruthScene scene;
  scene.name = name;
  scene.family = family;
  scene.approximate = style.approximate;
  scene.flipped = style.flipped;
  const RigidTransform pose = RandomPose(rng);
  const int per_copy = FaceCount(base);
  std::vector<TopoDS_Shape> pieces;
  for (size_t k = 0; k < copies.size(); ++k) {
    TopoDS_Shape piece = base;
    if (k > 0 && style.approximate) piece = Perturb(piece, perturbation * kSize, rng());
    if (k > 0 && style.reparameterise) piece = Reparameterise(piece, static_cast<int>(k % 4));
    if (k > 0 && style.flipped) piece = Flip(piece, static_cast<int>(k));
    pieces.push_back(shapes::Transformed(piece, pose.Compose(copies[k])));
  }
  scene.shape = shapes::Compound(pieces);
  const double n = static_cast<double>(copies.size());
  for (const CopyMap& m : maps) {
    TrueSymmetry t;
    // In the posed scene: pose * m * pose^-1.
    t.transform = pose.Compose(m.transform).Compose(pose.Inverse());
    t.cls = ClassOf(t.transform, 100.0);
    std::vector<bool> touched(copies.size(), false);
    for (const auto& [src, dst] : m.copy_pairs) {
      for (int f = 0; f < per_copy; ++f) {
        t.faces_a.push_back(src * per_copy + f);
        t.faces_b.push_back(dst * per_copy + f);
      }
      touched[src] = touched[dst] = true;
    }
    int count = 0;
    for (bool b : touched) count += b;
    t.coverage = count / n;
    scene.symmetries.push_back(std::move(t));
  }
  return scene;
}

}  // namespace

std::vector<TruthScene> MakeTruthScenes(const SceneOptions& options) {
  std::vector<TruthScene> scenes;
  std::mt19937_64 rng(options.seed);
  // (tag, approximate, flipped, step)
  std::vector<std::tuple<std::string, bool, bool, bool>> variants;
  if (options.exact) variants.push_back({"exact", false, false, false});
  if (options.approximate) variants.push_back({"approx", true, false, false});
  if (options.flipped) variants.push_back({"flipped", false, true, false});
  if (options.flipped_step) variants.push_back({"flipstep", false, true, true});
  const RigidTransform id;
  // The flipped scenes (and those written as STEP) draw from their own
  // generators, so that adding them left the other scenes as they were.
  std::mt19937_64 flipped_rng(options.seed + 0x9E3779B97F4A7C15ull);
  std::mt19937_64 step_rng(options.seed + 2 * 0x9E3779B97F4A7C15ull);
  for (const auto& [tag, approx, flip, step] : variants) {
    std::mt19937_64& gen = step ? step_rng : flip ? flipped_rng : rng;
    const size_t variant_start = scenes.size();
    for (bool three : {false, true}) {
      const std::string faces = three ? "3face" : "1face";
      const uint64_t patch_seed = gen();
      const TopoDS_Shape base = MakePatch(patch_seed, three);
      CopyStyle style;
      style.approximate = approx;
      style.reparameterise = !three && !flip;
      style.flipped = flip;
      // Mirror: copy 1 = mirror in x = 50 of the patch.
      {
        const RigidTransform m = RigidTransform::Mirror(Vec3::UnitX(), 50.0);
        scenes.push_back(Assemble(absl::StrCat("mirror-", faces, "-", tag), "mirror", base,
                                  {id, m}, {{m, {{0, 1}}}}, gen, options.perturbation, style));
      }
      // Rotation: n copies about z, the patch moved off the axis.
      for (int n : {3, 4, 6}) {
        const RigidTransform off{Mat3::Identity(), Vec3(35, -15, 0)};
        std::vector<RigidTransform> copies;
        for (int k = 0; k < n; ++k) copies.push_back(RigidTransform::Rotation(Vec3::UnitZ(), 2 * M_PI * k / n).Compose(off));
        std::vector<CopyMap> maps;
        for (int k = 1; k <= n / 2; ++k) {
          CopyMap m{RigidTransform::Rotation(Vec3::UnitZ(), 2 * M_PI * k / n), {}};
          for (int c = 0; c < n; ++c) m.copy_pairs.push_back({c, (c + k) % n});
          maps.push_back(m);
        }
        // The base patch itself sits off the axis: rebase copies on `off`.
        scenes.push_back(Assemble(absl::StrCat("rotation", n, "-", faces, "-", tag), "rotation",
                                  base, copies, maps, gen, options.perturbation, style));
      }
      // Linear pattern: 4 copies 55 mm apart along x.
      {
        const int count = 4;
        const Vec3 step(55, 0, 0);
        std::vector<RigidTransform> copies;
        for (int k = 0; k < count; ++k) copies.push_back({Mat3::Identity(), k * step});
        std::vector<CopyMap> maps;
        for (int k = 1; k < count; ++k) {
          CopyMap m{{Mat3::Identity(), k * step}, {}};
          for (int c = 0; c + k < count; ++c) m.copy_pairs.push_back({c, c + k});
          maps.push_back(m);
        }
        scenes.push_back(Assemble(absl::StrCat("translation4-", faces, "-", tag), "translation",
                                  base, copies, maps, gen, options.perturbation, style));
      }
      // Screw: rotation by 70 degrees about z with a 45 mm shift along it.
      {
        const RigidTransform off{Mat3::Identity(), Vec3(30, -10, 0)};
        const RigidTransform s = Screw(Vec3::UnitZ(), 70 * M_PI / 180, Vec3(0, 0, 45));
        scenes.push_back(Assemble(absl::StrCat("screw-", faces, "-", tag), "screw", base,
                                  {off, s.Compose(off)}, {{s, {{0, 1}}}}, gen,
                                  options.perturbation, style));
      }
      // Glide: mirror in y = 0 then a 60 mm shift along x.
      {
        const RigidTransform g =
            RigidTransform{Mat3::Identity(), Vec3(60, 0, 0)}.Compose(RigidTransform::Mirror(Vec3::UnitY(), -5.0));
        scenes.push_back(Assemble(absl::StrCat("glide-", faces, "-", tag), "glide", base,
                                  {id, g}, {{g, {{0, 1}}}}, gen, options.perturbation, style));
      }
      // Rotoreflection: rotation by 90 degrees about z, then mirror in z = 0.
      {
        const RigidTransform off{Mat3::Identity(), Vec3(30, -10, 15)};
        const RigidTransform r =
            RigidTransform::Mirror(Vec3::UnitZ(), 0.0).Compose(RigidTransform::Rotation(Vec3::UnitZ(), M_PI / 2));
        scenes.push_back(Assemble(absl::StrCat("rotoreflection-", faces, "-", tag),
                                  "rotoreflection", base, {off, r.Compose(off)},
                                  {{r, {{0, 1}}}}, gen, options.perturbation, style));
      }
    }
    for (size_t k = variant_start; k < scenes.size(); ++k) scenes[k].step = step;
  }
  if (options.negatives) {
    for (int k = 0; k < 4; ++k) {
      // Unrelated patches side by side: nothing to find.
      std::vector<RigidTransform> copies;
      TruthScene scene;
      scene.name = absl::StrCat("negative", k + 1);
      scene.family = "negative";
      const RigidTransform pose = RandomPose(rng);
      std::vector<TopoDS_Shape> pieces;
      for (int c = 0; c < 1 + k % 3; ++c)
        pieces.push_back(shapes::Transformed(MakePatch(rng(), c == 1),
                                             pose.Compose({Mat3::Identity(), Vec3(55.0 * c, 0, 0)})));
      scene.shape = shapes::Compound(pieces);
      scenes.push_back(std::move(scene));
    }
  }
  return scenes;
}

std::string TruthJson(const TruthScene& scene) {
  nlohmann::json j;
  j["schema"] = "isodex.truth/1";
  j["name"] = scene.name;
  j["family"] = scene.family;
  j["approximate"] = scene.approximate;
  j["flipped"] = scene.flipped;
  j["step"] = scene.step;
  nlohmann::json list = nlohmann::json::array();
  for (const TrueSymmetry& t : scene.symmetries) {
    nlohmann::json m = nlohmann::json::array();
    for (int r = 0; r < 3; ++r)
      m.push_back({t.transform.rotation(r, 0), t.transform.rotation(r, 1),
                   t.transform.rotation(r, 2), t.transform.translation(r)});
    list.push_back({{"class", std::string(IsometryClassName(t.cls))},
                    {"matrix", m},
                    {"faces_a", t.faces_a},
                    {"faces_b", t.faces_b},
                    {"coverage", t.coverage}});
  }
  j["symmetries"] = list;
  return j.dump(2) + "\n";
}

}  // namespace isodex
