// Whole-part alignment hypotheses (core/part_alignment.h) on sampled
// boxes whose principal moments are distinct, two equal, or all equal.
#include "core/part_alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "eval/models/shapes.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

SampleNet NetOf(const TopoDS_Shape& shape) {
  absl::StatusOr<testing::SampledShape> s =
      testing::SampleShape(shape, testing::WithTargetPoints(3000, 500));
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? s->net : SampleNet();
}

int CountHand(const std::vector<RigidTransform>& maps, bool indirect) {
  int n = 0;
  for (const RigidTransform& t : maps) n += (t.rotation.determinant() < 0) == indirect;
  return n;
}

TEST(PartAlignmentTest, MapCountFollowsTheDegeneracyOfTheMoments) {
  struct Case {
    double dx, dy, dz;
    int per_hand;  // maps of each handedness
  };
  // Distinct moments: the 8 sign choices. Two equal: 72 turns of 5 degrees
  // times 2 (rotation or reflection of their plane, each with the third
  // axis kept or flipped, half of them direct). All equal: the identity
  // and 50 axes x 17 turns.
  for (const Case& c : {Case{20, 12, 4, 4}, Case{16, 16, 2, 144}, Case{10, 10, 10, 851}}) {
    const SampleNet net = NetOf(shapes::Box(c.dx, c.dy, c.dz));
    const std::vector<RigidTransform> maps = AlignmentCandidates(net, net);
    EXPECT_EQ(CountHand(maps, false), c.per_hand) << c.dx << "x" << c.dy << "x" << c.dz;
    EXPECT_EQ(CountHand(maps, true), c.per_hand) << c.dx << "x" << c.dy << "x" << c.dz;
    for (const RigidTransform& t : maps)
      EXPECT_NEAR(std::abs(t.rotation.determinant()), 1.0, 1e-9);
  }
}

// A square plate with four bosses in a pinwheel: the rotations by 90
// degrees about its axis (C_4) and no mirror. Its two larger moments are
// equal, so the axes the eigensolver picks in the plate's plane are any
// pair, and differ between the part and its copy.
TopoDS_Shape Pinwheel() {
  std::vector<TopoDS_Shape> pieces = {shapes::Box(16, 16, 2)};
  for (int k = 0; k < 4; ++k)
    pieces.push_back(shapes::Transformed(
        shapes::Box(4, 1.5, 1),
        RigidTransform::Rotation(Vec3(0, 0, 1), k * M_PI / 2, Vec3(8, 8, 0))
            .Compose(RigidTransform::Translation(Vec3(9, 11, 2)))));
  return shapes::Compound(pieces);
}

// The pinwheel and a moved copy of it, sampled, with the copy's point grid.
class MovedPinwheelTest : public ::testing::Test {
 protected:
  RigidTransform truth = RigidTransform::Translation(Vec3(5, -3, 8))
                             .Compose(RigidTransform::Rotation(Vec3(0.1, 0.2, 1), 0.61));
  SampleNet a = NetOf(Pinwheel());
  SampleNet b = NetOf(shapes::Transformed(Pinwheel(), truth));
  double h = std::max(a.spacing, b.spacing);
  std::vector<Vec3> positions = [this] {
    std::vector<Vec3> pos;
    for (const SamplePoint& p : b.points) pos.push_back(p.position);
    return pos;
  }();
  PointGrid grid{positions, 2.0 * h};  // keeps a reference to positions
};

TEST_F(MovedPinwheelTest, IsAlignedByTurningAboutItsAxis) {
  const InertiaFrame fa = InertiaOf(a);
  ASSERT_LT(fa.moments(2) - fa.moments(1), 0.01 * fa.moments(2));
  for (bool indirect : {false, true}) {
    const std::vector<ScoredAlignment> ranked =
        RankedAlignments(a, b, grid, h, !indirect, indirect);
    ASSERT_FALSE(ranked.empty());
    for (const ScoredAlignment& r : ranked)
      EXPECT_EQ(r.transform.rotation.determinant() < 0, indirect);
    if (!indirect) {
      // The copy's own map, up to the part's quarter turns.
      EXPECT_GT(ranked[0].score, 0.95);
      const RigidTransform rest = truth.Inverse().Compose(ranked[0].transform);
      const Vec3 axis_point(8, 8, 1);
      EXPECT_LT((rest.Apply(axis_point) - axis_point).norm(), 0.05);
      EXPECT_GT(std::abs(rest.rotation(2, 2)), 0.999);
    } else {
      // A chiral part: no mirror image lies on it.
      EXPECT_LT(ranked[0].score, 0.9);
    }
  }
}

// The largest distance by which two transforms move the corners of a box.
double Discrepancy(const RigidTransform& x, const RigidTransform& y, const Vec3& lo,
                   const Vec3& hi) {
  double worst = 0.0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
    worst = std::max(worst, (x.Apply(p) - y.Apply(p)).norm());
  }
  return worst;
}

TEST_F(MovedPinwheelTest, IcpBringsAStartSomeDegreesOffOntoTheCopy) {
  const Vec3 lo(0, 0, 0), hi(16, 16, 3);
  // Three degrees and half a spacing off: the start of a vote or of an
  // inertia-frame map.
  const RigidTransform start =
      RigidTransform::Translation(Vec3(0.5 * h, -0.3 * h, 0.2 * h))
          .Compose(truth)
          .Compose(RigidTransform::Rotation(Vec3(1, -0.5, 0.3), 3.0 * M_PI / 180.0, Vec3(8, 8, 1)));
  ASSERT_GT(Discrepancy(start, truth, lo, hi), 1.0 * h);
  const RigidTransform refined = RefineByIcp(a, b, grid, start, h);
  EXPECT_LT(Discrepancy(refined, truth, lo, hi), 0.1 * h);
  EXPECT_GT(AlignmentScore(a, b, grid, refined, h), 0.95);
  // A mirrored start stays mirrored: the updates are composed after it.
  RigidTransform flipped = start;
  flipped.rotation = start.rotation * Vec3(1, 1, -1).asDiagonal();
  EXPECT_LT(RefineByIcp(a, b, grid, flipped, h).rotation.determinant(), 0.0);
}

}  // namespace
}  // namespace isodex
