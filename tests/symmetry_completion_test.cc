// Completion of near-whole-part symmetries (core/symmetry_completion.h) on
// a generated part of three separate bodies with a known mirror plane: a
// growth seeded on the large middle body alone cannot reach the two small
// side bodies (no link crosses the gaps), as on KiCad's terminal blocks,
// whose clamps and screws are bodies of their own; completion seeds the
// faces left unmatched and covers the whole part.
#include "core/symmetry_completion.h"

#include <gtest/gtest.h>

#include "core/part_symmetry.h"
#include "eval/models/shapes.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

// A 20 x 12 x 6 block centred on x = 0 and two 2 x 3 x 1.5 tabs at
// x = +-14 (beyond gaps of 3): mirror plane x = 0.
TopoDS_Shape ThreeBodies() {
  return shapes::Compound(
      {shapes::Transformed(shapes::Box(20, 12, 6), RigidTransform::Translation(Vec3(-10, 0, 0))),
       shapes::Transformed(shapes::Box(2, 3, 1.5), RigidTransform::Translation(Vec3(13, 2, 0))),
       shapes::Transformed(shapes::Box(2, 3, 1.5), RigidTransform::Translation(Vec3(-15, 2, 0)))});
}

TEST(SymmetryCompletionTest, AMirrorGrownOnOneBodyIsCompletedOverAllThree) {
  absl::StatusOr<testing::SampledShape> s =
      testing::SampleShape(ThreeBodies(), testing::WithSpacing(0.4));
  ASSERT_TRUE(s.ok()) << s.status();
  const SampleNet& net = s->net;
  const ModelInfo& info = s->model.info();
  const RigidTransform mirror = RigidTransform::Mirror(Vec3(1, 0, 0), Vec3(0, 0, 0));
  std::vector<Vec3> pos(net.size());
  for (int32_t i = 0; i < net.size(); ++i) pos[i] = net.points[i].position;
  // Seeds: block points (|x| < 10) paired with their mirror images.
  std::vector<Vote> seeds;
  for (int32_t i = 0; i < net.size() && seeds.size() < 30; i += 37) {
    const Vec3& p = net.points[i].position;
    if (std::abs(p.x()) >= 9.5 || std::abs(p.x()) < 1) continue;
    int32_t best = -1;
    double bd = 1e300;
    for (int32_t j = 0; j < net.size(); ++j) {
      const double d = (pos[j] - mirror.Apply(p)).norm();
      if (d < bd) bd = d, best = j;
    }
    Vote v;
    v.a = i;
    v.b = best;
    v.transform = mirror;
    seeds.push_back(v);
  }
  ASSERT_GE(seeds.size(), 10u);
  const ValidationOptions vo;
  std::optional<GrownPatchPair> pair = GrowPatchPair(
      net, net, mirror, IsometryClass::kReflection, seeds, info.centroid, info.diagonal, vo);
  ASSERT_TRUE(pair.has_value());
  ValidationResult result;
  result.symmetries.push_back(SymmetryFromPatchPair(net, net, *pair, NetArea(net)));
  result.correspondences.push_back(pair->matches);
  result.cluster_symmetry = {0};
  const double before = result.symmetries[0].coverage;
  const size_t faces_before = result.symmetries[0].patch_a.faces.size();
  // The block alone: about 93% of the area, not a whole-part symmetry.
  ASSERT_GT(before, 0.85);
  ASSERT_LT(before, 0.985);
  EXPECT_FALSE(IsWholePartSymmetry(result.symmetries[0]));

  EXPECT_EQ(CompleteSymmetries(net, info.centroid, info.bbox, vo, &result), 1);
  ASSERT_EQ(result.symmetries.size(), 1u);
  const Symmetry& after = result.symmetries[0];
  EXPECT_GT(after.coverage, 0.985);
  EXPECT_EQ(after.params.cls, IsometryClass::kReflection);
  EXPECT_NEAR(std::abs(after.params.plane_normal.x()), 1.0, 1e-3);
  EXPECT_TRUE(IsWholePartSymmetry(after));
  // The block's 6 faces before, and every one of the 18 after.
  EXPECT_LE(faces_before, 6u);
  EXPECT_EQ(after.patch_a.faces.size(), 18u);
  EXPECT_EQ(result.correspondences[0].a.size(), result.correspondences[0].b.size());
  EXPECT_EQ(result.cluster_symmetry[0], 0);
}

TEST(SymmetryCompletionTest, TranslationsAndSymmetriesOutsideTheRangeAreLeftAlone) {
  absl::StatusOr<testing::SampledShape> s =
      testing::SampleShape(ThreeBodies(), testing::WithSpacing(0.5));
  ASSERT_TRUE(s.ok()) << s.status();
  ValidationResult result;
  Symmetry t;
  t.params.cls = IsometryClass::kTranslation;
  t.transform = RigidTransform::Translation(Vec3(28, 0, 0));
  t.coverage = 0.9;
  Symmetry low;
  low.params.cls = IsometryClass::kReflection;
  low.transform = RigidTransform::Mirror(Vec3(1, 0, 0), Vec3(0, 0, 0));
  low.coverage = 0.5;
  result.symmetries = {t, low};
  result.correspondences.resize(2);
  EXPECT_EQ(CompleteSymmetries(s->net, s->model.info().centroid, s->model.info().bbox,
                               ValidationOptions{}, &result),
            0);
  EXPECT_EQ(result.symmetries[0].coverage, 0.9);
  EXPECT_EQ(result.symmetries[1].coverage, 0.5);
}

}  // namespace
}  // namespace isodex
