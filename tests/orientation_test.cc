// Orientation of normals (issue 14, item 3; docs/method.md, "Oriented
// faces" and "Orientation"): faces of closed, consistently oriented shells
// are oriented and point outward, whatever the solid's own orientation;
// sheets are not, and a copy of a sheet with its normal the other way is
// found as if it had the same normal.
#include <gtest/gtest.h>

#include <TopoDS_Shape.hxx>

#include "core/occt/brep_model.h"
#include "eval/models/shapes.h"
#include "query/verification.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

TEST(OrientationTest, SolidFacesAreOrientedAndOutwardEvenWhenTheSolidIsReversed) {
  const TopoDS_Shape box = shapes::Box(20, 10, 6);
  for (const TopoDS_Shape& shape : {box, box.Reversed()}) {
    absl::StatusOr<testing::SampledShape> s =
        testing::SampleShape(shape, testing::WithTargetPoints(2000, 200));
    ASSERT_TRUE(s.ok()) << s.status();
    for (const FaceInfo& f : s->model.info().faces) EXPECT_TRUE(f.oriented) << f.index;
    const Vec3 centre(10, 5, 3);
    int outward = 0;
    for (const SamplePoint& p : s->net.points) {
      EXPECT_TRUE(p.oriented);
      outward += p.normal.dot(p.position - centre) > 0;
    }
    EXPECT_EQ(outward, s->net.size());
  }
}

TEST(OrientationTest, SheetsAreNotOriented) {
  absl::StatusOr<testing::SampledShape> s = testing::SampleShape(
      shapes::FreeFormPatch(40, 30, 10, 7), testing::WithTargetPoints(2000, 200));
  ASSERT_TRUE(s.ok()) << s.status();
  for (const FaceInfo& f : s->model.info().faces) EXPECT_FALSE(f.oriented);
  for (const SamplePoint& p : s->net.points) EXPECT_FALSE(p.oriented);
}

// A feature query (no whole-part alignments): only votes can find the
// copy, and the turned-over copy's signatures are (-k2, -k1).
TEST(OrientationTest, ReversedCopyOfASheetMatchesLikeACopy) {
  const TopoDS_Shape sheet = shapes::FreeFormPatch(40, 30, 10, 7);
  const RigidTransform move = RigidTransform::Translation(Vec3(60, 10, -5))
                                  .Compose(RigidTransform::Rotation(Vec3(0.3, 1, 0.2), 0.8));
  absl::StatusOr<PartRecord> base =
      testing::RecordOfShape(sheet, "sheet", testing::WithTargetPoints(3000, 1000));
  ASSERT_TRUE(base.ok()) << base.status();
  for (bool reversed : {false, true}) {
    const TopoDS_Shape moved = shapes::Transformed(sheet, move);
    absl::StatusOr<PartRecord> copy = testing::RecordOfShape(
        reversed ? moved.Reversed() : moved, "copy", testing::WithTargetPoints(3000, 1000));
    ASSERT_TRUE(copy.ok()) << copy.status();
    absl::StatusOr<std::optional<SimilarResult>> r =
        VerifyCandidate(*base, {0}, *copy, MirroredMode::kInclude);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->has_value()) << "reversed " << reversed;
    EXPECT_FALSE((*r)->mirrored) << "reversed " << reversed;
    EXPECT_GT((*r)->coverage_query, 0.95) << "reversed " << reversed;
    for (const Vec3& x : {Vec3(0, 0, 0), Vec3(40, 30, 0)})
      EXPECT_LT(((*r)->transform.Apply(x) - move.Apply(x)).norm(), 0.1) << "reversed " << reversed;
  }
}

}  // namespace
}  // namespace isodex
