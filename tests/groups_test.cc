// Symmetry groups from exact constructed symmetries: cyclic groups C_n,
// dihedral groups (mirrors through the axis, or perpendicular half-turns),
// linear patterns, lone mirrors, revolutions and extrusions, and no group
// from unrelated isometries.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/detection.h"
#include "core/isometry.h"
#include "core/model_info.h"
#include "core/symmetry_groups.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDiagonal = 10.0;
const Vec3 kCentroid(0.4, -0.3, 0.2);

// A tilted axis through a point off the origin.
const Vec3 kAxisPoint(1.0, 2.0, -0.5);
const Vec3 kAxis = Vec3(0.3, -0.2, 1.0).normalized();

// Appends the symmetry of `t` with the next id.
void Add(const RigidTransform& t, std::vector<Symmetry>* out,
         double coverage = 1.0) {
  Symmetry s;
  s.id = static_cast<int32_t>(out->size());
  s.transform = t;
  s.params = ClassifyIsometry(t, kCentroid, kDiagonal);
  s.coverage = coverage;
  out->push_back(s);
}

// Two unit vectors perpendicular to kAxis and to each other.
Vec3 Perpendicular(double angle) {
  const Vec3 e1 = kAxis.unitOrthogonal();
  const Vec3 e2 = kAxis.cross(e1);
  return std::cos(angle) * e1 + std::sin(angle) * e2;
}

std::vector<int32_t> Ids(int32_t n) {
  std::vector<int32_t> ids(n);
  for (int32_t i = 0; i < n; ++i) ids[i] = i;
  return ids;
}

// The rotations k 360/n, k = 1..floor(n/2) (the others are their inverses).
void AddCyclic(int n, std::vector<Symmetry>* out) {
  for (int k = 1; k <= n / 2; ++k)
    Add(RigidTransform::Rotation(kAxis, 2.0 * kPi * k / n, kAxisPoint), out);
}

void ExpectAxis(const SymmetryGroup& g) {
  EXPECT_NEAR(std::abs(g.axis_direction.dot(kAxis)), 1.0, 1e-9);
  // On the axis, and the point of it nearest the centroid.
  EXPECT_NEAR((g.axis_point - kAxisPoint).cross(kAxis).norm(), 0.0, 1e-9);
  EXPECT_NEAR((kCentroid - g.axis_point).dot(kAxis), 0.0, 1e-9);
}

TEST(GroupTypeNameTest, Names) {
  EXPECT_EQ(GroupTypeName(GroupType::kMirror), "mirror");
  EXPECT_EQ(GroupTypeName(GroupType::kCyclic), "cyclic");
  EXPECT_EQ(GroupTypeName(GroupType::kDihedral), "dihedral");
  EXPECT_EQ(GroupTypeName(GroupType::kLinearPattern), "linear_pattern");
  EXPECT_EQ(GroupTypeName(GroupType::kRevolution), "revolution");
  EXPECT_EQ(GroupTypeName(GroupType::kExtrusion), "extrusion");
}

TEST(SymmetryGroupsTest, CyclicGroupsOfOrderTwoToEight) {
  for (int n = 2; n <= 8; ++n) {
    SCOPED_TRACE(n);
    std::vector<Symmetry> symmetries;
    AddCyclic(n, &symmetries);
    const std::vector<SymmetryGroup> groups =
        FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
    ASSERT_EQ(groups.size(), 1u);
    EXPECT_EQ(groups[0].type, GroupType::kCyclic);
    EXPECT_EQ(groups[0].order, n);
    EXPECT_EQ(groups[0].members, Ids(n / 2));
    ExpectAxis(groups[0]);
  }
}

TEST(SymmetryGroupsTest, OrderFromPartialMembers) {
  // A lone rotation generates its group: 90 -> C_4, 144 -> C_5 (2 x 72),
  // 120 -> C_3, 180 -> C_2.
  const std::vector<std::pair<double, int>> cases = {
      {90.0, 4}, {144.0, 5}, {120.0, 3}, {180.0, 2}, {72.0, 5}};
  for (const auto& [degrees, order] : cases) {
    SCOPED_TRACE(degrees);
    std::vector<Symmetry> symmetries;
    Add(RigidTransform::Rotation(kAxis, degrees * kPi / 180.0, kAxisPoint), &symmetries);
    const std::vector<SymmetryGroup> groups =
        FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
    ASSERT_EQ(groups.size(), 1u);
    EXPECT_EQ(groups[0].type, GroupType::kCyclic);
    EXPECT_EQ(groups[0].order, order);
  }
}

TEST(SymmetryGroupsTest, ToleratesSmallAngleAndAxisErrors) {
  std::vector<Symmetry> symmetries;
  const int n = 6;
  for (int k = 1; k <= n / 2; ++k) {
    // 0.2 degree angle error, axis tilted by 0.1 degree, shifted by 0.1%.
    const Vec3 axis =
        (kAxis + 0.0017 * Perpendicular(k)).normalized();
    const Vec3 point = kAxisPoint + 0.001 * kDiagonal * Perpendicular(2.0 * k);
    Add(RigidTransform::Rotation(axis, 2.0 * kPi * k / n + 0.0035 * (k % 2 ? 1 : -1), point),
        &symmetries);
  }
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].type, GroupType::kCyclic);
  EXPECT_EQ(groups[0].order, n);
  EXPECT_EQ(groups[0].members, Ids(3));
}

TEST(SymmetryGroupsTest, DihedralFromMirrorsThroughTheAxis) {
  for (int n = 2; n <= 8; ++n) {
    SCOPED_TRACE(n);
    std::vector<Symmetry> symmetries;
    AddCyclic(n, &symmetries);
    // n mirror planes containing the axis, pi/n apart.
    for (int k = 0; k < n; ++k)
      Add(RigidTransform::Mirror(Perpendicular(kPi * k / n), kAxisPoint), &symmetries);
    const std::vector<SymmetryGroup> groups =
        FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
    ASSERT_EQ(groups.size(), 1u);
    EXPECT_EQ(groups[0].type, GroupType::kDihedral);
    EXPECT_EQ(groups[0].order, n);
    EXPECT_EQ(groups[0].members, Ids(n / 2 + n));
    ExpectAxis(groups[0]);
  }
}

TEST(SymmetryGroupsTest, DihedralFromPerpendicularHalfTurns) {
  for (int n = 3; n <= 8; ++n) {
    SCOPED_TRACE(n);
    std::vector<Symmetry> symmetries;
    AddCyclic(n, &symmetries);
    // n half-turn axes perpendicular to the axis, through a point of it.
    for (int k = 0; k < n; ++k)
      Add(RigidTransform::Rotation(Perpendicular(kPi * k / n), kPi, kAxisPoint + 0.7 * kAxis),
          &symmetries);
    const std::vector<SymmetryGroup> groups =
        FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
    ASSERT_EQ(groups.size(), 1u);
    EXPECT_EQ(groups[0].type, GroupType::kDihedral);
    EXPECT_EQ(groups[0].order, n);
    EXPECT_EQ(groups[0].members, Ids(n / 2 + n));
    ExpectAxis(groups[0]);
  }
}

TEST(SymmetryGroupsTest, LoneHalfTurnWithMirrorIsDihedral) {
  std::vector<Symmetry> symmetries;
  Add(RigidTransform::Rotation(kAxis, kPi, kAxisPoint), &symmetries);
  Add(RigidTransform::Mirror(Perpendicular(0.3), kAxisPoint), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].type, GroupType::kDihedral);
  EXPECT_EQ(groups[0].order, 2);
  EXPECT_EQ(groups[0].members, Ids(2));
}

TEST(SymmetryGroupsTest, LinearPatternsOfTwoToSix) {
  const Vec3 step(2.0, -1.0, 0.5);
  for (int count = 2; count <= 6; ++count) {
    SCOPED_TRACE(count);
    std::vector<Symmetry> symmetries;
    // The translations between copies, in either direction.
    for (int k = 1; k < count; ++k)
      Add(RigidTransform::Translation((k % 2 ? 1.0 : -1.0) * k * step), &symmetries);
    const std::vector<SymmetryGroup> groups =
        FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
    ASSERT_EQ(groups.size(), 1u);
    EXPECT_EQ(groups[0].type, GroupType::kLinearPattern);
    EXPECT_EQ(groups[0].order, count);
    EXPECT_EQ(groups[0].members, Ids(count - 1));
    // The step up to sign, signed by the direction rule (+x largest).
    EXPECT_NEAR((groups[0].step - step).norm(), 0.0, 1e-12);
  }
}

TEST(SymmetryGroupsTest, LinearPatternWithMissingMultiple) {
  // Steps 1 and 3 found, 2 missed: still one pattern of 4 copies.
  std::vector<Symmetry> symmetries;
  const Vec3 step(0.0, 0.8, 0.0);
  Add(RigidTransform::Translation(step), &symmetries);
  Add(RigidTransform::Translation(3.0 * step), &symmetries);
  // A different step along another direction: its own pattern.
  Add(RigidTransform::Translation(Vec3(0.0, 0.0, 1.3)), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].type, GroupType::kLinearPattern);
  EXPECT_EQ(groups[0].order, 4);
  EXPECT_EQ(groups[0].members, (std::vector<int32_t>{0, 1}));
  EXPECT_EQ(groups[1].order, 2);
  EXPECT_EQ(groups[1].members, (std::vector<int32_t>{2}));
  EXPECT_NEAR((groups[1].step - Vec3(0, 0, 1.3)).norm(), 0.0, 1e-12);
}

TEST(SymmetryGroupsTest, LoneMirror) {
  std::vector<Symmetry> symmetries;
  Add(RigidTransform::Mirror(Vec3(1.0, 0.2, -0.1), Vec3(0.5, 0.0, 0.0)), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].type, GroupType::kMirror);
  EXPECT_EQ(groups[0].order, 2);
  EXPECT_EQ(groups[0].members, Ids(1));
}

TEST(SymmetryGroupsTest, MirrorNotContainingTheAxisStaysApart) {
  // C_4 plus a mirror normal to the axis (C_4h): cyclic + mirror.
  std::vector<Symmetry> symmetries;
  AddCyclic(4, &symmetries);
  Add(RigidTransform::Mirror(kAxis, kAxisPoint), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].type, GroupType::kCyclic);
  EXPECT_EQ(groups[0].order, 4);
  EXPECT_EQ(groups[0].members, Ids(2));
  EXPECT_EQ(groups[1].type, GroupType::kMirror);
  EXPECT_EQ(groups[1].members, (std::vector<int32_t>{2}));
}

TEST(SymmetryGroupsTest, NoGroupFromUnrelatedSymmetries) {
  std::vector<Symmetry> symmetries;
  // Rotations by angles that are no multiple of 360/n for a small n.
  Add(RigidTransform::Rotation(kAxis, 37.0 * kPi / 180.0, kAxisPoint), &symmetries);
  Add(RigidTransform::Rotation(Vec3(1, 1, 0), 53.0 * kPi / 180.0, Vec3(-2, 1, 0)), &symmetries);
  // A screw, a glide reflection, a rotoreflection.
  RigidTransform screw = RigidTransform::Rotation(kAxis, kPi / 2, kAxisPoint);
  screw.translation += 1.5 * kAxis;
  Add(screw, &symmetries);
  RigidTransform glide = RigidTransform::Mirror(Vec3::UnitX(), Vec3::Zero());
  glide.translation += Vec3(0, 2, 0);
  Add(glide, &symmetries);
  const RigidTransform roto = RigidTransform::Rotation(kAxis, kPi / 3, kAxisPoint)
                                  .Compose(RigidTransform::Mirror(kAxis, kAxisPoint));
  Add(roto, &symmetries);
  ASSERT_EQ(symmetries[2].params.cls, IsometryClass::kScrew);
  ASSERT_EQ(symmetries[3].params.cls, IsometryClass::kGlideReflection);
  ASSERT_EQ(symmetries[4].params.cls, IsometryClass::kRotoreflection);
  EXPECT_TRUE(FindSymmetryGroups(symmetries, kCentroid, kDiagonal).empty());
}

TEST(SymmetryGroupsTest, UnrelatedRotationOnTheSameAxisIsLeftOut) {
  std::vector<Symmetry> symmetries;
  AddCyclic(4, &symmetries);
  Add(RigidTransform::Rotation(kAxis, 37.0 * kPi / 180.0, kAxisPoint), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].type, GroupType::kCyclic);
  EXPECT_EQ(groups[0].order, 4);
  EXPECT_EQ(groups[0].members, Ids(2));
}

TEST(SymmetryGroupsTest, TwoAxesGiveTwoGroups) {
  std::vector<Symmetry> symmetries;
  AddCyclic(3, &symmetries);  // id 0
  // C_5 about a parallel axis 2 units away.
  const Vec3 other = kAxisPoint + 2.0 * Perpendicular(0.0);
  for (int k = 1; k <= 2; ++k)
    Add(RigidTransform::Rotation(kAxis, 2.0 * kPi * k / 5, other), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].order, 3);
  EXPECT_EQ(groups[0].members, Ids(1));
  EXPECT_EQ(groups[1].order, 5);
  EXPECT_EQ(groups[1].members, (std::vector<int32_t>{1, 2}));
}

// Angles (degrees) of no common order up to 64 within 1 degree.
const std::vector<double> kArbitraryAngles = {37.0, 53.0, 101.0, 143.0, 170.0};

TEST(SymmetryGroupsTest, RevolutionFromRotationsOfArbitraryAngles) {
  // A torus-like set: rotations about the axis by arbitrary angles, mirror
  // planes through it, half-turns about perpendicular axes, a screw about
  // it; all covering the whole model.
  std::vector<Symmetry> symmetries;
  for (double a : kArbitraryAngles)
    Add(RigidTransform::Rotation(kAxis, a * kPi / 180.0, kAxisPoint), &symmetries);
  Add(RigidTransform::Rotation(kAxis, kPi / 2, kAxisPoint), &symmetries);  // fits C_4 alone
  for (double a : {0.3, 1.1, 2.0})
    Add(RigidTransform::Mirror(Perpendicular(a), kAxisPoint), &symmetries);
  for (double a : {0.5, 2.4})
    Add(RigidTransform::Rotation(Perpendicular(a), kPi, kAxisPoint + 0.3 * kAxis), &symmetries);
  RigidTransform screw = RigidTransform::Rotation(kAxis, 0.7, kAxisPoint);
  screw.translation += 0.4 * kAxis;
  Add(screw, &symmetries);
  // The mirror normal to the axis is no member.
  Add(RigidTransform::Mirror(kAxis, kAxisPoint), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].type, GroupType::kRevolution);
  EXPECT_EQ(groups[0].order, 0);
  EXPECT_EQ(groups[0].members, Ids(12));
  ExpectAxis(groups[0]);
  EXPECT_EQ(groups[1].type, GroupType::kMirror);
  EXPECT_EQ(groups[1].members, (std::vector<int32_t>{12}));
}

TEST(SymmetryGroupsTest, CyclicPartWithRoundHub) {
  // C_6 and a mirror through its axis over the whole part; arbitrary
  // rotations about the same axis over a fifth of it (a round hub).
  std::vector<Symmetry> symmetries;
  AddCyclic(6, &symmetries);  // ids 0-2
  Add(RigidTransform::Mirror(Perpendicular(0.2), kAxisPoint), &symmetries);  // 3
  for (double a : kArbitraryAngles)
    Add(RigidTransform::Rotation(kAxis, a * kPi / 180.0, kAxisPoint), &symmetries, 0.2);
  // Half-turn on the hub, perpendicular: joins the revolution.
  Add(RigidTransform::Rotation(Perpendicular(1.0), kPi, kAxisPoint), &symmetries, 0.2);  // 9
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].type, GroupType::kDihedral);
  EXPECT_EQ(groups[0].order, 6);
  EXPECT_EQ(groups[0].members, Ids(4));
  EXPECT_EQ(groups[1].type, GroupType::kRevolution);
  EXPECT_EQ(groups[1].members, (std::vector<int32_t>{4, 5, 6, 7, 8, 9}));
}

TEST(SymmetryGroupsTest, TwoArbitraryRotationsAreNoRevolution) {
  std::vector<Symmetry> symmetries;
  Add(RigidTransform::Rotation(kAxis, 37.0 * kPi / 180.0, kAxisPoint), &symmetries);
  Add(RigidTransform::Rotation(kAxis, 101.0 * kPi / 180.0, kAxisPoint), &symmetries);
  EXPECT_TRUE(FindSymmetryGroups(symmetries, kCentroid, kDiagonal).empty());
}

TEST(SymmetryGroupsTest, ExtrusionFromTranslationsOfNoCommonStep) {
  const Vec3 direction = Vec3(0.2, 1.0, -0.3).normalized();
  std::vector<Symmetry> symmetries;
  for (double length : {0.37, 0.61, 1.13, 1.9})
    Add(RigidTransform::Translation(length * direction), &symmetries);
  // A pattern of 3 along another direction stays a pattern.
  for (int k = 1; k <= 2; ++k)
    Add(RigidTransform::Translation(k * Vec3(1.5, 0.0, 0.0)), &symmetries);
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, kCentroid, kDiagonal);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].type, GroupType::kLinearPattern);
  EXPECT_EQ(groups[0].order, 3);
  EXPECT_EQ(groups[0].members, (std::vector<int32_t>{4, 5}));
  EXPECT_EQ(groups[1].type, GroupType::kExtrusion);
  EXPECT_EQ(groups[1].order, 0);
  EXPECT_EQ(groups[1].members, Ids(4));
  EXPECT_NEAR(std::abs(groups[1].axis_direction.dot(direction)), 1.0, 1e-12);
}

// A model of faces with the invariance fields set by hand (what
// core/occt/brep_model.cc finds on a B-rep).
FaceInfo Face(int32_t index, SurfaceType surface, double area) {
  FaceInfo f;
  f.index = index;
  f.surface = surface;
  f.area = area;
  return f;
}

FaceInfo RevolutionFace(int32_t index, SurfaceType surface, double area,
                        const Vec3& point, const Vec3& direction) {
  FaceInfo f = Face(index, surface, area);
  f.revolution_face = true;
  f.revolution_surface = surface != SurfaceType::kPlane;
  f.axis_point = point;
  f.axis_direction = direction.normalized();
  return f;
}

ModelInfo ModelOf(std::vector<FaceInfo> faces) {
  ModelInfo info;
  info.faces = std::move(faces);
  for (const FaceInfo& f : info.faces) info.area += f.area;
  info.centroid = kCentroid;
  info.diagonal = kDiagonal;
  return info;
}

TEST(SymmetryGroupsFacesTest, RevolutionOfCoaxialFaces) {
  // A flange: a bore and a rim about kAxis (30% of the area), a bolt hole
  // on its own axis, flat faces; C_6 of the bolt holes over the whole part
  // and a mirror through the axis. The C_6 stays apart (a dihedral group),
  // the revolution has its faces and their area fraction.
  const Vec3 hole_point = kAxisPoint + 2.0 * Perpendicular(0.0);
  const ModelInfo info = ModelOf({
      RevolutionFace(0, SurfaceType::kCylinder, 20.0, kAxisPoint, kAxis),
      Face(1, SurfaceType::kPlane, 50.0),
      RevolutionFace(2, SurfaceType::kCylinder, 10.0, kAxisPoint + 3.0 * kAxis, -kAxis),
      RevolutionFace(3, SurfaceType::kCylinder, 5.0, hole_point, kAxis),
      Face(4, SurfaceType::kPlane, 15.0),
  });
  std::vector<Symmetry> symmetries;
  AddCyclic(6, &symmetries);                                  // 0-2
  Add(RigidTransform::Mirror(Perpendicular(0.2), kAxisPoint), &symmetries);  // 3
  const std::vector<SymmetryGroup> groups = FindSymmetryGroups(symmetries, info);
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0].type, GroupType::kDihedral);
  EXPECT_EQ(groups[0].order, 6);
  EXPECT_EQ(groups[0].members, Ids(4));
  EXPECT_DOUBLE_EQ(groups[0].coverage, 1.0);
  EXPECT_EQ(groups[1].type, GroupType::kRevolution);
  EXPECT_TRUE(groups[1].members.empty());
  EXPECT_EQ(groups[1].faces, (std::vector<int32_t>{0, 2}));
  EXPECT_NEAR(groups[1].coverage, 0.3, 1e-12);
  ExpectAxis(groups[1]);
  EXPECT_EQ(groups[2].type, GroupType::kRevolution);
  EXPECT_EQ(groups[2].faces, (std::vector<int32_t>{3}));
  EXPECT_NEAR(groups[2].coverage, 0.05, 1e-12);
}

TEST(SymmetryGroupsFacesTest, WholeRevolutionTakesItsCyclicGroups) {
  // Every face of revolution about kAxis: C_4 and mirrors through the
  // axis are implied by the revolution and join it; the mirror normal to
  // the axis stays a mirror.
  const ModelInfo info = ModelOf({
      RevolutionFace(0, SurfaceType::kTorus, 60.0, kAxisPoint, kAxis),
      RevolutionFace(1, SurfaceType::kPlane, 40.0, kAxisPoint - kAxis, kAxis),
  });
  std::vector<Symmetry> symmetries;
  AddCyclic(4, &symmetries);                                 // 0-1
  Add(RigidTransform::Mirror(Perpendicular(0.7), kAxisPoint), &symmetries);  // 2
  Add(RigidTransform::Mirror(kAxis, kAxisPoint), &symmetries);               // 3
  const std::vector<SymmetryGroup> groups = FindSymmetryGroups(symmetries, info);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].type, GroupType::kRevolution);
  EXPECT_EQ(groups[0].members, Ids(3));
  EXPECT_EQ(groups[0].faces, (std::vector<int32_t>{0, 1}));
  EXPECT_DOUBLE_EQ(groups[0].coverage, 1.0);
  EXPECT_EQ(groups[1].type, GroupType::kMirror);
  EXPECT_EQ(groups[1].members, (std::vector<int32_t>{3}));
}

TEST(SymmetryGroupsFacesTest, ExtrusionOfPrismFacesNeedsACurvedFace) {
  const Vec3 z = Vec3(0.1, 0.2, 1.0).normalized();
  const Vec3 x = z.unitOrthogonal();
  FaceInfo side = Face(0, SurfaceType::kPlane, 30.0);
  side.prism_directions = {z, x};
  FaceInfo hole = Face(1, SurfaceType::kCylinder, 10.0);
  hole.prism_directions = {-z};
  FaceInfo top = Face(2, SurfaceType::kPlane, 60.0);
  // A translation along x stays a pattern; the faces make an extrusion
  // along z (along x there are planes only: no group).
  std::vector<Symmetry> symmetries;
  Add(RigidTransform::Translation(1.5 * x), &symmetries);  // 0
  const std::vector<SymmetryGroup> groups =
      FindSymmetryGroups(symmetries, ModelOf({side, hole, top}));
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].type, GroupType::kLinearPattern);
  EXPECT_EQ(groups[0].members, (std::vector<int32_t>{0}));
  EXPECT_EQ(groups[1].type, GroupType::kExtrusion);
  EXPECT_TRUE(groups[1].members.empty());
  EXPECT_EQ(groups[1].faces, (std::vector<int32_t>{0, 1}));
  EXPECT_NEAR(groups[1].coverage, 0.4, 1e-12);
  EXPECT_NEAR(std::abs(groups[1].axis_direction.dot(z)), 1.0, 1e-12);
}

TEST(SymmetryGroupsFacesTest, NoFacesOfInvarianceNoContinuousGroup) {
  std::vector<Symmetry> symmetries;
  AddCyclic(3, &symmetries);
  const std::vector<SymmetryGroup> groups = FindSymmetryGroups(
      symmetries, ModelOf({Face(0, SurfaceType::kPlane, 1.0),
                           Face(1, SurfaceType::kBSpline, 2.0)}));
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_EQ(groups[0].type, GroupType::kCyclic);
  EXPECT_EQ(groups[0].order, 3);
  EXPECT_TRUE(groups[0].faces.empty());
}

}  // namespace
}  // namespace isodex
