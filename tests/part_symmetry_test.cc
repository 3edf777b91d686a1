// Whole-part point groups in Schoenflies notation from exact constructed
// symmetries: C_1, C_s, C_i, C_n, C_nv, C_nh, D_n, D_nh, S_2n, continuous
// axes, rotations implied by mirror pairs, and partial symmetries ignored.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/detection.h"
#include "core/isometry.h"
#include "core/part_symmetry.h"
#include "core/symmetry_groups.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDiagonal = 10.0;
const Vec3 kCentre(1.0, 2.0, -0.5);
const Vec3 kAxis = Vec3(0.3, -0.2, 1.0).normalized();

RigidTransform Rotation(const Vec3& axis, double angle) {
  RigidTransform t;
  t.rotation = Eigen::AngleAxisd(angle, axis.normalized()).matrix();
  t.translation = kCentre - t.rotation * kCentre;
  return t;
}

RigidTransform Mirror(const Vec3& normal) {
  const Vec3 n = normal.normalized();
  RigidTransform t;
  t.rotation = Mat3::Identity() - 2.0 * n * n.transpose();
  t.translation = 2.0 * kCentre.dot(n) * n;
  return t;
}

RigidTransform Rotoreflection(const Vec3& axis, double angle) {
  return Mirror(axis).Compose(Rotation(axis, angle));
}

Vec3 Perpendicular(double angle) {
  const Vec3 e1 = kAxis.unitOrthogonal();
  const Vec3 e2 = kAxis.cross(e1);
  return std::cos(angle) * e1 + std::sin(angle) * e2;
}

void Add(const RigidTransform& t, std::vector<Symmetry>* out, double coverage = 1.0) {
  Symmetry s;
  s.id = static_cast<int32_t>(out->size());
  s.transform = t;
  s.params = ClassifyIsometry(t, kCentre + Vec3(0.1, 0.2, 0.3), kDiagonal);
  s.coverage = coverage;
  out->push_back(s);
}

void AddCyclic(int n, std::vector<Symmetry>* out) {
  for (int k = 1; k <= n / 2; ++k) Add(Rotation(kAxis, 2.0 * kPi * k / n), out);
}

PartSymmetry Summarise(const std::vector<Symmetry>& s) {
  const std::vector<SymmetryGroup> groups = FindSymmetryGroups(s, kCentre, kDiagonal);
  return WholePartSymmetry(s, groups, kDiagonal);
}

TEST(PartSymmetryTest, NothingIsC1) {
  const PartSymmetry p = Summarise({});
  EXPECT_EQ(p.schoenflies, "C_1");
  EXPECT_EQ(p.order, 1);
  EXPECT_TRUE(p.generators.empty());
}

TEST(PartSymmetryTest, OneMirrorIsCs) {
  std::vector<Symmetry> s;
  Add(Mirror(Perpendicular(0.3)), &s, 0.99);
  const PartSymmetry p = Summarise(s);
  EXPECT_EQ(p.schoenflies, "C_s");
  EXPECT_EQ(p.generators, std::vector<int32_t>{0});
  EXPECT_DOUBLE_EQ(p.coverage, 0.99);
}

TEST(PartSymmetryTest, AMirrorMissingOneFeatureIsNotThePartsGroup) {
  // A box with one filleted edge: its other mirror planes map everything
  // but the fillet (coverage 0.95-0.98 measured), the mirror through the
  // fillet everything.
  std::vector<Symmetry> s;
  Add(Mirror(Perpendicular(0.3)), &s, 0.983);
  Add(Mirror(Perpendicular(0.3 + kPi / 2)), &s, 0.953);
  EXPECT_EQ(Summarise(s).schoenflies, "C_1");
  Add(Mirror(kAxis), &s, 0.9995);
  const PartSymmetry p = Summarise(s);
  EXPECT_EQ(p.schoenflies, "C_s");
  EXPECT_EQ(p.generators, std::vector<int32_t>{2});
}

TEST(PartSymmetryTest, PartialSymmetriesAreNotThePartsGroup) {
  std::vector<Symmetry> s;
  Add(Mirror(Perpendicular(0.3)), &s, 0.4);
  AddCyclic(6, &s);
  for (Symmetry& x : s) x.coverage = 0.5;
  EXPECT_EQ(Summarise(s).schoenflies, "C_1");
}

TEST(PartSymmetryTest, InversionIsCi) {
  std::vector<Symmetry> s;
  Add(Rotoreflection(kAxis, kPi), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "C_i");
}

TEST(PartSymmetryTest, CyclicOrders) {
  for (int n = 2; n <= 8; ++n) {
    std::vector<Symmetry> s;
    AddCyclic(n, &s);
    const PartSymmetry p = Summarise(s);
    EXPECT_EQ(p.schoenflies, "C_" + std::to_string(n)) << n;
    EXPECT_EQ(p.order, n);
    EXPECT_NEAR(std::abs(p.axis_direction.dot(kAxis)), 1.0, 1e-9);
    ASSERT_EQ(p.generators.size(), 1u);
    EXPECT_EQ(p.generators[0], 0);  // the smallest angle
  }
}

TEST(PartSymmetryTest, MirrorsThroughTheAxisAreCnv) {
  std::vector<Symmetry> s;
  AddCyclic(6, &s);
  for (int k = 0; k < 6; ++k) Add(Mirror(Perpendicular(kPi * k / 6)), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "C_6v");
}

TEST(PartSymmetryTest, TwoPerpendicularMirrorsImplyC2v) {
  // No rotation validated: the half-turn is the mirrors' composition.
  std::vector<Symmetry> s;
  Add(Mirror(Perpendicular(0.0)), &s);
  Add(Mirror(Perpendicular(kPi / 2)), &s);
  const PartSymmetry p = Summarise(s);
  EXPECT_EQ(p.schoenflies, "C_2v");
  EXPECT_EQ(p.order, 2);
  EXPECT_NEAR(std::abs(p.axis_direction.dot(kAxis)), 1.0, 1e-9);
}

TEST(PartSymmetryTest, ThreeMirrorsAt60DegreesImplyC3v) {
  std::vector<Symmetry> s;
  for (int k = 0; k < 3; ++k) Add(Mirror(Perpendicular(kPi * k / 3)), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "C_3v");
}

TEST(PartSymmetryTest, PerpendicularMirrorIsCnh) {
  std::vector<Symmetry> s;
  AddCyclic(4, &s);
  Add(Mirror(kAxis), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "C_4h");
}

TEST(PartSymmetryTest, PerpendicularHalfTurnsAreDn) {
  std::vector<Symmetry> s;
  AddCyclic(3, &s);
  for (int k = 0; k < 3; ++k) Add(Rotation(Perpendicular(kPi * k / 3), kPi), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "D_3");
}

TEST(PartSymmetryTest, HexPrismIsD6h) {
  std::vector<Symmetry> s;
  AddCyclic(6, &s);
  Add(Mirror(kAxis), &s);
  for (int k = 0; k < 6; ++k) Add(Mirror(Perpendicular(kPi * k / 6)), &s);
  for (int k = 0; k < 6; ++k) Add(Rotation(Perpendicular(kPi * k / 6), kPi), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "D_6h");
}

TEST(PartSymmetryTest, MirrorContainingTheHalfTurnsImpliesDnh) {
  // A box: two half-turns found, one mirror containing both axes (the
  // other mirrors missed): the mirror and a half-turn in it compose to the
  // perpendicular mirror, so D_2h, not D_2d.
  std::vector<Symmetry> s;
  Add(Rotation(kAxis, kPi), &s);
  Add(Rotation(Perpendicular(0.0), kPi), &s);
  Add(Mirror(Perpendicular(kPi / 2)), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "D_2h");
}

TEST(PartSymmetryTest, MirrorsBisectingTheHalfTurnsAreDnd) {
  std::vector<Symmetry> s;
  Add(Rotation(kAxis, kPi), &s);
  Add(Rotation(Perpendicular(0.0), kPi), &s);
  Add(Rotation(Perpendicular(kPi / 2), kPi), &s);
  Add(Mirror(Perpendicular(kPi / 4)), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "D_2d");
}

TEST(PartSymmetryTest, RotoreflectionAloneIsS2n) {
  std::vector<Symmetry> s;
  Add(Rotation(kAxis, kPi), &s);
  Add(Rotoreflection(kAxis, kPi / 2), &s);
  EXPECT_EQ(Summarise(s).schoenflies, "S_4");
}

TEST(PartSymmetryTest, RevolutionWithMirrorsIsCinfv) {
  std::vector<Symmetry> s;
  for (double a : {0.37, 1.1, 2.3, 2.9}) Add(Rotation(kAxis, a), &s);
  Add(Mirror(Perpendicular(0.2)), &s);
  const PartSymmetry p = Summarise(s);
  EXPECT_EQ(p.order, 0);
  EXPECT_EQ(p.schoenflies, "C_inf_v");
}

// A revolution group of faces as FindSymmetryGroups(symmetries, info)
// reports it.
SymmetryGroup FaceRevolution(double coverage) {
  SymmetryGroup g;
  g.type = GroupType::kRevolution;
  g.order = 0;
  g.axis_point = kCentre;
  g.axis_direction = kAxis;
  g.faces = {0, 1, 2};
  g.coverage = coverage;
  return g;
}

TEST(PartSymmetryTest, FacesOfRevolutionCoveringThePartAreCinfv) {
  // No symmetry validated: every plane through the axis is a mirror.
  const PartSymmetry p = WholePartSymmetry({}, {FaceRevolution(1.0)}, kDiagonal);
  EXPECT_EQ(p.schoenflies, "C_inf_v");
  EXPECT_EQ(p.order, 0);
  EXPECT_NEAR(std::abs(p.axis_direction.dot(kAxis)), 1.0, 1e-9);
  EXPECT_TRUE(p.generators.empty());
  EXPECT_DOUBLE_EQ(p.coverage, 1.0);
}

TEST(PartSymmetryTest, FacesOfRevolutionWithNormalMirrorAreDinfh) {
  std::vector<Symmetry> s;
  Add(Mirror(kAxis), &s, 0.995);
  const PartSymmetry p = WholePartSymmetry(s, {FaceRevolution(1.0)}, kDiagonal);
  EXPECT_EQ(p.schoenflies, "D_inf_h");
  EXPECT_EQ(p.generators, std::vector<int32_t>{0});
  EXPECT_DOUBLE_EQ(p.coverage, 0.995);
}

TEST(PartSymmetryTest, PartialFacesOfRevolutionLeaveTheDiscreteGroup) {
  // A flange: round faces about the axis over 40% of the part, six bolt
  // holes: C_6 with mirrors through the axis and the mirror normal to it.
  std::vector<Symmetry> s;
  AddCyclic(6, &s);
  for (int k = 0; k < 6; ++k) Add(Mirror(Perpendicular(kPi * k / 6)), &s);
  Add(Mirror(kAxis), &s);
  const std::vector<SymmetryGroup> groups = {FaceRevolution(0.4)};
  const PartSymmetry p = WholePartSymmetry(s, groups, kDiagonal);
  EXPECT_EQ(p.schoenflies, "D_6h");
  EXPECT_EQ(p.order, 6);
  // A keyway or a flat: 98% of revolution faces is no revolution.
  EXPECT_EQ(WholePartSymmetry({}, {FaceRevolution(0.98)}, kDiagonal).schoenflies, "C_1");
}

// The 90-degree turn of an equal-leg L-bracket takes one leg onto the other
// and the other leg elsewhere: its two patches together cover the part,
// but each is a different half of it, so it is no symmetry of the whole
// part. The bracket's mirror (both patches the whole part) is.
TEST(PartSymmetryTest, AMapOfOneHalfOntoTheOtherIsNotTheParts) {
  std::vector<Symmetry> s;
  Add(Mirror(Perpendicular(0.3)), &s, 1.0);
  s.back().patch_a.faces = s.back().patch_b.faces = {0, 1, 2, 3, 4, 5, 6, 7};
  Add(Rotation(kAxis, kPi / 2), &s, 1.0);
  s.back().patch_a.faces = {0, 1, 2, 3, 4};
  s.back().patch_b.faces = {3, 4, 5, 6, 7};
  const PartSymmetry p = Summarise(s);
  EXPECT_EQ(p.schoenflies, "C_s");
  EXPECT_EQ(p.generators, std::vector<int32_t>{0});
  // With the same face sets on both sides the turn counts: C_4v.
  s.back().patch_a.faces = s.back().patch_b.faces = {0, 1, 2, 3, 4, 5, 6, 7};
  EXPECT_EQ(Summarise(s).schoenflies, "C_4v");
}

}  // namespace
}  // namespace isodex
