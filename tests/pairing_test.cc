// Pairing, frame orientation and votes on ground-truth nets: a free-form
// patch and exact copies of it (rotated, mirrored, translated, glided, in
// random poses) whose parameterisations are reversed or swapped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <set>

#include "core/isometry.h"
#include "core/orientation.h"
#include "core/pairing.h"
#include "core/votes.h"
#include "tests/util/synthetic_net.h"

namespace isodex {
namespace {

using synthetic::Scene;

constexpr double kSpacing = 0.05;

const Scene& BumpScene() {
  static const Scene* scene = new Scene(synthetic::MixedCopiesScene(
      synthetic::FreeFormBump(), kSpacing, 0.0, 3000, 11));
  return *scene;
}

std::vector<int32_t> AllPoints(const SampleNet& net) {
  std::vector<int32_t> ids(net.size());
  for (int32_t i = 0; i < net.size(); ++i) ids[i] = i;
  return ids;
}

// Ground-truth image pairs of non-umbilic points.
std::vector<PointPair> ImagePairs(const Scene& scene, double tolerance) {
  std::vector<PointPair> out;
  for (const PointPair& p :
       synthetic::TrueImagePairs(scene, AllPoints(scene.net), tolerance))
    if (!scene.net.points[p.a].umbilic && !scene.net.points[p.b].umbilic)
      out.push_back(p);
  return out;
}

bool IsExactImage(const Scene& scene, int32_t a, int32_t b) {
  return scene.net.points[a].face != scene.net.points[b].face &&
         (scene.base_positions[a] - scene.base_positions[b]).norm() <
             1e-6 * kSpacing;
}

// ---- The generator itself -------------------------------------------------

TEST(SyntheticNetTest, CopiesAreExactImagesWithOutwardNormals) {
  const Scene& scene = BumpScene();
  const std::vector<PointPair> pairs = ImagePairs(scene, 1e-6 * kSpacing);
  // 7 faces sampled alike: every point has 6 images, 21 pairs of faces.
  ASSERT_EQ(scene.net.face_count.size(), 7u);
  const int32_t per_face = scene.net.face_count[0];
  for (int32_t count : scene.net.face_count) ASSERT_EQ(count, per_face);
  ASSERT_GT(pairs.size(), 20u * per_face);
  for (const PointPair& p : pairs) {
    const SamplePoint& a = scene.net.points[p.a];
    const SamplePoint& b = scene.net.points[p.b];
    const RigidTransform t = synthetic::TrueTransform(scene, p.a, p.b);
    ASSERT_LT((t.Apply(a.position) - b.position).norm(), 1e-12);
    ASSERT_GT(b.normal.dot(t.rotation * a.normal), 1.0 - 1e-12);
    ASSERT_NEAR(a.k1, b.k1, 1e-9);
    ASSERT_NEAR(a.k2, b.k2, 1e-9);
    // Principal directions map onto principal directions, up to sign, and
    // the signs say whether the copy is mirrored.
    ASSERT_GT(std::abs(b.t1.dot(t.rotation * a.t1)), 1.0 - 1e-9);
    const std::array<int, 2> s = synthetic::TrueSigns(scene, p.a, p.b);
    ASSERT_EQ(s[0] * s[1] > 0, t.rotation.determinant() > 0);
  }
}

// ---- Pairing --------------------------------------------------------------

TEST(PairingTest, WithinNeverPairsSelfOrUmbilicAndStaysBounded) {
  Scene scene = BumpScene();
  // Mark every 7th point umbilic and offer all points, umbilic ones too.
  for (int32_t i = 0; i < scene.net.size(); i += 7)
    scene.net.points[i].umbilic = true;
  PairingOptions options;
  options.max_partners_per_point = 6;
  options.curvature_floor = 1.0 / scene.box.Diagonal();
  const std::vector<int32_t> ids = AllPoints(scene.net);
  const std::vector<PointPair> pairs =
      PairPointsWithin(scene.net, ids, options);
  ASSERT_FALSE(pairs.empty());
  EXPECT_LE(pairs.size(), ids.size() * 6);
  EXPECT_TRUE(std::is_sorted(pairs.begin(), pairs.end()));
  EXPECT_EQ(std::adjacent_find(pairs.begin(), pairs.end()), pairs.end());
  for (const PointPair& p : pairs) {
    ASSERT_LT(p.a, p.b);
    ASSERT_FALSE(scene.net.points[p.a].umbilic);
    ASSERT_FALSE(scene.net.points[p.b].umbilic);
    ASSERT_TRUE(SignaturesMatch(scene.net.points[p.a], scene.net.points[p.b],
                                options.relative_tolerance,
                                options.curvature_floor));
  }
  // Deterministic.
  EXPECT_EQ(PairPointsWithin(scene.net, ids, options), pairs);
}

TEST(PairingTest, WithinFindsTrueImages) {
  const Scene& scene = BumpScene();
  const std::vector<PointPair> pairs =
      PairPointsWithin(scene.net, scene.net.pairing);
  const std::set<std::pair<int32_t, int32_t>> found = [&] {
    std::set<std::pair<int32_t, int32_t>> s;
    for (const PointPair& p : pairs) s.insert({p.a, p.b});
    return s;
  }();
  // Image pairs with both points in the pairing subset.
  const std::set<int32_t> subset(scene.net.pairing.begin(),
                                 scene.net.pairing.end());
  int64_t expected = 0, hit = 0;
  for (const PointPair& p : ImagePairs(scene, 1e-6 * kSpacing)) {
    if (!subset.count(p.a) || !subset.count(p.b)) continue;
    ++expected;
    hit += found.count({p.a, p.b});
  }
  ASSERT_GT(expected, 100);
  EXPECT_GE(static_cast<double>(hit) / expected, 0.95);
  EXPECT_LE(pairs.size(), scene.net.pairing.size() * 20);
}

TEST(PairingTest, BetweenNetsPairsPointsWithTheirMirrorImages) {
  synthetic::Placement mirrored;
  mirrored.transform = RigidTransform::Mirror(Vec3::UnitX(), 2.5);  // x = 2.5
  mirrored.swap_uv = true;
  const Scene a =
      synthetic::BuildScene(synthetic::FreeFormBump(), {{}}, kSpacing, -1, 1);
  const Scene b = synthetic::BuildScene(synthetic::FreeFormBump(), {mirrored},
                                        kSpacing, -1, 2);
  PairingOptions options;
  options.max_partners_per_point = 8;
  const std::vector<PointPair> pairs =
      PairPointsBetween(a.net, a.net.pairing, b.net, b.net.pairing, options);
  std::vector<int32_t> per_a(a.net.size(), 0);
  const double floor = 1.0 / std::max(a.box.Diagonal(), b.box.Diagonal());
  std::set<int32_t> with_image;
  for (const PointPair& p : pairs) {
    ASSERT_GE(p.a, 0);
    ASSERT_LT(p.a, a.net.size());
    ASSERT_GE(p.b, 0);
    ASSERT_LT(p.b, b.net.size());
    ASSERT_TRUE(SignaturesMatch(a.net.points[p.a], b.net.points[p.b], 0.05,
                                floor));
    ++per_a[p.a];
    if ((a.base_positions[p.a] - b.base_positions[p.b]).norm() < 1e-9)
      with_image.insert(p.a);
  }
  EXPECT_LE(*std::max_element(per_a.begin(), per_a.end()), 8);
  // Nearly every point finds its exact mirror image among its partners.
  EXPECT_GE(with_image.size(), 0.95 * a.net.pairing.size());
}

TEST(PairingTest, ConstantCurvatureSpreadsPartnersOverTheFace) {
  // Every point of a cylinder has the same signature: partners must still
  // be bounded and spread over the face, not bunched next to the point.
  const Scene scene = synthetic::BuildScene(
      synthetic::CylinderPatch(1.0, 3.0, 2.0), {{}}, kSpacing, -1, 1);
  PairingOptions options;
  options.max_partners_per_point = 8;
  const std::vector<PointPair> pairs =
      PairPointsWithin(scene.net, scene.net.pairing, options);
  const size_t n = scene.net.pairing.size();
  EXPECT_LE(pairs.size(), n * 8);
  EXPECT_GE(pairs.size(), n * 3);  // each point queries 8, many mutual
  double mean = 0.0;
  for (const PointPair& p : pairs)
    mean += (scene.net.points[p.a].position - scene.net.points[p.b].position)
                .norm();
  mean /= pairs.size();
  // Random pairs on this face are about 1.2 apart; neighbours 0.05.
  EXPECT_GT(mean, 0.5);
}

TEST(PairingTest, TooFewPointsGiveNoPairs) {
  const Scene& scene = BumpScene();
  EXPECT_TRUE(PairPointsWithin(scene.net, {}).empty());
  EXPECT_TRUE(PairPointsWithin(scene.net, {scene.net.pairing[0]}).empty());
  EXPECT_TRUE(
      PairPointsBetween(scene.net, {}, scene.net, scene.net.pairing).empty());
  PairingOptions none;
  none.max_partners_per_point = 0;
  EXPECT_TRUE(PairPointsWithin(scene.net, scene.net.pairing, none).empty());
}

TEST(PairingTest, CoincidentPointsAreNotPaired) {
  // Two copies in the same place: every point coincides with its twin.
  const Scene scene = synthetic::BuildScene(synthetic::FreeFormBump(),
                                            {{}, {}}, kSpacing, -1, 1);
  for (const PointPair& p : PairPointsWithin(scene.net, scene.net.pairing)) {
    ASSERT_GT((scene.net.points[p.a].position - scene.net.points[p.b].position)
                  .norm(),
              0.25 * kSpacing);
  }
}

// ---- Orientation ----------------------------------------------------------

struct RateCase {
  const char* name;
  double grid_shift;
  double step_scale;
};

// The mixed scene of `patch` sampled as `c` says.
Scene RateScene(const synthetic::Patch& patch, const RateCase& c) {
  Scene mixed = synthetic::MixedCopiesScene(patch, kSpacing, c.grid_shift);
  if (c.step_scale == 1.0) return mixed;
  // Same poses, copies sampled with other steps.
  std::vector<synthetic::Placement> placements(mixed.transforms.size());
  for (size_t k = 0; k < placements.size(); ++k) {
    placements[k].transform = mixed.transforms[k];
    placements[k].reverse_u = k % 2 == 1;
    placements[k].swap_uv = k % 3 == 2;
    if (k > 0) placements[k].step_scale = c.step_scale;
  }
  return synthetic::BuildScene(patch, placements, kSpacing);
}

TEST(OrientationTest, RateOnGroundTruthCopies) {
  const RateCase cases[] = {
      {"exact images", 0.0, 1.0},
      {"copies shifted half a step", 0.5, 1.0},
      {"copies sampled 0.8x denser", 0.0, 0.8},
  };
  const std::pair<const char*, synthetic::Patch> patches[] = {
      {"bump", synthetic::FreeFormBump()},
      {"saddle", synthetic::Saddle()},
      {"wavy", synthetic::WavyPatch()},
  };
  const std::pair<const char*, OrientationMethod> methods[] = {
      {"combined (default)", OrientationMethod::kCombined},
      {"curvature ring", OrientationMethod::kCurvatureRing},
      {"geometric", OrientationMethod::kGeometric},
  };
  for (const auto& [patch_name, patch] : patches) {
    for (const RateCase& c : cases) {
      const Scene scene = RateScene(patch, c);
      // With resampled copies the image is the nearest copy point.
      const double tolerance = c.grid_shift == 0.0 && c.step_scale == 1.0
                                   ? 1e-6 * kSpacing
                                   : 0.75 * kSpacing;
      const std::vector<PointPair> pairs = ImagePairs(scene, tolerance);
      ASSERT_GT(pairs.size(), 10000u);
      std::cout << "orientation rate, " << patch_name << ", " << c.name
                << " (" << pairs.size() << " pairs):";
      for (const auto& [method_name, method] : methods) {
        OrientationOptions options;
        options.method = method;
        const double rate = synthetic::OrientationRate(scene, pairs, options);
        std::cout << " " << method_name << " " << rate;
        EXPECT_GE(rate, 0.9) << patch_name << ", " << c.name << ", "
                             << method_name;
      }
      std::cout << "\n";
    }
  }
}

TEST(OrientationTest, DefaultRateOnProposedPairsNearTheTrueImage) {
  // The pairs the pairing proposes whose partner lies within 1.5 spacings
  // of the true image: most votes of a real cluster are of this kind, as
  // the exact image is rarely in the pairing subset.
  const Scene& scene = BumpScene();
  std::vector<PointPair> near;
  for (const PointPair& p : PairPointsWithin(scene.net, scene.net.pairing))
    if (scene.net.points[p.a].face != scene.net.points[p.b].face &&
        (scene.base_positions[p.a] - scene.base_positions[p.b]).norm() <
            1.5 * kSpacing)
      near.push_back(p);
  ASSERT_GT(near.size(), 1000u);
  const double rate = synthetic::OrientationRate(scene, near, {});
  std::cout << "default orientation rate on " << near.size()
            << " proposed pairs within 1.5 h of the image: " << rate << "\n";
  EXPECT_GE(rate, 0.95);
}

TEST(OrientationTest, ExactImageHasZeroResidualAndClearChoice) {
  const Scene& scene = BumpScene();
  // An interior point of the base patch and its reflected copy (face 2).
  int32_t a = -1, b = -1;
  for (const PointPair& p : ImagePairs(scene, 1e-6 * kSpacing)) {
    const Vec3& base = scene.base_positions[p.a];
    if (scene.net.points[p.a].face == 0 && scene.net.points[p.b].face == 2 &&
        base.head<2>().norm() < 0.5) {
      a = p.a;
      b = p.b;
      break;
    }
  }
  ASSERT_GE(a, 0);
  for (OrientationMethod method :
       {OrientationMethod::kCombined, OrientationMethod::kCurvatureRing,
        OrientationMethod::kGeometric}) {
    OrientationOptions options;
    options.method = method;
    const FrameOrientation o = OrientPair(scene.net, a, scene.net, b, options);
    const std::array<int, 2> truth = synthetic::TrueSigns(scene, a, b);
    EXPECT_EQ(o.s1, truth[0]);
    EXPECT_EQ(o.s2, truth[1]);
    EXPECT_EQ(o.s1 * o.s2, -1);  // a mirror: indirect
    // Ring: equal curvatures. Geometric: what remains is the cubic fit's
    // own misfit (fourth-order terms), far below the spacing.
    EXPECT_LT(o.residual, method == OrientationMethod::kCurvatureRing
                              ? 1e-9
                              : 1e-3 * kSpacing);
    EXPECT_LT(o.ambiguity, 0.01);
  }
}

TEST(OrientationTest, BatchEqualsSingleAndOrderIsKept) {
  const Scene& scene = BumpScene();
  std::vector<PointPair> pairs =
      PairPointsWithin(scene.net, scene.net.pairing);
  pairs.resize(200);
  std::reverse(pairs.begin(), pairs.end());
  const std::vector<FrameOrientation> batch =
      OrientPairs(scene.net, scene.net, pairs);
  ASSERT_EQ(batch.size(), pairs.size());
  for (size_t k = 0; k < pairs.size(); k += 37) {
    const FrameOrientation one =
        OrientPair(scene.net, pairs[k].a, scene.net, pairs[k].b);
    EXPECT_EQ(one.s1, batch[k].s1);
    EXPECT_EQ(one.s2, batch[k].s2);
    EXPECT_DOUBLE_EQ(one.residual, batch[k].residual);
  }
}

// ---- Votes ----------------------------------------------------------------

TEST(VotesTest, TrueImagePairsGetTheTrueClassAndTransform) {
  const Scene& scene = BumpScene();
  const Vec3 reference = scene.box.Center();
  const double diagonal = scene.box.Diagonal();
  const VoteOptions options;
  const std::vector<Vote> votes =
      ComputeVotesWithin(scene.net, reference, diagonal, options);
  int64_t image_votes = 0, right_class = 0, right_transform = 0;
  std::set<IsometryClass> classes;
  for (const Vote& v : votes) {
    ASSERT_NE(v.params.cls, IsometryClass::kIdentity);
    if (!IsExactImage(scene, v.a, v.b)) continue;
    ++image_votes;
    const RigidTransform truth = synthetic::TrueTransform(scene, v.a, v.b);
    const IsometryClass true_class =
        ClassifyIsometry(truth, reference, diagonal, options.classify).cls;
    classes.insert(true_class);
    right_class += v.params.cls == true_class;
    right_transform +=
        (v.transform.rotation - truth.rotation).norm() < 1e-9 &&
        (v.transform.translation - truth.translation).norm() < 1e-9 * diagonal;
  }
  ASSERT_GT(image_votes, 200);
  const double accuracy = static_cast<double>(right_class) / image_votes;
  std::cout << "class accuracy on " << image_votes
            << " true-image votes: " << accuracy << "\n";
  EXPECT_GE(accuracy, 0.9);
  EXPECT_GE(static_cast<double>(right_transform) / image_votes, 0.9);
  // The scene exercises every non-identity class.
  for (IsometryClass c :
       {IsometryClass::kTranslation, IsometryClass::kRotation,
        IsometryClass::kScrew, IsometryClass::kReflection,
        IsometryClass::kGlideReflection, IsometryClass::kRotoreflection})
    EXPECT_TRUE(classes.count(c)) << IsometryClassName(c);
}

TEST(VotesTest, PairTransformMapsFrameOntoFrame) {
  const Scene& scene = BumpScene();
  const SamplePoint& a = scene.net.points[100];
  const SamplePoint& b = scene.net.points[5000];
  for (int s1 : {1, -1}) {
    for (int s2 : {1, -1}) {
      const RigidTransform t = PairTransform(a, b, s1, s2);
      EXPECT_LT((t.Apply(a.position) - b.position).norm(), 1e-12);
      EXPECT_LT((t.rotation * a.normal - b.normal).norm(), 1e-12);
      EXPECT_LT((t.rotation * a.t1 - s1 * b.t1).norm(), 1e-12);
      EXPECT_LT((t.rotation * a.t2 - s2 * b.t2).norm(), 1e-12);
      EXPECT_NEAR(t.rotation.determinant(), s1 * s2, 1e-12);
    }
  }
}

TEST(VotesTest, NetWithoutNonUmbilicPointsGivesNoVotes) {
  const Scene flat = synthetic::BuildScene(
      synthetic::FlatPatch(), {{}, {}}, kSpacing, -1, 1);
  ASSERT_GT(flat.net.size(), 0);
  EXPECT_TRUE(flat.net.pairing.empty());
  std::vector<int32_t> all = AllPoints(flat.net);
  EXPECT_TRUE(PairPointsWithin(flat.net, all).empty());
  EXPECT_TRUE(
      ComputeVotesWithin(flat.net, flat.box.Center(), flat.box.Diagonal())
          .empty());
  EXPECT_TRUE(ComputeVotesBetween(flat.net, BumpScene().net,
                                  flat.box.Center(), flat.box.Diagonal())
                  .empty());
  EXPECT_TRUE(VotesFromPairs(flat.net, flat.net, {}, flat.box.Center(),
                             flat.box.Diagonal())
                  .empty());
}

TEST(VotesTest, BetweenNetsMirrorIsIndirect) {
  synthetic::Placement mirrored;
  mirrored.transform = RigidTransform::Mirror(Vec3::UnitY(), 2.0);  // y = 2
  mirrored.reverse_u = true;
  const Scene a =
      synthetic::BuildScene(synthetic::FreeFormBump(), {{}}, kSpacing, -1, 1);
  const Scene b = synthetic::BuildScene(synthetic::FreeFormBump(), {mirrored},
                                        kSpacing, -1, 2);
  const std::vector<Vote> votes =
      ComputeVotesBetween(a.net, b.net, a.box.Center(), a.box.Diagonal());
  int64_t images = 0, reflections = 0;
  for (const Vote& v : votes) {
    if ((a.base_positions[v.a] - b.base_positions[v.b]).norm() > 1e-9)
      continue;
    ++images;
    reflections += v.params.cls == IsometryClass::kReflection &&
                   std::abs(v.params.plane_normal.y()) > 1.0 - 1e-9 &&
                   std::abs(v.params.plane_point.y() - 2.0) < 1e-9;
  }
  ASSERT_GT(images, 1000);
  EXPECT_GE(static_cast<double>(reflections) / images, 0.95);
}

}  // namespace
}  // namespace isodex
