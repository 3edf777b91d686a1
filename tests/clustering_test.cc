// Tests for core/clustering.h (adjusted Rand index), core/spectral_clustering.h
// and core/mean_shift.h. Ground truth: planted Gaussian blobs and uniform
// noise in the unit cube (tests/planted_clusters.h), whose labels are known.
// Blobs are sized relative to the spectral kernel scale s = sigma / 2 (the
// paper's heuristic fixes s from the number of items): touching blobs have
// their centres 4 sd apart with sd = 1.25 s.
#include "core/clustering.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "core/mean_shift.h"
#include "core/spectral_clustering.h"
#include "tests/util/planted_clusters.h"

namespace isodex {
namespace {

constexpr uint64_t kSeeds[] = {11, 22, 33};

// --- helpers ----------------------------------------------------------------

// Fraction of the items of blob b whose label is the label most of them got.
double BlobRecall(const std::vector<int>& truth, const std::vector<int>& labels,
                  int b) {
  std::map<int, int> votes;
  int total = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] != b) continue;
    ++total;
    if (labels[i] >= 0) ++votes[labels[i]];
  }
  int best = 0;
  for (const auto& [label, count] : votes) best = std::max(best, count);
  return total > 0 ? static_cast<double>(best) / total : 0.0;
}

// Fraction of the noise items (truth -1) labelled -1.
double NoiseRejected(const std::vector<int>& truth,
                     const std::vector<int>& labels) {
  int noise = 0, rejected = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] >= 0) continue;
    ++noise;
    if (labels[i] < 0) ++rejected;
  }
  return noise > 0 ? static_cast<double>(rejected) / noise : 1.0;
}

// Every reported cluster is consistent with its labels.
void ExpectConsistent(const Clustering& c, int n) {
  ASSERT_EQ(static_cast<int>(c.labels.size()), n);
  EXPECT_EQ(c.k, static_cast<int>(c.clusters.size()));
  int labelled = 0;
  for (int l : c.labels) {
    ASSERT_GE(l, -1);
    ASSERT_LT(l, c.k);
    if (l >= 0) ++labelled;
  }
  int members = 0;
  for (int k = 0; k < c.k; ++k) {
    const Cluster& cl = c.clusters[k];
    ASSERT_FALSE(cl.members.empty());
    EXPECT_TRUE(std::is_sorted(cl.members.begin(), cl.members.end()));
    for (int i : cl.members) EXPECT_EQ(c.labels[i], k);
    EXPECT_TRUE(
        std::binary_search(cl.members.begin(), cl.members.end(), cl.medoid));
    EXPECT_DOUBLE_EQ(cl.weight, static_cast<double>(cl.members.size()));
    if (k > 0) {
      EXPECT_LE(cl.weight, c.clusters[k - 1].weight);
    }
    members += static_cast<int>(cl.members.size());
  }
  EXPECT_EQ(members, labelled);
}

// Well separated: three blobs on the cube's diagonal.
PlantedPoints Separated(int m, double sd, int per_blob, int noise,
                        uint64_t seed) {
  return PlantClusters(m,
                       {{Point(m, 0.2), sd, per_blob},
                        {Point(m, 0.5), sd, per_blob},
                        {Point(m, 0.2, 0, 0.6), sd, per_blob}},
                       noise, seed);
}

// Touching: k blobs (2 or 3) with centres 4 sd apart, sd = 1.25 s.
PlantedPoints Touching(int m, int k, int n, uint64_t seed) {
  const double sd = 1.25 * KernelScale(m, n);
  const Eigen::VectorXd base = Point(m, 0.4 - 2.0 * sd);
  std::vector<Blob> blobs = {
      {base, sd, n / k}, {Point(m, 0.4 - 2.0 * sd, 0, 4.0 * sd), sd, n / k}};
  if (k == 3)
    blobs.push_back({Point(m, 0.4 - 2.0 * sd, 1, 4.0 * sd), sd, n / k});
  return PlantClusters(m, blobs, 0, seed);
}

// --- AdjustedRandIndex ------------------------------------------------------

TEST(AdjustedRandIndexTest, IdenticalUpToRenamingIsOne) {
  EXPECT_DOUBLE_EQ(AdjustedRandIndex({0, 0, 1, 1, 2}, {5, 5, -1, -1, 7}), 1.0);
}

TEST(AdjustedRandIndexTest, KnownValue) {
  // Contingency [[2, 1, 0], [0, 1, 2]]: index 2, expected 6 * 3 / 15 = 1.2,
  // max 4.5, so ARI = 0.8 / 3.3.
  EXPECT_NEAR(AdjustedRandIndex({0, 0, 0, 1, 1, 1}, {0, 0, 1, 1, 2, 2}),
              0.8 / 3.3, 1e-12);
}

TEST(AdjustedRandIndexTest, IndependentLabelingsNearZero) {
  std::vector<int> a, b;
  for (int i = 0; i < 4000; ++i) {
    a.push_back(i % 4);
    b.push_back((i / 4) % 5);
  }
  EXPECT_NEAR(AdjustedRandIndex(a, b), 0.0, 0.01);
}

TEST(AdjustedRandIndexTest, TrivialPartitions) {
  EXPECT_DOUBLE_EQ(AdjustedRandIndex({}, {}), 1.0);
  EXPECT_DOUBLE_EQ(AdjustedRandIndex({3, 3, 3}, {1, 1, 1}), 1.0);
  EXPECT_DOUBLE_EQ(AdjustedRandIndex({0, 1, 2}, {2, 0, 1}), 1.0);
  EXPECT_DOUBLE_EQ(AdjustedRandIndex({0, 0, 0}, {0, 1, 2}), 0.0);
}

// --- SpectralClusters -------------------------------------------------------

class SpectralDimensionTest : public ::testing::TestWithParam<int> {};

TEST_P(SpectralDimensionTest, WellSeparatedBlobs) {
  const int m = GetParam();
  for (uint64_t seed : kSeeds) {
    const PlantedPoints planted = Separated(m, 0.03, 150, 0, seed);
    const absl::StatusOr<Clustering> c =
        SpectralClusters(EuclideanProblem(planted, m));
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectConsistent(*c, static_cast<int>(planted.points.size()));
    EXPECT_EQ(c->k, 3) << "m=" << m << " seed=" << seed;
    EXPECT_GE(AdjustedRandIndex(planted.truth, c->labels), 0.95);
    EXPECT_LT(c->block_ratio, 0.01);
    for (const Cluster& cl : c->clusters) {
      // The medoid lies in the middle of its blob.
      const int b = planted.truth[cl.medoid];
      const Eigen::VectorXd centre = b == 0   ? Point(m, 0.2)
                                     : b == 1 ? Point(m, 0.5)
                                              : Point(m, 0.2, 0, 0.6);
      EXPECT_LT((planted.points[cl.medoid] - centre).norm(), 0.03 * 2.0);
      EXPECT_GT(cl.density, SpectralOptions().cluster_contrast);
    }
  }
}

TEST_P(SpectralDimensionTest, SingleBlobIsOneCluster) {
  const int m = GetParam();
  for (uint64_t seed : kSeeds) {
    const PlantedPoints planted =
        PlantClusters(m, {{Point(m, 0.5), 0.05, 400}}, 0, seed);
    const absl::StatusOr<Clustering> c =
        SpectralClusters(EuclideanProblem(planted, m));
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectConsistent(*c, 400);
    ASSERT_EQ(c->k, 1) << "m=" << m << " seed=" << seed;
    EXPECT_GE(c->clusters[0].members.size(),
              380u);  // 95%: the fringe may be noise
    EXPECT_EQ(c->block_ratio, 0.0);
  }
}

TEST_P(SpectralDimensionTest, UniformNoiseHasNoCluster) {
  const int m = GetParam();
  for (int n : {400, 3000}) {
    for (uint64_t seed : kSeeds) {
      const PlantedPoints planted = PlantClusters(m, {}, n, seed);
      const absl::StatusOr<Clustering> c =
          SpectralClusters(EuclideanProblem(planted, m));
      ASSERT_TRUE(c.ok()) << c.status();
      ExpectConsistent(*c, n);
      EXPECT_EQ(c->k, 0) << "m=" << m << " n=" << n << " seed=" << seed;
    }
  }
}

TEST_P(SpectralDimensionTest, BlobsInThirtyPercentNoise) {
  const int m = GetParam();
  for (uint64_t seed : kSeeds) {
    // 3 x 140 blob items, 180 noise items: 30% noise.
    const PlantedPoints planted = Separated(m, 0.03, 140, 180, seed);
    const absl::StatusOr<Clustering> c =
        SpectralClusters(EuclideanProblem(planted, m));
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectConsistent(*c, 600);
    EXPECT_EQ(c->k, 3) << "m=" << m << " seed=" << seed;
    for (int b = 0; b < 3; ++b) {
      EXPECT_GE(BlobRecall(planted.truth, c->labels, b), 0.95);
    }
    EXPECT_GE(NoiseRejected(planted.truth, c->labels), 0.7);
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, SpectralDimensionTest,
                         ::testing::Values(2, 3, 5));

// Touching blobs are resolvable where the kernel is narrower than a blob:
// m = 2 and 3 (in 5-D the paper's sigma is wider than such blobs).
class SpectralTouchingTest : public ::testing::TestWithParam<int> {};

TEST_P(SpectralTouchingTest, TwoAndThreeTouchingBlobs) {
  const int m = GetParam();
  for (int k : {2, 3}) {
    for (uint64_t seed : kSeeds) {
      const PlantedPoints planted = Touching(m, k, 402, seed);
      const absl::StatusOr<Clustering> c =
          SpectralClusters(EuclideanProblem(planted, m));
      ASSERT_TRUE(c.ok()) << c.status();
      ExpectConsistent(*c, static_cast<int>(planted.points.size()));
      EXPECT_EQ(c->k, k) << "m=" << m << " seed=" << seed;
      EXPECT_GE(AdjustedRandIndex(planted.truth, c->labels), 0.8);
      EXPECT_GT(c->block_ratio, 0.0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, SpectralTouchingTest,
                         ::testing::Values(2, 3));

TEST(SpectralClustersTest, BlockRatioRuleOnSeparatedAndSingle) {
  SpectralOptions options;
  options.count_rule = ClusterCountRule::kBlockRatio;
  for (int m : {3, 5}) {
    const PlantedPoints separated = Separated(m, 0.03, 150, 0, 5);
    absl::StatusOr<Clustering> c =
        SpectralClusters(EuclideanProblem(separated, m), options);
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ(c->k, 3) << "m=" << m;
    EXPECT_GE(AdjustedRandIndex(separated.truth, c->labels), 0.95);
    const PlantedPoints single =
        PlantClusters(m, {{Point(m, 0.5), 0.05, 300}}, 0, 5);
    c = SpectralClusters(EuclideanProblem(single, m), options);
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ(c->k, 1) << "m=" << m;
  }
}

TEST(SpectralClustersTest, TooFewItems) {
  for (int n : {0, 1, 2, 5}) {
    // Items on distinct corners of the unit cube: never a cluster.
    PlantedPoints spread;
    for (int i = 0; i < n; ++i) {
      spread.points.push_back(
          Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
      spread.truth.push_back(-1);
    }
    absl::StatusOr<Clustering> c =
        SpectralClusters(EuclideanProblem(spread, 3));
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectConsistent(*c, n);
    EXPECT_EQ(c->k, 0) << "n=" << n;
    // Coincident items: a cluster once there are min_cluster_size of them.
    PlantedPoints same = spread;
    for (auto& p : same.points) p = Point(3, 0.5);
    ClusterProblem problem = EuclideanProblem(same, 3);
    problem.extent = 0.0;
    c = SpectralClusters(problem);
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectConsistent(*c, n);
    EXPECT_EQ(c->k, n >= SpectralOptions().min_cluster_size ? 1 : 0);
  }
}

TEST(SpectralClustersTest, DenseAndSparsePathsAgree) {
  const int m = 3;
  const PlantedPoints planted = Separated(m, 0.03, 400, 300, 7);
  const ClusterProblem problem = EuclideanProblem(planted, m);
  SpectralOptions dense_options, sparse_options;
  dense_options.dense_limit = 5000;
  sparse_options.dense_limit = 0;
  const absl::StatusOr<Clustering> dense =
      SpectralClusters(problem, dense_options);
  const absl::StatusOr<Clustering> sparse =
      SpectralClusters(problem, sparse_options);
  ASSERT_TRUE(dense.ok()) << dense.status();
  ASSERT_TRUE(sparse.ok()) << sparse.status();
  EXPECT_EQ(dense->k, 3);
  EXPECT_EQ(sparse->k, 3);
  EXPECT_GE(AdjustedRandIndex(dense->labels, sparse->labels), 0.95);
  EXPECT_GE(AdjustedRandIndex(planted.truth, sparse->labels), 0.9);
  // D_max: exact on the dense path, farthest-point sweeps on the sparse one.
  EXPECT_NEAR(sparse->scale, dense->scale, 1e-12);  // both = the extent
}

TEST(SpectralClustersTest, DeterministicForASeed) {
  const int m = 3;
  const PlantedPoints planted = Touching(m, 3, 600, 3);
  const ClusterProblem problem = EuclideanProblem(planted, m);
  for (int dense_limit : {5000, 0}) {
    SpectralOptions options;
    options.dense_limit = dense_limit;
    const absl::StatusOr<Clustering> a = SpectralClusters(problem, options);
    const absl::StatusOr<Clustering> b = SpectralClusters(problem, options);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->labels, b->labels);
    ASSERT_EQ(a->k, b->k);
    for (int k = 0; k < a->k; ++k) {
      EXPECT_EQ(a->clusters[k].medoid, b->clusters[k].medoid);
      EXPECT_EQ(a->clusters[k].spread, b->clusters[k].spread);
      EXPECT_EQ(a->clusters[k].density, b->clusters[k].density);
    }
    EXPECT_EQ(a->block_ratio, b->block_ratio);
    // Another seed changes only k-means' draws, not the answer.
    options.seed = 99;
    const absl::StatusOr<Clustering> c = SpectralClusters(problem, options);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->k, a->k);
    EXPECT_GE(AdjustedRandIndex(a->labels, c->labels), 0.95);
  }
}

TEST(SpectralClustersTest, InvariantUnderScaling) {
  // Every scale derives from D_unif, so scaling all distances changes
  // nothing.
  const int m = 3;
  const PlantedPoints planted = Separated(m, 0.03, 150, 100, 4);
  const absl::StatusOr<Clustering> base =
      SpectralClusters(EuclideanProblem(planted, m));
  ASSERT_TRUE(base.ok());
  for (double scale : {1e-6, 1e6}) {
    PlantedPoints scaled = planted;
    for (auto& p : scaled.points) p *= scale;
    ClusterProblem problem = EuclideanProblem(scaled, m);
    problem.extent *= scale;
    const absl::StatusOr<Clustering> c = SpectralClusters(problem);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->labels, base->labels) << "scale " << scale;
    EXPECT_NEAR(c->scale, base->scale * scale, 1e-9 * base->scale * scale);
  }
}

TEST(SpectralClustersTest, UniformWeightsChangeNothing) {
  const int m = 3;
  const PlantedPoints planted = Separated(m, 0.03, 150, 100, 8);
  ClusterProblem problem = EuclideanProblem(planted, m);
  const absl::StatusOr<Clustering> base = SpectralClusters(problem);
  problem.weights.assign(problem.size, 2.5);
  const absl::StatusOr<Clustering> weighted = SpectralClusters(problem);
  ASSERT_TRUE(base.ok() && weighted.ok());
  EXPECT_EQ(weighted->labels, base->labels);
  EXPECT_DOUBLE_EQ(weighted->clusters[0].weight,
                   2.5 * base->clusters[0].members.size());
}

TEST(SpectralClustersTest, NonEuclideanDistanceWithEmbedding) {
  // Manhattan distance; the coordinates are only the neighbour-search
  // embedding (sparse path).
  const int m = 3;
  const PlantedPoints planted = Separated(m, 0.03, 300, 200, 6);
  ClusterProblem problem = EuclideanProblem(planted, m);
  const std::vector<Eigen::VectorXd> points = planted.points;
  problem.distance = [points](int i, int j) {
    return (points[i] - points[j]).lpNorm<1>();
  };
  problem.extent = m;  // the cube's L1 diameter
  SpectralOptions options;
  options.dense_limit = 0;
  const absl::StatusOr<Clustering> c = SpectralClusters(problem, options);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->k, 3);
  for (int b = 0; b < 3; ++b) {
    EXPECT_GE(BlobRecall(planted.truth, c->labels, b), 0.95);
  }
}

TEST(SpectralClustersTest, LoneClumpNeedsExtent) {
  // Without the extent, D_max is the clump's own diameter: it looks like a
  // uniform spread (documented); with it, the clump is a cluster.
  const int m = 3;
  const PlantedPoints planted =
      PlantClusters(m, {{Point(m, 0.5), 0.01, 200}}, 0, 2);
  ClusterProblem problem = EuclideanProblem(planted, m);
  absl::StatusOr<Clustering> c = SpectralClusters(problem);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->k, 1);
  problem.extent = 0.0;
  c = SpectralClusters(problem);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->k, 0);
}

TEST(SpectralClustersTest, InvalidArguments) {
  const PlantedPoints planted = Separated(3, 0.03, 10, 0, 1);
  ClusterProblem good = EuclideanProblem(planted, 3);
  ClusterProblem p = good;
  p.dimension = 0;
  EXPECT_EQ(SpectralClusters(p).status().code(),
            absl::StatusCode::kInvalidArgument);
  p = good;
  p.features.pop_back();
  EXPECT_EQ(SpectralClusters(p).status().code(),
            absl::StatusCode::kInvalidArgument);
  p = good;
  p.weights.assign(p.size, 1.0);
  p.weights[3] = 0.0;
  EXPECT_EQ(SpectralClusters(p).status().code(),
            absl::StatusCode::kInvalidArgument);
  p = good;
  p.features.clear();
  SpectralOptions sparse;
  sparse.dense_limit = 10;
  EXPECT_EQ(SpectralClusters(p, sparse).status().code(),
            absl::StatusCode::kInvalidArgument);
  SpectralOptions bad;
  bad.max_clusters = 1;
  EXPECT_EQ(SpectralClusters(good, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// --- MeanShiftClusters ------------------------------------------------------

// Bandwidth tuned to the blobs (h = sd), the domain the unit cube.
MeanShiftOptions TunedMeanShift(int m, double sd) {
  MeanShiftOptions o;
  o.bandwidth = sd;
  o.domain_min = Eigen::VectorXd::Zero(m);
  o.domain_max = Eigen::VectorXd::Ones(m);
  return o;
}

class MeanShiftDimensionTest : public ::testing::TestWithParam<int> {};

TEST_P(MeanShiftDimensionTest, WellSeparatedBlobs) {
  const int m = GetParam();
  for (uint64_t seed : kSeeds) {
    const PlantedPoints planted = Separated(m, 0.04, 150, 0, seed);
    const absl::StatusOr<Clustering> c =
        MeanShiftClusters(planted.points, TunedMeanShift(m, 0.04));
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectConsistent(*c, 450);
    EXPECT_EQ(c->k, 3) << "m=" << m << " seed=" << seed;
    EXPECT_GE(AdjustedRandIndex(planted.truth, c->labels), 0.95);
  }
}

TEST_P(MeanShiftDimensionTest, TouchingBlobs) {
  const int m = GetParam();
  const double sd = 0.04;
  for (int k : {2, 3}) {
    for (uint64_t seed : kSeeds) {
      std::vector<Blob> blobs = {{Point(m, 0.4), sd, 200},
                                 {Point(m, 0.4, 0, 4.0 * sd), sd, 200}};
      if (k == 3) blobs.push_back({Point(m, 0.4, 1, 4.0 * sd), sd, 200});
      const PlantedPoints planted = PlantClusters(m, blobs, 0, seed);
      const absl::StatusOr<Clustering> c =
          MeanShiftClusters(planted.points, TunedMeanShift(m, sd));
      ASSERT_TRUE(c.ok()) << c.status();
      EXPECT_EQ(c->k, k) << "m=" << m << " seed=" << seed;
      EXPECT_GE(AdjustedRandIndex(planted.truth, c->labels), 0.8);
    }
  }
}

TEST_P(MeanShiftDimensionTest, SingleBlobIsOneCluster) {
  const int m = GetParam();
  for (uint64_t seed : kSeeds) {
    const PlantedPoints planted =
        PlantClusters(m, {{Point(m, 0.5), 0.04, 300}}, 0, seed);
    const absl::StatusOr<Clustering> c =
        MeanShiftClusters(planted.points, TunedMeanShift(m, 0.04));
    ASSERT_TRUE(c.ok()) << c.status();
    ASSERT_EQ(c->k, 1) << "m=" << m << " seed=" << seed;
    EXPECT_GE(c->clusters[0].members.size(), 290u);
  }
}

TEST_P(MeanShiftDimensionTest, UniformNoiseHasNoCluster) {
  const int m = GetParam();
  for (int n : {400, m == 2 ? 1000 : 3000}) {
    for (uint64_t seed : kSeeds) {
      const PlantedPoints planted = PlantClusters(m, {}, n, seed);
      const absl::StatusOr<Clustering> c =
          MeanShiftClusters(planted.points, TunedMeanShift(m, 0.04));
      ASSERT_TRUE(c.ok()) << c.status();
      ExpectConsistent(*c, n);
      EXPECT_EQ(c->k, 0) << "m=" << m << " n=" << n << " seed=" << seed;
    }
  }
}

TEST_P(MeanShiftDimensionTest, BlobsInThirtyPercentNoise) {
  const int m = GetParam();
  for (uint64_t seed : kSeeds) {
    const PlantedPoints planted = Separated(m, 0.04, 140, 180, seed);
    const absl::StatusOr<Clustering> c =
        MeanShiftClusters(planted.points, TunedMeanShift(m, 0.04));
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ(c->k, 3) << "m=" << m << " seed=" << seed;
    for (int b = 0; b < 3; ++b) {
      EXPECT_GE(BlobRecall(planted.truth, c->labels, b), 0.95);
    }
    EXPECT_GE(NoiseRejected(planted.truth, c->labels), 0.7);
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, MeanShiftDimensionTest,
                         ::testing::Values(2, 3, 5));

TEST(MeanShiftClustersTest, TooFewItems) {
  for (int n : {0, 1, 2, 5}) {
    std::vector<Eigen::VectorXd> points;
    for (int i = 0; i < n; ++i) points.push_back(Point(3, 0.1 * i));
    const absl::StatusOr<Clustering> c =
        MeanShiftClusters(points, TunedMeanShift(3, 0.04));
    ASSERT_TRUE(c.ok()) << c.status();
    ExpectConsistent(*c, n);
    EXPECT_EQ(c->k, 0);
  }
}

TEST(MeanShiftClustersTest, FlatKernelAndBinSeeding) {
  const int m = 3;
  const PlantedPoints planted = Separated(m, 0.04, 300, 200, 9);
  const absl::StatusOr<Clustering> exact =
      MeanShiftClusters(planted.points, TunedMeanShift(m, 0.04));
  MeanShiftOptions binned = TunedMeanShift(m, 0.04);
  binned.seed_bin_size = 0.02;
  const absl::StatusOr<Clustering> fast =
      MeanShiftClusters(planted.points, binned);
  MeanShiftOptions flat = TunedMeanShift(m, 0.08);
  flat.kernel = MeanShiftKernel::kFlat;
  const absl::StatusOr<Clustering> flat_c =
      MeanShiftClusters(planted.points, flat);
  ASSERT_TRUE(exact.ok() && fast.ok() && flat_c.ok());
  EXPECT_EQ(exact->k, 3);
  EXPECT_EQ(fast->k, 3);
  EXPECT_EQ(flat_c->k, 3);
  EXPECT_GE(AdjustedRandIndex(exact->labels, fast->labels), 0.95);
  for (int b = 0; b < 3; ++b) {
    EXPECT_GE(BlobRecall(planted.truth, flat_c->labels, b), 0.95);
  }
}

TEST(MeanShiftClustersTest, DeterministicAndWeighted) {
  const int m = 3;
  const PlantedPoints planted = Separated(m, 0.04, 150, 100, 10);
  const absl::StatusOr<Clustering> a =
      MeanShiftClusters(planted.points, TunedMeanShift(m, 0.04));
  const absl::StatusOr<Clustering> b =
      MeanShiftClusters(planted.points, TunedMeanShift(m, 0.04));
  const std::vector<double> twos(planted.points.size(), 2.0);
  const absl::StatusOr<Clustering> w =
      MeanShiftClusters(planted.points, twos, TunedMeanShift(m, 0.04));
  ASSERT_TRUE(a.ok() && b.ok() && w.ok());
  EXPECT_EQ(a->labels, b->labels);
  // Uniform weights scale densities and the null alike.
  EXPECT_EQ(w->labels, a->labels);
  EXPECT_DOUBLE_EQ(w->clusters[0].weight, 2.0 * a->clusters[0].members.size());
}

TEST(MeanShiftClustersTest, InvalidArguments) {
  const std::vector<Eigen::VectorXd> points = {Point(3, 0.0), Point(3, 1.0)};
  MeanShiftOptions o;
  EXPECT_EQ(MeanShiftClusters(points, o).status().code(),
            absl::StatusCode::kInvalidArgument);  // bandwidth 0
  o.bandwidth = 0.1;
  EXPECT_TRUE(MeanShiftClusters(points, o).ok());
  o.domain_min = Eigen::VectorXd::Zero(2);
  o.domain_max = Eigen::VectorXd::Ones(2);
  EXPECT_EQ(MeanShiftClusters(points, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  o = MeanShiftOptions();
  o.bandwidth = 0.1;
  EXPECT_EQ(
      MeanShiftClusters({Point(3, 0.0), Point(2, 0.0)}, o).status().code(),
      absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MeanShiftClusters(points, {1.0}, o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace isodex
