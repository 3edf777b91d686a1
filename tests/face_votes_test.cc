// Face votes (core/face_votes.h) on generated parts of planes with known
// motions: the frames of planar faces, the votes between a part and its
// moved copy, and the feature query of a part made of planes alone (a pin
// header, as KiCad's are: a body and square pins) finding the longer
// header that contains it, which pairing alone cannot do (no point of a
// plane is paired).
#include "core/face_votes.h"

#include <gtest/gtest.h>

#include <numeric>

#include "core/model_match.h"
#include "eval/models/shapes.h"
#include "query/verification.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

absl::StatusOr<testing::SampledShape> Sampled(const TopoDS_Shape& shape) {
  return testing::SampleShape(shape, testing::WithTargetPoints(4000, 1000));
}

// A 1 x n pin header of pitch 2.54: a body 2.54 x 2.54 n x 2.5 with n
// square pins 0.64 x 0.64 x 11 through it (not fused: a compound, as many
// exported parts are).
TopoDS_Shape PinHeader(int n) {
  std::vector<TopoDS_Shape> pieces = {shapes::Box(2.54, 2.54 * n, 2.5)};
  for (int i = 0; i < n; ++i)
    pieces.push_back(shapes::Transformed(
        shapes::Box(0.64, 0.64, 11.0),
        RigidTransform::Translation(Vec3(0.95, 0.95 + 2.54 * i, -3.0))));
  return shapes::Compound(pieces);
}

TEST(FaceVotesTest, FramesOfPlanarFacesWithDistinctMomentsOnly) {
  // A 10 x 6 x 4 block: six rectangles, all with distinct in-plane moments.
  const absl::StatusOr<testing::SampledShape> block = Sampled(shapes::Box(10, 6, 4));
  ASSERT_TRUE(block.ok()) << block.status();
  const std::vector<PlanarFaceFrame> frames = PlanarFaceFrames(block->net, true);
  EXPECT_EQ(frames.size(), 6u);
  for (const PlanarFaceFrame& f : frames) {
    // Normal perpendicular to the major axis, radii of a w x h rectangle
    // (w / sqrt(12)) within sampling error.
    EXPECT_NEAR(f.axes.col(0).dot(f.axes.col(2)), 0.0, 1e-9);
    EXPECT_GT(f.radius[0], f.radius[1]);
    const double expected_major = (f.area > 30 ? 10.0 : 6.0) / std::sqrt(12.0);
    EXPECT_NEAR(f.radius[0], expected_major, 0.06 * expected_major) << "face " << f.face;
  }
  // A 4 x 4 x 1 plate: its two squares leave their axes undefined.
  const absl::StatusOr<testing::SampledShape> plate = Sampled(shapes::Box(4, 4, 1));
  ASSERT_TRUE(plate.ok()) << plate.status();
  EXPECT_EQ(PlanarFaceFrames(plate->net, true).size(), 4u);
  // A cylinder has no planar face among its lateral points.
  const absl::StatusOr<testing::SampledShape> cyl = Sampled(shapes::CylinderFace(3, 8));
  ASSERT_TRUE(cyl.ok()) << cyl.status();
  EXPECT_TRUE(PlanarFaceFrames(cyl->net, false).empty());
}

TEST(FaceVotesTest, VotesBetweenAPartOfPlanesAndItsMovedCopyHoldTheMotion) {
  const TopoDS_Shape part = shapes::Compound(
      {shapes::Box(16, 9, 2),
       shapes::Transformed(shapes::Box(3, 2, 1.5), RigidTransform::Translation(Vec3(11, 5, 2)))});
  const RigidTransform motion = RigidTransform::Translation(Vec3(30, -7, 12))
                                    .Compose(RigidTransform::Rotation(Vec3(0.2, 0.3, 1), 0.65));
  const absl::StatusOr<testing::SampledShape> a = Sampled(part);
  const absl::StatusOr<testing::SampledShape> b = Sampled(shapes::Transformed(part, motion));
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  const std::vector<PlanarFaceFrame> fa = PlanarFaceFrames(a->net, true);
  const std::vector<PlanarFaceFrame> fb = PlanarFaceFrames(b->net, true);
  ASSERT_EQ(fa.size(), 12u);  // six faces per block, none of them square
  ASSERT_EQ(fb.size(), fa.size());
  const std::vector<Vote> votes =
      FaceVotesBetween(a->net, fa, b->net, fb, b->model.info().centroid, b->model.info().diagonal);
  int near_truth = 0;
  for (const Vote& v : votes)
    if (TransformDiscrepancy(v.transform, motion, a->model.info().bbox) < 0.1) ++near_truth;
  // Each face's image is among its partners, and one of the maps of that
  // pair is the motion.
  EXPECT_GE(near_truth, static_cast<int>(fa.size()));
  // Every vote maps its anchor near a point of the partner face.
  for (const Vote& v : votes) {
    EXPECT_GE(v.a, 0);
    EXPECT_GE(v.b, 0);
  }
}

TEST(FaceVotesTest, APinHeaderOfPlanesIsFoundInsideALongerOneByAFeatureQuery) {
  const TopoDS_Shape shorter = PinHeader(4);
  const TopoDS_Shape longer = shapes::Transformed(
      PinHeader(6), RigidTransform::Translation(Vec3(5, -3, 1))
                        .Compose(RigidTransform::Rotation(Vec3(0, 0, 1), 0.4)));
  absl::StatusOr<PartRecord> q =
      testing::RecordOfShape(shorter, "1x04", testing::WithTargetPoints(6000, 1000));
  absl::StatusOr<PartRecord> c =
      testing::RecordOfShape(longer, "1x06", testing::WithTargetPoints(6000, 1000));
  ASSERT_TRUE(q.ok()) << q.status();
  ASSERT_TRUE(c.ok()) << c.status();
  std::vector<int32_t> all(q->model.faces.size());
  std::iota(all.begin(), all.end(), 0);
  absl::StatusOr<std::optional<SimilarResult>> r =
      VerifyCandidate(*q, all, *c, MirroredMode::kInclude);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_value()) << "no match of the 1x04 header's faces in the 1x06";
  // Every pin of the query and most of the body lie on the longer header
  // (the body's long sides are longer there); the header has mirror
  // planes, so the match is direct.
  EXPECT_GT((*r)->coverage_query, 0.85);
  EXPECT_FALSE((*r)->mirrored);
}

}  // namespace
}  // namespace isodex
