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

RigidTransform Rotoreflection(const Vec3& axis, double angle) {
  return RigidTransform::Mirror(axis, kCentre)
      .Compose(RigidTransform::Rotation(axis, angle, kCentre));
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

// The rotations k 360/n, k = 1..floor(n/2) (the others are their inverses).
std::vector<RigidTransform> Cyclic(int n) {
  std::vector<RigidTransform> out;
  for (int k = 1; k <= n / 2; ++k)
    out.push_back(RigidTransform::Rotation(kAxis, 2.0 * kPi * k / n, kCentre));
  return out;
}

void AddCyclic(int n, std::vector<Symmetry>* out) {
  for (const RigidTransform& t : Cyclic(n)) Add(t, out);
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
  Add(RigidTransform::Mirror(Perpendicular(0.3), kCentre), &s, 0.99);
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
  Add(RigidTransform::Mirror(Perpendicular(0.3), kCentre), &s, 0.983);
  Add(RigidTransform::Mirror(Perpendicular(0.3 + kPi / 2), kCentre), &s, 0.953);
  EXPECT_EQ(Summarise(s).schoenflies, "C_1");
  Add(RigidTransform::Mirror(kAxis, kCentre), &s, 0.9995);
  const PartSymmetry p = Summarise(s);
  EXPECT_EQ(p.schoenflies, "C_s");
  EXPECT_EQ(p.generators, std::vector<int32_t>{2});
}

TEST(PartSymmetryTest, PartialSymmetriesAreNotThePartsGroup) {
  std::vector<Symmetry> s;
  Add(RigidTransform::Mirror(Perpendicular(0.3), kCentre), &s, 0.4);
  AddCyclic(6, &s);
  for (Symmetry& x : s) x.coverage = 0.5;
  EXPECT_EQ(Summarise(s).schoenflies, "C_1");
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

TEST(PartSymmetryTest, TwoPerpendicularMirrorsImplyC2v) {
  // No rotation validated: the half-turn is the mirrors' composition.
  std::vector<Symmetry> s;
  Add(RigidTransform::Mirror(Perpendicular(0.0), kCentre), &s);
  Add(RigidTransform::Mirror(Perpendicular(kPi / 2), kCentre), &s);
  const PartSymmetry p = Summarise(s);
  EXPECT_EQ(p.schoenflies, "C_2v");
  EXPECT_EQ(p.order, 2);
  EXPECT_NEAR(std::abs(p.axis_direction.dot(kAxis)), 1.0, 1e-9);
}

// Mirrors through the axis, pi/n apart.
std::vector<RigidTransform> MirrorsThroughTheAxis(int n) {
  std::vector<RigidTransform> out;
  for (int k = 0; k < n; ++k)
    out.push_back(RigidTransform::Mirror(Perpendicular(kPi * k / n), kCentre));
  return out;
}

// Half-turns about axes perpendicular to the axis, pi/n apart.
std::vector<RigidTransform> PerpendicularHalfTurns(int n) {
  std::vector<RigidTransform> out;
  for (int k = 0; k < n; ++k)
    out.push_back(RigidTransform::Rotation(Perpendicular(kPi * k / n), kPi, kCentre));
  return out;
}

std::vector<RigidTransform> Join(std::vector<std::vector<RigidTransform>> parts) {
  std::vector<RigidTransform> out;
  for (const std::vector<RigidTransform>& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Whole-part symmetries (coverage 1) and the point group they generate.
struct GroupCase {
  std::string name;
  std::vector<RigidTransform> symmetries;
  std::string schoenflies;
};

void PrintTo(const GroupCase& c, std::ostream* os) { *os << c.schoenflies; }

class PointGroupTest : public ::testing::TestWithParam<GroupCase> {};

TEST_P(PointGroupTest, NamesTheGroup) {
  std::vector<Symmetry> s;
  for (const RigidTransform& t : GetParam().symmetries) Add(t, &s);
  EXPECT_EQ(Summarise(s).schoenflies, GetParam().schoenflies);
}

const RigidTransform kHalfTurnAboutTheAxis = RigidTransform::Rotation(kAxis, kPi, kCentre);
const RigidTransform kMirrorNormalToTheAxis = RigidTransform::Mirror(kAxis, kCentre);

INSTANTIATE_TEST_SUITE_P(
    PartSymmetryTest, PointGroupTest,
    ::testing::Values(
        GroupCase{"InversionIsCi", {Rotoreflection(kAxis, kPi)}, "C_i"},
        GroupCase{"MirrorsThroughTheAxisAreCnv", Join({Cyclic(6), MirrorsThroughTheAxis(6)}),
                  "C_6v"},
        GroupCase{"ThreeMirrorsAt60DegreesImplyC3v", MirrorsThroughTheAxis(3), "C_3v"},
        GroupCase{"PerpendicularMirrorIsCnh", Join({Cyclic(4), {kMirrorNormalToTheAxis}}), "C_4h"},
        GroupCase{"PerpendicularHalfTurnsAreDn", Join({Cyclic(3), PerpendicularHalfTurns(3)}),
                  "D_3"},
        GroupCase{"HexPrismIsD6h",
                  Join({Cyclic(6),
                        {kMirrorNormalToTheAxis},
                        MirrorsThroughTheAxis(6),
                        PerpendicularHalfTurns(6)}),
                  "D_6h"},
        // A box: two half-turns found, one mirror containing both axes
        // (the other mirrors missed): the mirror and a half-turn in it
        // compose to the perpendicular mirror, so D_2h, not D_2d.
        GroupCase{
            "MirrorContainingTheHalfTurnsImpliesDnh",
            {kHalfTurnAboutTheAxis, RigidTransform::Rotation(Perpendicular(0.0), kPi, kCentre),
             RigidTransform::Mirror(Perpendicular(kPi / 2), kCentre)},
            "D_2h"},
        GroupCase{
            "MirrorsBisectingTheHalfTurnsAreDnd",
            {kHalfTurnAboutTheAxis, RigidTransform::Rotation(Perpendicular(0.0), kPi, kCentre),
             RigidTransform::Rotation(Perpendicular(kPi / 2), kPi, kCentre),
             RigidTransform::Mirror(Perpendicular(kPi / 4), kCentre)},
            "D_2d"},
        GroupCase{"RotoreflectionAloneIsS2n",
                  {kHalfTurnAboutTheAxis, Rotoreflection(kAxis, kPi / 2)},
                  "S_4"}),
    [](const ::testing::TestParamInfo<GroupCase>& info) { return info.param.name; });

TEST(PartSymmetryTest, RevolutionWithMirrorsIsCinfv) {
  std::vector<Symmetry> s;
  for (double a : {0.37, 1.1, 2.3, 2.9}) Add(RigidTransform::Rotation(kAxis, a, kCentre), &s);
  Add(RigidTransform::Mirror(Perpendicular(0.2), kCentre), &s);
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
  Add(RigidTransform::Mirror(kAxis, kCentre), &s, 0.995);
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
  for (int k = 0; k < 6; ++k) Add(RigidTransform::Mirror(Perpendicular(kPi * k / 6), kCentre), &s);
  Add(RigidTransform::Mirror(kAxis, kCentre), &s);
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
  Add(RigidTransform::Mirror(Perpendicular(0.3), kCentre), &s, 1.0);
  s.back().patch_a.faces = s.back().patch_b.faces = {0, 1, 2, 3, 4, 5, 6, 7};
  Add(RigidTransform::Rotation(kAxis, kPi / 2, kCentre), &s, 1.0);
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
