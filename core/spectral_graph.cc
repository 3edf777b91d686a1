#include "core/spectral_graph.h"

#include <algorithm>
#include <cmath>
#include <flann/flann.hpp>

namespace isodex {
namespace spectral {
namespace {

// k-NN lists from the features (FLANN exact k-d tree), then exact distances.
NeighborLists FeatureNeighbors(const ClusterProblem& p, int k) {
  const int n = p.size;
  const int dim = static_cast<int>(p.features[0].size());
  std::vector<double> buffer(static_cast<size_t>(n) * dim);
  for (int i = 0; i < n; ++i) {
    std::copy(p.features[i].data(), p.features[i].data() + dim,
              buffer.begin() + static_cast<size_t>(i) * dim);
  }
  flann::Matrix<double> data(buffer.data(), n, dim);
  flann::Index<flann::L2<double>> index(data,
                                        flann::KDTreeSingleIndexParams(16));
  index.buildIndex();
  std::vector<std::vector<int>> indices;
  std::vector<std::vector<double>> dists;
  index.knnSearch(data, indices, dists, k + 1, flann::SearchParams(-1));
  NeighborLists lists(n);
  for (int i = 0; i < n; ++i) {
    for (int j : indices[i]) {
      if (j == i || j < 0 || static_cast<int>(lists[i].size()) == k) continue;
      lists[i].emplace_back(j, p.distance(i, j));
    }
    std::sort(lists[i].begin(), lists[i].end(),
              [](const auto& x, const auto& y) {
                return x.second < y.second ||
                       (x.second == y.second && x.first < y.first);
              });
  }
  return lists;
}

// Lower bound on max_ij d_ij by four farthest-point sweeps (>= D_max / 2 by
// the triangle inequality; usually exact).
double EstimateMaxDistance(const ClusterProblem& p) {
  int from = 0;
  double best = 0.0;
  for (int sweep = 0; sweep < 4; ++sweep) {
    int far = from;
    double far_d = -1.0;
    for (int j = 0; j < p.size; ++j) {
      const double d = p.distance(from, j);
      if (d > far_d) far_d = d, far = j;
    }
    best = std::max(best, far_d);
    if (far == from) break;
    from = far;
  }
  return best;
}

}  // namespace

double NeighborsAndMaxDistance(const ClusterProblem& p, int knn, bool dense,
                               NeighborLists* neighbors,
                               Eigen::MatrixXd* distances) {
  const int n = p.size;
  if (!dense) {
    *neighbors = FeatureNeighbors(p, knn);
    double d_max = EstimateMaxDistance(p);
    for (const auto& list : *neighbors) {
      if (!list.empty()) d_max = std::max(d_max, list.back().second);
    }
    return d_max;
  }
  double d_max = 0.0;
  Eigen::MatrixXd& d = *distances;
  d.resize(n, n);
  // The lower triangle column by column (in memory order), then the upper
  // one mirrored in tiles (a strided copy of a large matrix misses the
  // cache on every element).
  for (int j = 0; j < n; ++j) {
    d(j, j) = 0.0;
    for (int i = j + 1; i < n; ++i) {
      d(i, j) = p.distance(i, j);
      d_max = std::max(d_max, d(i, j));
    }
  }
  constexpr int kTile = 64;
  for (int j0 = 0; j0 < n; j0 += kTile)
    for (int i0 = 0; i0 <= j0; i0 += kTile)
      for (int j = j0; j < std::min(n, j0 + kTile); ++j)
        for (int i = i0; i < std::min(j, i0 + kTile); ++i) d(i, j) = d(j, i);
  neighbors->assign(n, {});
  std::vector<std::pair<double, int>> row(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) row[j] = {j == i ? -1.0 : d(j, i), j};
    // The knn + 1 smallest (distance, index) pairs in order: a selection,
    // then a sort of those only (as std::partial_sort, in O(n)).
    std::nth_element(row.begin(), row.begin() + knn, row.end());
    std::sort(row.begin(), row.begin() + knn + 1);
    for (int r = 1; r <= knn; ++r) {
      (*neighbors)[i].emplace_back(row[r].second, row[r].first);
    }
  }
  return d_max;
}

// Step 2: the affinity graph, exp(-d^2 / s^2) >= kAffinityCutoff, over all
// pairs (dense) or the symmetrised k-NN graph.
SparseMatrix AffinityGraph(const NeighborLists& neighbors,
                           const Eigen::MatrixXd& distances, bool dense,
                           double s) {
  const int n = static_cast<int>(neighbors.size());
  const double inv_s2 = 1.0 / (s * s);
  // Column-by-column fill with rows in increasing order (no triplets: at
  // millions of entries their sort dominates).
  SparseMatrix affinity(n, n);
  if (dense) {
    const double reach2 = -std::log(kAffinityCutoff) / inv_s2;
    affinity.reserve(static_cast<Eigen::Index>(
        (distances.array().square() <= reach2).count()));
    // exp() only near the cutoff's reach or inside it: beyond 1.01 times
    // reach2 the affinity is far below the cutoff (and was never kept).
    const double skip2 = 1.01 * reach2;
    for (int j = 0; j < n; ++j) {
      affinity.startVec(j);
      for (int i = 0; i < n; ++i) {
        const double d2 = distances(i, j) * distances(i, j);
        if (i == j || d2 > skip2) continue;
        const double a = std::exp(-d2 * inv_s2);
        if (a >= kAffinityCutoff) affinity.insertBack(i, j) = a;
      }
    }
    affinity.finalize();
    return affinity;
  }
  // Symmetrised k-NN graph: both directions of every edge, once each.
  NeighborLists columns(n);
  for (int i = 0; i < n; ++i) {
    for (const auto& [j, d] : neighbors[i]) {
      const double a = std::exp(-d * d * inv_s2);
      if (a < kAffinityCutoff) continue;
      columns[j].emplace_back(i, a);
      columns[i].emplace_back(j, a);
    }
  }
  size_t nnz = 0;
  for (auto& column : columns) {
    std::sort(column.begin(), column.end());
    column.erase(std::unique(column.begin(), column.end(),
                             [](const auto& x, const auto& y) {
                               return x.first == y.first;
                             }),
                 column.end());
    nnz += column.size();
  }
  affinity.reserve(static_cast<Eigen::Index>(nnz));
  for (int j = 0; j < n; ++j) {
    affinity.startVec(j);
    for (const auto& [i, a] : columns[j]) affinity.insertBack(i, j) = a;
  }
  affinity.finalize();
  return affinity;
}

}  // namespace spectral
}  // namespace isodex
