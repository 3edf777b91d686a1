// PointGrid against brute force, in both of its layouts: a dense grid for
// points filling their box, a hash of occupied cells for points scattered
// over a box of far more cells than points.
#include "core/point_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace isodex {
namespace {

std::vector<int32_t> BruteWithin(const std::vector<Vec3>& pts, const std::vector<int32_t>& ids,
                                 const Vec3& p, double radius) {
  std::vector<int32_t> out;
  for (int32_t i : ids)
    if ((pts[i] - p).squaredNorm() <= radius * radius) out.push_back(i);
  return out;
}

int32_t BruteNearest(const std::vector<Vec3>& pts, const std::vector<int32_t>& ids,
                     const Vec3& p, double radius) {
  int32_t best = -1;
  double d = radius * radius;
  for (int32_t i : ids) {
    const double d2 = (pts[i] - p).squaredNorm();
    if (d2 < d || (d2 == d && best >= 0 && i < best)) {
      d = d2;
      best = i;
    }
  }
  return best;
}

// `spread` points in a unit-ish box, plus `far` points 1e5 away.
void CheckAgainstBruteForce(int far, bool expect_dense) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < 2000; ++i) pts.emplace_back(u(rng), 2 * u(rng), 0.5 * u(rng));
  // Coincident points: ties go to the smallest id.
  pts.push_back(pts[10]);
  pts.push_back(pts[10]);
  for (int i = 0; i < far; ++i) pts.emplace_back(1e5 * (i + 1), -3e4, 7e4);
  std::vector<int32_t> some;  // every other point: an id subset
  for (int32_t i = 0; i < static_cast<int32_t>(pts.size()); i += 2) some.push_back(i);
  for (const bool subset : {false, true}) {
    std::vector<int32_t> ids = subset ? some : std::vector<int32_t>{};
    std::vector<int32_t> all(pts.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int32_t>(i);
    const std::vector<int32_t>& indexed = subset ? some : all;
    PointGrid grid(pts, 0.1, ids);
    EXPECT_EQ(grid.dense(), expect_dense);
    std::vector<int32_t> near;
    for (int q = 0; q < 500; ++q) {
      const Vec3 p(1.2 * u(rng), 2.4 * u(rng), 0.7 * u(rng));
      for (const double r : {0.05, 0.1, 0.25}) {
        grid.Within(p, r, &near);
        std::vector<int32_t> want = BruteWithin(pts, indexed, p, r);
        std::vector<int32_t> got = near;
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, want) << "query " << q << " radius " << r;
        EXPECT_EQ(grid.Nearest(p, r), BruteNearest(pts, indexed, p, r));
      }
    }
    // Point 10 and its two copies (2000, 2001): the smallest indexed id.
    EXPECT_EQ(grid.Nearest(pts[10], 0.05), 10);
    EXPECT_EQ(grid.Nearest(pts.back(), 1.0), BruteNearest(pts, indexed, pts.back(), 1.0));
  }
}

TEST(PointGridTest, DenseGridMatchesBruteForce) { CheckAgainstBruteForce(0, true); }

TEST(PointGridTest, HashedCellsMatchBruteForceForScatteredPoints) {
  CheckAgainstBruteForce(3, false);
}

TEST(PointGridTest, WithinListsCellsInOrderAndPointsInIndexOrder) {
  // Two cells along z, the second given first: the cell of lower z comes
  // first, its points in the order they were indexed, in both layouts.
  for (const bool scattered : {false, true}) {
    std::vector<Vec3> pts = {Vec3(0.05, 0.05, 0.15), Vec3(0.05, 0.05, 0.05),
                             Vec3(0.06, 0.05, 0.05), Vec3(0.05, 0.06, 0.15)};
    if (scattered) pts.emplace_back(1e6, 1e6, 1e6);
    PointGrid grid(pts, 0.1);
    EXPECT_EQ(grid.dense(), !scattered);
    std::vector<int32_t> near;
    grid.Within(Vec3(0.05, 0.05, 0.1), 0.1, &near);
    EXPECT_EQ(near, (std::vector<int32_t>{1, 2, 0, 3}));
  }
}

TEST(PointGridTest, EmptyGridFindsNothing) {
  std::vector<Vec3> pts;
  PointGrid grid(pts, 1.0);
  std::vector<int32_t> near = {5};
  grid.Within(Vec3::Zero(), 1.0, &near);
  EXPECT_TRUE(near.empty());
  EXPECT_EQ(grid.Nearest(Vec3::Zero(), 1.0), -1);
}

}  // namespace
}  // namespace isodex
