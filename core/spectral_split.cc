#include "core/spectral_split.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/kmeans.h"
#include "core/spectral_eigen.h"

namespace isodex {
namespace spectral {
namespace {

// The component's affinity (local indices keep the order of the items, so
// rows arrive sorted) and, in *degree, its row sums.
SparseMatrix ComponentAffinity(const Context& ctx,
                               const std::vector<int>& items,
                               std::vector<int>* local,
                               Eigen::VectorXd* degree) {
  const int n = static_cast<int>(items.size());
  for (int i = 0; i < n; ++i) (*local)[items[i]] = i;
  Eigen::Index nnz = 0;
  for (int i = 0; i < n; ++i) {
    for (SparseMatrix::InnerIterator it(ctx.affinity, items[i]); it; ++it) {
      if ((*local)[it.row()] >= 0) ++nnz;
    }
  }
  SparseMatrix a(n, n);
  a.reserve(nnz);
  *degree = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    a.startVec(i);
    for (SparseMatrix::InnerIterator it(ctx.affinity, items[i]); it; ++it) {
      const int j = (*local)[it.row()];
      if (j < 0) continue;
      a.insertBack(j, i) = it.value();
      (*degree)[i] += it.value();
    }
  }
  a.finalize();
  for (int item : items) (*local)[item] = -1;
  return a;
}

// L = D^-1/2 A D^-1/2.
SparseMatrix NormalizedAffinity(const SparseMatrix& a,
                                const Eigen::VectorXd& degree) {
  const int n = static_cast<int>(a.cols());
  const Eigen::VectorXd inv_sqrt = degree.cwiseSqrt().cwiseInverse();
  SparseMatrix l = a;
  for (int col = 0; col < n; ++col) {
    for (SparseMatrix::InnerIterator it(l, col); it; ++it) {
      it.valueRef() *= inv_sqrt[it.row()] * inv_sqrt[col];
    }
  }
  return l;
}

// Eigengap: the k in [1, k_max] of the largest drop lambda_k - lambda_{k+1}.
int EigengapCount(const Eigen::VectorXd& lambda, int k_max) {
  int k_gap = 1;
  for (int k = 2; k <= k_max; ++k) {
    if (lambda[k - 1] - lambda[k] > lambda[k_gap - 1] - lambda[k_gap]) {
      k_gap = k;
    }
  }
  return k_gap;
}

// The spectral embedding of one component and what the choice of k reads.
struct Embedding {
  const Eigen::MatrixXd& x;  // top eigenvectors, n x nev
  const Eigen::VectorXd& lambda;
  const std::vector<double>& w;
  const SpectralOptions& o;
  uint64_t seed;

  // k-means of the normalised rows of the first k eigenvectors.
  std::vector<int> ClusterRows(int k) const {
    const int n = static_cast<int>(x.rows());
    Eigen::MatrixXd y = x.leftCols(k).transpose();  // k x n, rows of X
    for (int i = 0; i < n; ++i) {
      const double norm = y.col(i).norm();
      if (norm > 0.0) y.col(i) /= norm;
    }
    return KMeans(y, w, k, o, seed + 0x9E3779B97F4A7C15ULL * k);
  }
  // Confident: 1 - lambda_{k+1} >= confident_gap * (1 - lambda_k).
  bool Confident(int k) const {
    return 1.0 - lambda[k] >= o.confident_gap * (1.0 - lambda[k - 1]);
  }
};

// Block ratio (paper eq. 13) over k' in [2, k_max], near-ties to larger k;
// `single` when no ratio is finite.
Split BlockRatioSplit(const Embedding& e, const SparseMatrix& a, int k_max,
                      const Split& single) {
  std::vector<double> ratios;
  std::vector<std::vector<int>> labelings;
  for (int k = 2; k <= k_max; ++k) {
    labelings.push_back(e.ClusterRows(k));
    ratios.push_back(BlockRatio(a, labelings.back(), k));
  }
  const double best = *std::min_element(ratios.begin(), ratios.end());
  if (!std::isfinite(best)) return single;
  for (int k = k_max; k >= 2; --k) {
    if (ratios[k - 2] <= best + e.o.ratio_tolerance) {
      return Split{std::move(labelings[k - 2]), e.Confident(k)};
    }
  }
  return single;
}

}  // namespace

double BlockRatio(const SparseMatrix& a, const std::vector<int>& labels,
                  int k) {
  if (k < 2) return 0.0;
  Eigen::MatrixXd squares = Eigen::MatrixXd::Zero(k, k);
  for (int col = 0; col < a.outerSize(); ++col) {
    if (labels[col] < 0) continue;
    for (SparseMatrix::InnerIterator it(a, col); it; ++it) {
      const int row = static_cast<int>(it.row());
      if (labels[row] < 0) continue;
      squares(labels[row], labels[col]) += it.value() * it.value();
    }
  }
  double sum = 0.0;
  for (int p = 0; p < k; ++p) {
    if (squares(p, p) <= 0.0) return std::numeric_limits<double>::infinity();
    for (int q = 0; q < k; ++q) {
      if (q != p) sum += std::sqrt(squares(p, q) / squares(p, p));
    }
  }
  return sum / (k * (k - 1.0));
}

absl::StatusOr<Split> SplitComponent(const Context& ctx,
                                     const std::vector<int>& items,
                                     std::vector<int>* local, uint64_t seed) {
  const SpectralOptions& o = *ctx.options;
  const int n = static_cast<int>(items.size());
  const Split single{std::vector<int>(n, 0), false};
  if (n < 2 * o.min_cluster_size || n < 3) return single;
  Eigen::VectorXd degree;
  const SparseMatrix a = ComponentAffinity(ctx, items, local, &degree);
  const SparseMatrix l = NormalizedAffinity(a, degree);

  // Eigenvectors once for max_clusters; every k' uses a prefix.
  const int nev = std::min(o.max_clusters, n - 1);
  absl::StatusOr<Eigen::MatrixXd> x = TopEigenvectors(l, nev);
  if (!x.ok()) return x.status();
  const Eigen::VectorXd lambda = (x->transpose() * (l * *x)).diagonal();
  const int k_max = std::min(nev - 1, n / o.min_cluster_size);
  if (k_max < 2) return single;
  const int k_gap = EigengapCount(lambda, k_max);
  if (k_gap == 1) return single;

  std::vector<double> w(n);
  for (int i = 0; i < n; ++i) w[i] = ctx.weights[items[i]];
  const Embedding embedding{*x, lambda, w, o, seed};
  if (o.count_rule == ClusterCountRule::kEigengap) {
    return Split{embedding.ClusterRows(k_gap), embedding.Confident(k_gap)};
  }
  return BlockRatioSplit(embedding, a, k_max, single);
}

}  // namespace spectral
}  // namespace isodex
