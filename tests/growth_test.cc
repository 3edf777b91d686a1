// The growth's building blocks made faster without changing a result
// (issue 16): the ball index's two layouts list the same points in the same
// order, a match without a tie does not depend on the preferred face, and a
// surface test shared by many growths grows the same pairs as one per
// growth. And the exact local surface of cylinders (SurfaceNear) against
// the analytic one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include "core/growth.h"
#include "core/patch_pair.h"
#include "core/validation.h"
#include "tests/util/synthetic_net.h"
#include "tests/util/synthetic_scenes.h"

namespace isodex {
namespace {

// The ids within r of x by brute force, in the index's order: by cell of
// side 2 r (x, y, z lexicographic), then id.
std::vector<int32_t> BallInCellOrder(const std::vector<Vec3>& points,
                                     const Vec3& x, double r) {
  auto cell = [&](double c) { return static_cast<int64_t>(std::floor(c / (2.0 * r))); };
  std::vector<std::tuple<int64_t, int64_t, int64_t, int32_t>> keyed;
  for (int32_t i = 0; i < static_cast<int32_t>(points.size()); ++i) {
    const Vec3& p = points[i];
    if ((p - x).squaredNorm() <= r * r)
      keyed.emplace_back(cell(p.x()), cell(p.y()), cell(p.z()), i);
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int32_t> ids;
  for (const auto& k : keyed) ids.push_back(std::get<3>(k));
  return ids;
}

// A wavy sheet sampled at step h, one row of it twice (coincident points,
// as on the edges that two faces share), crossing zero on every axis.
std::vector<Vec3> Sheet(double h) {
  std::vector<Vec3> points;
  for (int i = -40; i <= 40; ++i)
    for (int j = -40; j <= 40; ++j) {
      const double x = i * h, y = j * h;
      points.emplace_back(x, y, 0.3 * std::sin(3.0 * x) * std::cos(2.0 * y));
    }
  for (int j = -40; j <= 40; ++j) points.push_back(points[40 * 81 + j + 40]);
  return points;
}

TEST(BallIndexTest, BothLayoutsListTheBallInCellOrder) {
  const double h = 0.05, r = 0.08;
  const std::vector<Vec3> points = Sheet(h);
  const BallIndex dense(points, r);
  const BallIndex hashed(points, r, /*max_dense_cells_per_point=*/0.0);
  ASSERT_TRUE(dense.dense());
  ASSERT_FALSE(hashed.dense());
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<size_t> pick(0, points.size() - 1);
  std::normal_distribution<double> jitter(0.0, 0.6 * h);
  std::vector<int32_t> got;
  int64_t listed = 0, with_duplicates = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 x = points[pick(rng)] + Vec3(jitter(rng), jitter(rng), jitter(rng));
    const std::vector<int32_t> expected = BallInCellOrder(points, x, r);
    dense.Within(x, &got);
    ASSERT_EQ(got, expected) << "dense, query " << k;
    hashed.Within(x, &got);
    ASSERT_EQ(got, expected) << "hashed, query " << k;
    listed += static_cast<int64_t>(expected.size());
    with_duplicates += std::any_of(expected.begin(), expected.end(),
                                   [&](int32_t id) { return id >= 81 * 81; });
  }
  // The queries found points, several per ball, and coincident ones.
  EXPECT_GT(listed, 2 * 3000);
  EXPECT_GT(with_duplicates, 10);
}

TEST(BallIndexTest, ScatteredPointsUseTheHashMap) {
  // A few points across a box of 10^6 radii: a dense grid would have
  // ~10^18 cells.
  std::vector<Vec3> points;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  for (int i = 0; i < 200; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  for (int i = 0; i < 20; ++i) points.push_back(points[i] + Vec3(0.3, 0.0, 0.0));
  const BallIndex index(points, 1.0);
  EXPECT_FALSE(index.dense());
  std::vector<int32_t> got;
  for (int i = 0; i < 40; ++i) {
    index.Within(points[i], &got);
    EXPECT_EQ(got, BallInCellOrder(points, points[i], 1.0)) << i;
  }
}

// A plane sampled at step h in two faces split at x = 1, the border column
// of face 0 repeated on face 1 (the copies of an edge point on the faces
// that share the edge).
SampleNet SplitPlane(double h) {
  SampleNet net;
  net.spacing = h;
  auto add = [&](double x, double y, int32_t face) {
    SamplePoint p;
    p.position = Vec3(x, y, 0.0);
    p.umbilic = false;
    p.face = face;
    p.area = h * h;
    net.points.push_back(p);
  };
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 10; ++j) add(i * h, j * h, i * h < 1.0 - 1e-9 ? 0 : 1);
  for (int j = 0; j < 10; ++j) add(9 * h, j * h, 1);
  return net;
}

// A point of a cylinder of radius r about the z axis at angle a, outward
// normal: principal curvature -1/r around (t1), 0 along the axis (t2).
SamplePoint CylinderPoint(double r, double a, double z) {
  SamplePoint p;
  p.position = Vec3(r * std::cos(a), r * std::sin(a), z);
  p.normal = Vec3(std::cos(a), std::sin(a), 0);
  p.t1 = Vec3(-std::sin(a), std::cos(a), 0);
  p.t2 = Vec3::UnitZ();
  p.k1 = -1.0 / r;
  p.k2 = 0.0;
  p.umbilic = false;
  return p;
}

// Far around a thin cylinder (a pin of radius 0.25 mm seen from points a
// millimetre apart) the quadric is far off; the exact cylinder gives each
// point of the surface height 0 and its own normal, and a point off it its
// distance. Near p both agree to second order.
TEST(SurfaceNearTest, CylindersAreExactWhereTheQuadricIsNot) {
  const double r = 0.25;
  const SamplePoint p = CylinderPoint(r, 0.3, 0.0);
  for (double a : {0.3, 1.0, 2.0, 3.0, -2.5})
    for (double z : {-0.9, 0.0, 0.6}) {
      const SamplePoint q = CylinderPoint(r, a, z);
      const LocalSurface e = SurfaceNear(p, q.position, true);
      EXPECT_NEAR(e.height, 0.0, 1e-12) << a << " " << z;
      EXPECT_GT(e.normal.dot(q.normal), 1.0 - 1e-12) << a << " " << z;
      const LocalSurface off = SurfaceNear(p, q.position + 0.01 * q.normal, true);
      EXPECT_NEAR(off.height, 0.01, 1e-12);
    }
  const LocalSurface quadric = SurfaceBelow(p, CylinderPoint(r, 2.0, 0).position);
  EXPECT_GT(std::abs(quadric.height), 0.1);  // the quadric misses by 40% of r
  // Near p, exact and quadric heights agree to second order in the offset.
  const Vec3 near = CylinderPoint(r, 0.32, 0.01).position + 0.001 * p.normal;
  EXPECT_NEAR(SurfaceNear(p, near, true).height, SurfaceBelow(p, near).height, 1e-5);
  // Without `exact`, and for a saddle, it is the quadric.
  EXPECT_EQ(SurfaceNear(p, near, false).height, SurfaceBelow(p, near).height);
  SamplePoint saddle = p;
  saddle.k2 = 0.5 / r;
  const Vec3 x = CylinderPoint(r, 1.0, 0.2).position;
  EXPECT_EQ(SurfaceNear(saddle, x, true).height, SurfaceBelow(saddle, x).height);
  // A sphere (k1 = k2) keeps the quadric too.
  SamplePoint sphere = p;
  sphere.k2 = sphere.k1;
  EXPECT_EQ(SurfaceNear(sphere, x, true).height, SurfaceBelow(sphere, x).height);
}

TEST(SurfaceTestTest, WithoutATieThePreferredFaceChangesNothing) {
  const double h = 0.1;
  const SampleNet net = SplitPlane(h);
  SurfaceTest test(net, net, ValidationOptions{});
  RigidTransform t;
  t.translation = Vec3(0.02, 0.01, 0.0);
  int32_t ties = 0, decided_by_face = 0;
  for (int32_t q = 0; q < net.size(); ++q) {
    const Match m = test.Test(t, q);
    ASSERT_GE(m.b, 0) << q;
    for (int32_t face : {0, 1}) {
      const Match preferred = test.Test(t, q, face);
      if (!m.tie) {
        EXPECT_EQ(preferred.b, m.b) << q;
        EXPECT_EQ(preferred.deviation, m.deviation) << q;
        EXPECT_FALSE(preferred.tie) << q;
      } else {
        decided_by_face += net.points[preferred.b].face == face;
      }
    }
    ties += m.tie;
  }
  // The images near the repeated column are ties, which the preferred face
  // decides either way.
  EXPECT_EQ(ties, 20);
  EXPECT_EQ(decided_by_face, 2 * ties);
}

// The mirror of a three-face free-form bump (as in validation_test).
synthetic::Scene MirrorScene() {
  return synthetic::BuildMultiFaceScene(
      synthetic::FreeFormBump(),
      synthetic::StripsAlongU(synthetic::FreeFormBump(), {-0.3, 0.35}),
      {{RigidTransform{}, 0.0},
       {RigidTransform::Mirror(Vec3(1.0, 0.2, -0.1), 3.0), 0.37}},
      0.05, /*link_faces=*/true, 1500, 7);
}

void ExpectSamePair(const std::optional<GrownPatchPair>& x,
                    const std::optional<GrownPatchPair>& y) {
  ASSERT_EQ(x.has_value(), y.has_value());
  if (!x) return;
  EXPECT_EQ(x->matches.a, y->matches.a);
  EXPECT_EQ(x->matches.b, y->matches.b);
  EXPECT_EQ(x->matches.deviation, y->matches.deviation);
  EXPECT_EQ(x->transform.rotation, y->transform.rotation);
  EXPECT_EQ(x->transform.translation, y->transform.translation);
  EXPECT_EQ(x->rms, y->rms);
  EXPECT_EQ(x->support, y->support);
  EXPECT_EQ(x->frontier, y->frontier);
}

TEST(GrowPatchPairTest, ASharedSurfaceTestGrowsTheSamePairs) {
  const synthetic::Scene scene = MirrorScene();
  const SampleNet& net = scene.net;
  const double diagonal = scene.box.Diagonal();
  Vec3 reference = Vec3::Zero();
  for (const SamplePoint& p : net.points) reference += p.position;
  reference /= net.size();
  const ValidationOptions options;
  SurfaceTest shared(net, net, options);
  // Seeds: true pairs of the mirror (a validating hypothesis), and the same
  // seeds under a transform turned 20 degrees (one that does not).
  const RigidTransform mirror = RigidTransform::Mirror(Vec3(1.0, 0.2, -0.1), 3.0);
  RigidTransform turned = mirror;
  turned.rotation =
      Eigen::AngleAxisd(20.0 * M_PI / 180.0, Vec3::UnitZ()).matrix() * mirror.rotation;
  std::vector<Vote> seeds;
  std::vector<int32_t> ids(net.size());
  for (int32_t i = 0; i < net.size(); ++i) ids[i] = i;
  for (const PointPair& p : synthetic::TrueImagePairs(scene, ids, 0.5 * 0.05)) {
    Vote v;
    v.a = p.a;
    v.b = p.b;
    v.transform = synthetic::TrueTransform(scene, p.a, p.b);
    v.params = ClassifyIsometry(v.transform, reference, diagonal);
    seeds.push_back(v);
    if (seeds.size() == 40) break;
  }
  ASSERT_EQ(seeds.size(), 40u);
  int validated = 0;
  for (const RigidTransform& t : {mirror, turned, mirror}) {
    int64_t own_work = 0, shared_work = 0;
    const std::optional<GrownPatchPair> own = GrowPatchPairCounted(
        net, net, t, IsometryClass::kReflection, seeds, reference, diagonal,
        options, &own_work);
    const std::optional<GrownPatchPair> with_shared = GrowPatchPairCounted(
        net, net, t, IsometryClass::kReflection, seeds, reference, diagonal,
        options, &shared_work, &shared);
    ExpectSamePair(own, with_shared);
    EXPECT_EQ(own_work, shared_work);
    validated += own.has_value();
  }
  EXPECT_EQ(validated, 2);  // the mirror (twice), not the turned one
}

}  // namespace
}  // namespace isodex
