// The generated mechanical parts and their true symmetry (issue 9): every
// true group element maps points of the surface onto the surface, and
// isometries outside the group do not. A wrong truth fails here.
#include "eval/models/mechanical_parts.h"
#include "tests/util/surface_probe.h"

#include <BRepBndLib.hxx>
#include <BRepCheck_Analyzer.hxx>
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
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <regex>
#include <set>

namespace isodex {
namespace {

// Group order implied by a Schoenflies symbol (finite part only: for
// C_inf_v and D_inf_h the finite subgroup the truth lists: C_s, a mirror
// containing the axis; D_2h for D_inf_h).
int ExpectedOrder(const std::string& s) {
  if (s == "C_1") return 1;
  if (s == "C_s" || s == "C_i") return 2;
  if (s == "O_h") return 48;
  if (s == "C_inf_v") return 2;
  if (s == "D_inf_h") return 8;  // D_2h
  std::smatch m;
  if (std::regex_match(s, m, std::regex("([CD])_([0-9]+)([hvd]?)"))) {
    const int n = std::stoi(m[2]);
    const int base = m[1] == "C" ? n : 2 * n;
    return m[3].length() ? 2 * base : base;
  }
  return -1;
}

const std::vector<MechanicalPart>& Parts() {
  static const std::vector<MechanicalPart> parts = MakeMechanicalParts({});
  return parts;
}

TEST(MechanicalPartsTest, SetCoversEveryFamilyWithValidSolids) {
  const std::vector<MechanicalPart>& parts = Parts();
  EXPECT_GE(parts.size(), 35u);
  std::set<std::string> names;
  std::map<std::string, int> families;
  for (const MechanicalPart& p : parts) {
    SCOPED_TRACE(p.name);
    EXPECT_TRUE(names.insert(p.name).second) << "duplicate name";
    ++families[p.family];
    ASSERT_FALSE(p.shape.IsNull());
    EXPECT_TRUE(BRepCheck_Analyzer(p.shape).IsValid());
    EXPECT_GT(p.diagonal, 10.0);
    // Posed: the pose is not a multiple of 90 degrees about anything.
    EXPECT_LT(p.pose.rotation.cwiseAbs().maxCoeff(), 0.999);
  }
  for (const char* f : {"plate", "flange", "gear", "bracket", "box", "nut", "extrusion",
                        "revolution", "negative"})
    EXPECT_GE(families[f], 2) << f;
  EXPECT_GE(families["flange"], 8);
}

TEST(MechanicalPartsTest, GroupOrderMatchesSchoenfliesSymbol) {
  for (const MechanicalPart& p : Parts()) {
    SCOPED_TRACE(p.name + " " + p.truth.schoenflies);
    EXPECT_EQ(static_cast<int>(p.truth.elements.size()) + 1, ExpectedOrder(p.truth.schoenflies));
    EXPECT_EQ(p.truth.continuous_axis, p.truth.schoenflies.find("inf") != std::string::npos);
  }
}

TEST(MechanicalPartsTest, DerivedListsMatchKnownGroups) {
  std::map<std::string, const MechanicalPart*> by_name;
  for (const MechanicalPart& p : Parts()) by_name[p.name] = &p;
  auto check = [&](const std::string& name, size_t mirrors, std::vector<int> orders,
                   bool inversion) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(by_name.count(name));
    const MechanicalTruth& t = by_name[name]->truth;
    EXPECT_EQ(t.mirrors.size(), mirrors);
    std::vector<int> got;
    for (const TrueAxis& a : t.axes) got.push_back(a.order);
    std::sort(got.begin(), got.end());
    std::sort(orders.begin(), orders.end());
    EXPECT_EQ(got, orders);
    EXPECT_EQ(t.inversion, inversion);
  };
  check("flange-n6", 7, {6, 2, 2, 2, 2, 2, 2}, true);
  check("flange-n5", 6, {5, 2, 2, 2, 2, 2}, false);
  check("flange-n5-hub", 5, {5}, false);
  check("cube-fillet-all", 9, {4, 4, 4, 3, 3, 3, 3, 2, 2, 2, 2, 2, 2}, true);
  check("box-fillet-diagonal", 1, {2}, true);
  check("bracket-equal", 2, {2}, false);
  check("washer", 1, {0}, true);         // the mid-plane; the axis continuous
  check("shaft-stepped", 0, {0}, false);
  check("negative-box-holes", 0, {}, false);
  // D_nh with even n: S_n about the principal axis (n > 2); D_4h: S_4.
  EXPECT_EQ(by_name["plate-grid-4x4-square"]->truth.rotoreflections.size(), 1u);
  EXPECT_EQ(by_name["plate-grid-4x4-square"]->truth.rotoreflections[0].order, 4);
}

// Every true element maps surface points onto the surface (within 1e-6 of
// the diagonal); a rotation by a wrong angle about the principal axis, a
// generic rotation and a mirror in a tilted plane do not.
TEST(MechanicalPartsTest, TrueSymmetriesMapTheSurfaceOntoItself) {
  for (const MechanicalPart& p : Parts()) {
    SCOPED_TRACE(p.name);
    ASSERT_FALSE(p.shape.IsNull());
    const double tol = 1e-6 * p.diagonal;
    SurfaceProbe probe(p.shape, tol);
    const std::vector<Vec3> points = SurfacePoints(p.shape, p.diagonal, 150);
    ASSERT_GE(points.size(), 140u);
    for (const Vec3& x : points) ASSERT_TRUE(probe.OnSurface(x)) << "sample not on surface";
    std::vector<RigidTransform> elements = p.truth.elements;
    if (p.truth.continuous_axis) {
      // Some rotations about the continuous axis, and those composed with
      // the finite part.
      const TrueAxis& a = p.truth.axes[0];
      for (double deg : {13.0, 101.0}) {
        const RigidTransform rot = RigidTransform::Rotation(a.direction, deg * M_PI / 180, a.point);
        elements.push_back(rot);
        for (const RigidTransform& g : p.truth.elements) elements.push_back(rot.Compose(g));
      }
    }
    // A 96-element group gets a subset of elements (every third) to keep
    // the test short; the generators are always among the first.
    const size_t step = elements.size() > 48 ? 3 : 1;
    for (size_t e = 0; e < elements.size(); e += step) {
      int off = 0;
      for (const Vec3& x : points)
        if (!probe.OnSurface(elements[e].Apply(x))) ++off;
      EXPECT_EQ(off, 0) << "element " << e << " of " << p.truth.schoenflies;
    }
    // Non-symmetries.
    std::vector<RigidTransform> wrong;
    const Vec3 c = p.center;
    auto rot = [&](const Vec3& axis, const Vec3& through, double deg) {
      return RigidTransform::Rotation(axis, deg * M_PI / 180, through);
    };
    wrong.push_back(rot(Vec3(0.3, -0.5, 0.8), c, 37));
    const Vec3 n = Vec3(0.6, 0.2, -0.77).normalized();
    wrong.push_back(RigidTransform::Mirror(n, n.dot(c)));
    // The principal axis (largest finite order) turned by half its angle
    // plus 5 degrees: only the faces that break the continuous symmetry
    // (holes, teeth, flats) move off, so fewer points.
    const TrueAxis* principal = nullptr;
    for (const TrueAxis& a : p.truth.axes)
      if (a.order > 1 && (principal == nullptr || a.order > principal->order)) principal = &a;
    if (principal != nullptr)
      wrong.push_back(rot(principal->direction, principal->point, 180.0 / principal->order + 5));
    for (size_t w = 0; w < wrong.size(); ++w) {
      int off = 0;
      for (const Vec3& x : points)
        if (!probe.OnSurface(wrong[w].Apply(x))) ++off;
      EXPECT_GT(off, w < 2 ? static_cast<int>(points.size()) / 5 : 2) << "non-symmetry " << w;
      EXPECT_FALSE(InTrueGroup(p.truth, wrong[w], p.center, p.diagonal)) << "non-symmetry " << w;
    }
    for (const RigidTransform& g : p.truth.elements)
      EXPECT_TRUE(InTrueGroup(p.truth, g, p.center, p.diagonal));
  }
}

TEST(MechanicalPartsTest, PocketPlateHasAboutFiveHundredFaces) {
  const MechanicalPart p = MakePocketPlate(10, 1);
  ASSERT_FALSE(p.shape.IsNull());
  TopTools_IndexedMapOfShape m;
  TopExp::MapShapes(p.shape, TopAbs_FACE, m);
  EXPECT_GE(m.Extent(), 450);
  EXPECT_LE(m.Extent(), 550);
  EXPECT_EQ(p.truth.schoenflies, "C_4v");
  EXPECT_EQ(p.truth.elements.size(), 7u);
}

TEST(MechanicalPartsTest, TruthJsonRoundTrips) {
  for (const MechanicalPart& p : Parts()) {
    SCOPED_TRACE(p.name);
    absl::StatusOr<ParsedMechanicalTruth> back = ParseMechanicalTruthJson(MechanicalTruthJson(p));
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->name, p.name);
    EXPECT_EQ(back->truth.schoenflies, p.truth.schoenflies);
    EXPECT_EQ(back->truth.elements.size(), p.truth.elements.size());
    EXPECT_EQ(back->truth.mirrors.size(), p.truth.mirrors.size());
    EXPECT_EQ(back->truth.axes.size(), p.truth.axes.size());
    EXPECT_NEAR(back->diagonal, p.diagonal, 1e-9);
  }
  EXPECT_FALSE(ParseMechanicalTruthJson("{}").ok());
  EXPECT_FALSE(ParseMechanicalTruthJson("not json").ok());
  EXPECT_FALSE(ParseMechanicalTruthJson(R"({"schema":"isodex.mechanical-truth/1"})").ok());
}

TEST(MechanicalPartsTest, PosesDependOnTheSeed) {
  MechanicalOptions o;
  o.seed = 2;
  const std::vector<MechanicalPart> other = MakeMechanicalParts(o);
  ASSERT_EQ(other.size(), Parts().size());
  EXPECT_GT((other[0].pose.rotation - Parts()[0].pose.rotation).norm(), 1e-3);
}

}  // namespace
}  // namespace isodex
