// The sample net: adaptive spacing, trimming, cross-face links, pairing
// subset.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "eval/models/shapes.h"
#include "core/point_grid.h"
#include "tests/util/sampled_shape.h"
#include "tests/util/status_matchers.h"

namespace isodex {
namespace {

using testing::SampledShape;
using testing::SampleShape;

std::vector<double> NearestNeighbourDistances(const SampleNet& net) {
  std::vector<Vec3> pos;
  for (const SamplePoint& p : net.points) pos.push_back(p.position);
  PointGrid grid(pos, 3 * net.spacing);
  std::vector<double> out;
  std::vector<int32_t> near;
  for (int i = 0; i < net.size(); ++i) {
    grid.Within(pos[i], 3 * net.spacing, &near);
    double best = INFINITY;
    for (int j : near)
      if (j != i) best = std::min(best, (pos[j] - pos[i]).norm());
    out.push_back(best);
  }
  return out;
}

TEST(SamplerTest, AdaptiveStepsGiveNearlyUniformSpacing) {
  SamplingOptions options;
  options.spacing = 2.0;
  ASSERT_OK_AND_ASSIGN(const SampledShape s, SampleShape(shapes::NonUniformPatch(100.0), options));
  ASSERT_GT(s.net.size(), 1000);
  const std::vector<double> d = NearestNeighbourDistances(s.net);
  const auto [lo, hi] = std::minmax_element(d.begin(), d.end());
  EXPECT_LE(*hi / *lo, 2.0) << "nearest-neighbour spacing from " << *lo << " to " << *hi;
  // The same number of uniform parameter steps would not do: x = 100 u^3
  // over u in [0.1, 1] puts neighbouring columns 100 * 3 u^2 du apart.
  const double du = 0.9 / 50;
  EXPECT_GT((3 * 1.0 * du) / (3 * 0.01 * du), 2.0);
  // Spacing close to h on average.
  double mean = 0;
  for (double x : d) mean += x / d.size();
  EXPECT_NEAR(mean, options.spacing, 0.25 * options.spacing);
}

TEST(SamplerTest, NoSamplesInAHole) {
  SamplingOptions options;
  options.spacing = 1.0;
  const double radius = 8.0;
  ASSERT_OK_AND_ASSIGN(const SampledShape s,
                       SampleShape(shapes::PlateWithHole(60, 40, 5, radius), options));
  int on_top = 0;
  for (const SamplePoint& p : s.net.points) {
    if (std::abs(p.position.z() - 5.0) > 1e-9) continue;
    ++on_top;
    const double r = std::hypot(p.position.x() - 30, p.position.y() - 20);
    EXPECT_GT(r, radius - 1e-9) << "sample inside the hole at r = " << r;
  }
  EXPECT_GT(on_top, 60 * 40 - 3.1416 * radius * radius - 200);
  // The hole's wall is sampled too: points at distance radius from the axis.
  int on_wall = 0;
  for (const SamplePoint& p : s.net.points)
    if (std::abs(std::hypot(p.position.x() - 30, p.position.y() - 20) - radius) < 1e-7) ++on_wall;
  EXPECT_GT(on_wall, 200);
}

TEST(SamplerTest, CrossFaceLinksJoinAdjacentFacesOfASewnShell) {
  SamplingOptions options;
  options.spacing = 1.0;
  ASSERT_OK_AND_ASSIGN(const SampledShape s, SampleShape(shapes::Box(10, 20, 30), options));
  const ModelInfo& info = s.model.info();
  ASSERT_EQ(info.faces.size(), 6u);
  EXPECT_EQ(info.adjacency.size(), 12u);  // every face touches 4 others
  std::set<std::pair<int, int>> linked;
  for (int i = 0; i < s.net.size(); ++i) {
    for (int k = s.net.CrossLinkBegin(i); k < s.net.LinkEnd(i); ++k) {
      const int j = s.net.links[k];
      const int a = s.net.points[i].face, b = s.net.points[j].face;
      EXPECT_NE(a, b);
      EXPECT_LE((s.net.points[i].position - s.net.points[j].position).norm(),
                options.link_radius * options.spacing + 1e-9);
      linked.insert({std::min(a, b), std::max(a, b)});
      // Links are symmetric.
      bool back = false;
      for (int m = s.net.LinkBegin(j); m < s.net.LinkEnd(j); ++m) back |= s.net.links[m] == i;
      EXPECT_TRUE(back);
    }
  }
  EXPECT_EQ(linked.size(), info.adjacency.size());
  for (const auto& pair : info.adjacency) EXPECT_TRUE(linked.count(pair));
}

TEST(SamplerTest, SewnFreeFormFacesAreLinked) {
  // Two B-spline patches sharing the edge y = 20.
  const TopoDS_Shape p = shapes::NonUniformPatch(20);
  const TopoDS_Shape q = shapes::Transformed(p, RigidTransform::Translation(Vec3(0, 20, 0)));
  SamplingOptions options;
  options.spacing = 0.5;
  ASSERT_OK_AND_ASSIGN(const SampledShape s, SampleShape(shapes::Sew({p, q}), options));
  ASSERT_EQ(s.model.info().faces.size(), 2u);
  ASSERT_EQ(s.model.info().adjacency.size(), 1u);
  int links = 0;
  for (int i = 0; i < s.net.size(); ++i) links += s.net.LinkEnd(i) - s.net.CrossLinkBegin(i);
  EXPECT_GT(links / 2, 20);  // about one per point along the 18 mm shared edge
}

TEST(SamplerTest, PairingSubsetIsSeededUniformAndNonUmbilic) {
  SamplingOptions options;
  options.spacing = 0.5;
  options.pairing_samples = 500;
  const TopoDS_Shape shape = shapes::Compound(
      {shapes::FreeFormPatch(20, 20, 3, 1), shapes::Box(10, 10, 10)});
  ASSERT_OK_AND_ASSIGN(const SampledShape a, SampleShape(shape, options));
  ASSERT_OK_AND_ASSIGN(const SampledShape b, SampleShape(shape, options));
  options.seed = 2;
  ASSERT_OK_AND_ASSIGN(const SampledShape c, SampleShape(shape, options));
  ASSERT_EQ(a.net.pairing.size(), 500u);
  EXPECT_EQ(a.net.pairing, b.net.pairing);
  EXPECT_NE(a.net.pairing, c.net.pairing);
  EXPECT_TRUE(std::is_sorted(a.net.pairing.begin(), a.net.pairing.end()));
  for (int i : a.net.pairing) EXPECT_FALSE(a.net.points[i].umbilic);
  // The box (faces 1..6) is all umbilic: the subset lies on the patch.
  for (int i : a.net.pairing) EXPECT_EQ(a.net.points[i].face, 0);
}

TEST(SamplerTest, DefaultSpacingAimsAtTargetPoints) {
  SamplingOptions options;
  options.target_points = 20000;
  ASSERT_OK_AND_ASSIGN(const SampledShape s,
                       SampleShape(shapes::FreeFormPatch(50, 40, 10, 3), options));
  EXPECT_GT(s.net.size(), 14000);
  EXPECT_LT(s.net.size(), 26000);
  double area = 0;
  for (const SamplePoint& p : s.net.points) area += p.area;
  EXPECT_NEAR(area, s.model.info().area, 1e-6 * area);
}

TEST(SamplerTest, RejectsBadSpacing) {
  absl::StatusOr<BrepModel> model = BrepModel::FromShape(shapes::Box(1, 1, 1), "box");
  ASSERT_TRUE(model.ok());
  SamplingOptions options;
  options.spacing = -1;
  EXPECT_FALSE(SampleModel(*model, options).ok());
}

}  // namespace
}  // namespace isodex

namespace isodex {
namespace {

// A mirrored copy (det -1) keeps its normals the mirror images of the
// original's: BRepBuilderAPI_Transform reverses the copied faces.
TEST(SamplerTest, MirroredCopyKeepsMirroredNormals) {
  const TopoDS_Shape patch = shapes::FreeFormPatch(40, 30, 8, 7);
  const RigidTransform mirror = RigidTransform::Mirror(Vec3::UnitX(), 50.0);  // x = 50
  SamplingOptions options;
  options.spacing = 1.0;
  ASSERT_OK_AND_ASSIGN(const SampledShape a, SampleShape(patch, options));
  ASSERT_OK_AND_ASSIGN(const SampledShape b,
                       SampleShape(shapes::Transformed(patch, mirror), options));
  std::vector<Vec3> pos;
  for (const SamplePoint& p : b.net.points) pos.push_back(p.position);
  PointGrid grid(pos, 1.0);
  int checked = 0;
  for (const SamplePoint& p : a.net.points) {
    const int j = grid.Nearest(mirror.Apply(p.position), 0.1);
    if (j < 0) continue;
    ++checked;
    EXPECT_GT((mirror.rotation * p.normal).dot(b.net.points[j].normal), 0.999);
    // A mirror keeps the curvatures (with mirrored outward normals).
    EXPECT_NEAR(p.k1, b.net.points[j].k1, 1e-6 + 1e-3 * std::abs(p.k1));
  }
  EXPECT_GT(checked, a.net.size() / 2);
}

}  // namespace
}  // namespace isodex
