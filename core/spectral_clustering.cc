#include "core/spectral_clustering.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <random>
#include <utility>
#include <cstdio>
#include <cstdlib>
#include <cstdlib>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymEigsSolver.h>
#include <flann/flann.hpp>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

// Affinities below this are no edge: d > sqrt(ln 1e4) (sigma/2) ~ 3.03 sigma/2.
constexpr double kAffinityCutoff = 1e-4;
constexpr double kPi = 3.14159265358979323846;
// Components up to this size use the dense symmetric eigensolver.
constexpr int kDenseEigenLimit = 400;
// Medoids are exact up to this many members.
constexpr int kExactMedoidLimit = 1000;
// Above it: this many densest members are candidates...
constexpr int kMedoidCandidates = 64;
// ...scored against this many evenly strided members.
constexpr int kMedoidReferences = 1000;
// A pair of parts needs this many boundary items to be adjacent.
constexpr int kMinBoundary = 3;

// Per item: (neighbour, exact distance), ascending distance, self excluded.
using NeighborLists = std::vector<std::vector<std::pair<int, double>>>;
using SparseMatrix = Eigen::SparseMatrix<double>;  // column-major

// Uniform double in [0, 1) from 53 random bits (portable, unlike
// std::uniform_real_distribution whose algorithm is unspecified).
double Uniform(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// Index drawn with probability proportional to mass[i] (>= 0, positive sum).
int DrawProportional(const std::vector<double>& mass, double total,
                     std::mt19937_64& rng) {
  const double target = Uniform(rng) * total;
  double acc = 0.0;
  for (size_t i = 0; i < mass.size(); ++i) {
    acc += mass[i];
    if (acc > target) return static_cast<int>(i);
  }
  for (size_t i = mass.size(); i-- > 0;) {
    if (mass[i] > 0.0) return static_cast<int>(i);
  }
  return 0;
}

double Median(std::vector<double> v) {
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

// The q-quantile (0 <= q <= 1, nearest rank) of a non-empty sample.
double Quantile(std::vector<double> v, double q) {
  const size_t rank = std::min(
      v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + rank, v.end());
  return v[rank];
}
static double EnvD(const char* n, double d) { const char* v = getenv(n); return v ? atof(v) : d; }

// One seeded weighted k-means run (k-means++ seeding, Lloyd iterations) on
// the columns of `points` (d x n). Returns labels; *inertia gets the
// weighted sum of squared distances.
std::vector<int> KMeansRun(const Eigen::MatrixXd& points,
                           const std::vector<double>& w, int k,
                           int max_iterations, std::mt19937_64& rng,
                           Eigen::MatrixXd* centers, double* inertia) {
  const int n = static_cast<int>(points.cols());
  const int d = static_cast<int>(points.rows());
  centers->resize(d, k);
  // k-means++: first centre by weight, the next ones by weight * D^2.
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  std::vector<double> mass(w);
  double total = std::accumulate(w.begin(), w.end(), 0.0);
  for (int c = 0; c < k; ++c) {
    const int pick = total > 0.0 ? DrawProportional(mass, total, rng)
                                 : static_cast<int>(rng() % n);
    centers->col(c) = points.col(pick);
    total = 0.0;
    for (int i = 0; i < n; ++i) {
      nearest[i] = std::min(nearest[i],
                            (points.col(i) - centers->col(c)).squaredNorm());
      mass[i] = w[i] * nearest[i];
      total += mass[i];
    }
  }
  std::vector<int> labels(n, -1);
  std::vector<double> dist2(n, 0.0);
  for (int iter = 0; iter < max_iterations; ++iter) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (int c = 0; c < k; ++c) {
        const double dd = (points.col(i) - centers->col(c)).squaredNorm();
        if (dd < best_d) best_d = dd, best = c;
      }
      dist2[i] = best_d;
      if (labels[i] != best) labels[i] = best, changed = true;
    }
    if (!changed) break;
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(d, k);
    std::vector<double> mass_c(k, 0.0);
    for (int i = 0; i < n; ++i) {
      sums.col(labels[i]) += w[i] * points.col(i);
      mass_c[labels[i]] += w[i];
    }
    for (int c = 0; c < k; ++c) {
      if (mass_c[c] > 0.0) {
        centers->col(c) = sums.col(c) / mass_c[c];
      } else {
        // Empty cluster: restart it at the worst-fitted point.
        const int far = static_cast<int>(
            std::max_element(dist2.begin(), dist2.end()) - dist2.begin());
        centers->col(c) = points.col(far);
        dist2[far] = 0.0;
      }
    }
  }
  *inertia = 0.0;
  for (int i = 0; i < n; ++i) *inertia += w[i] * dist2[i];
  return labels;
}

// Best of `restarts` k-means runs on the columns of `points`; above
// options.kmeans_sample columns, fitted on a seeded subsample and then every
// column assigned to its nearest centre.
std::vector<int> KMeans(const Eigen::MatrixXd& points,
                        const std::vector<double>& w, int k,
                        const SpectralOptions& options, uint64_t seed) {
  const int n = static_cast<int>(points.cols());
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd fit_points;
  std::vector<double> fit_w;
  const Eigen::MatrixXd* fit = &points;
  const std::vector<double>* fit_weights = &w;
  if (n > options.kmeans_sample) {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    for (int i = 0; i < options.kmeans_sample; ++i) {  // partial shuffle
      const int j = i + static_cast<int>(rng() % (n - i));
      std::swap(order[i], order[j]);
    }
    order.resize(options.kmeans_sample);
    std::sort(order.begin(), order.end());
    fit_points.resize(points.rows(), options.kmeans_sample);
    fit_w.resize(options.kmeans_sample);
    for (int i = 0; i < options.kmeans_sample; ++i) {
      fit_points.col(i) = points.col(order[i]);
      fit_w[i] = w[order[i]];
    }
    fit = &fit_points;
    fit_weights = &fit_w;
  }
  Eigen::MatrixXd best_centers;
  double best_inertia = std::numeric_limits<double>::infinity();
  for (int run = 0; run < options.kmeans_restarts; ++run) {
    Eigen::MatrixXd centers;
    double inertia = 0.0;
    KMeansRun(*fit, *fit_weights, k, options.kmeans_max_iterations, rng,
              &centers, &inertia);
    if (inertia < best_inertia) best_inertia = inertia, best_centers = centers;
  }
  std::vector<int> labels(n, 0);
  for (int i = 0; i < n; ++i) {
    (best_centers.colwise() - points.col(i))
        .colwise()
        .squaredNorm()
        .minCoeff(&labels[i]);
  }
  return labels;
}

// The top `nev` eigenvectors (largest eigenvalues first) of the symmetric
// matrix l.
absl::StatusOr<Eigen::MatrixXd> TopEigenvectors(const SparseMatrix& l,
                                                int nev) {
  const int n = static_cast<int>(l.rows());
  if (n <= kDenseEigenLimit) {
    const Eigen::MatrixXd dense(l);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(dense);
    if (solver.info() != Eigen::Success) {
      return absl::InternalError("dense eigensolver failed");
    }
    Eigen::MatrixXd top(n, nev);
    for (int c = 0; c < nev; ++c) {
      top.col(c) = solver.eigenvectors().col(n - 1 - c);
    }
    return top;
  }
  Spectra::SparseSymMatProd<double> op(l);
  int ncv = std::min(n, std::max(2 * nev + 1, nev + 20));
  for (int attempt = 0; attempt < 3; ++attempt) {
    Spectra::SymEigsSolver<Spectra::SparseSymMatProd<double>> solver(op, nev,
                                                                     ncv);
    solver.init();
    solver.compute(Spectra::SortRule::LargestAlge, 1000, 1e-8);
    if (solver.info() == Spectra::CompInfo::Successful) {
      return Eigen::MatrixXd(solver.eigenvectors());
    }
    ncv = std::min(n, 2 * ncv);  // a larger Krylov space converges faster
  }
  return absl::InternalError(
      absl::StrCat("Lanczos did not converge on ", n, " items"));
}

// Mean over ordered pairs a != b of ||A_ab||_F / ||A_aa||_F (paper eq. 13).
// +inf when a cluster has no internal affinity (e.g. a singleton).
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

// Everything the per-component steps read.
struct Context {
  const ClusterProblem* problem;
  const SpectralOptions* options;
  std::vector<double> weights;
  SparseMatrix affinity;        // symmetric, zero diagonal, entries >= cutoff
  NeighborLists neighbors;      // k-NN lists (exact distances)
  std::vector<double> log_density;  // -m log r_kd, the valley-test density
};

// Merges adjacent parts of a component that no density valley separates
// (step 5 of the header). `labels` are local part labels 0..k-1 of the
// component items `items`; `local` maps item -> local index (or -1).
// Returns the compacted labels.
std::vector<int> MergeWithoutValley(const Context& ctx,
                                    const std::vector<int>& items,
                                    const std::vector<int>& local,
                                    std::vector<int> labels, int k) {
  const int kb = std::min<int>(ctx.options->density_neighbors,
                               ctx.options->knn);
  const double log_threshold = std::log(ctx.options->merge_valley);
  while (k > 1) {
    std::vector<std::vector<double>> part_density(k);
    std::vector<std::vector<double>> boundary(k * k);  // key a * k + b, a < b
    for (size_t i = 0; i < items.size(); ++i) {
      const int item = items[i];
      const int a = labels[i];
      part_density[a].push_back(ctx.log_density[item]);
      int seen[64];
      int n_seen = 0;
      const auto& list = ctx.neighbors[item];
      for (int r = 0; r < std::min<int>(kb, list.size()); ++r) {
        const int j = local[list[r].first];
        if (j < 0 || labels[j] == a) continue;
        const int b = labels[j];
        if (std::find(seen, seen + n_seen, b) != seen + n_seen) continue;
        if (n_seen < 64) seen[n_seen++] = b;
        boundary[std::min(a, b) * k + std::max(a, b)].push_back(
            ctx.log_density[item]);
      }
    }
    std::vector<double> median(k);
    for (int a = 0; a < k; ++a) median[a] = Quantile(part_density[a], EnvD("QP", 0.5));
    int best_a = -1, best_b = -1;
    double best = -std::numeric_limits<double>::infinity();
    for (int a = 0; a < k; ++a) {
      for (int b = a + 1; b < k; ++b) {
        const auto& border = boundary[a * k + b];
        if (static_cast<int>(border.size()) < kMinBoundary) continue;
        const double valley =
            Quantile(border, EnvD("QB", 0.5)) - std::min(median[a], median[b]);
        if (getenv("CLU_DEBUG")) fprintf(stderr, "   pair %d-%d |B|=%zu valley=%.3f (%zu,%zu)\n", a, b, border.size(), std::exp(valley), part_density[a].size(), part_density[b].size());
        if (valley >= log_threshold && valley > best) {
          best = valley, best_a = a, best_b = b;
        }
      }
    }
    if (best_a < 0) break;
    // Merge best_b into best_a, then compact labels.
    for (int& l : labels) {
      if (l == best_b) l = best_a;
      if (l > best_b) --l;
    }
    --k;
  }
  return labels;
}

// Clusters one connected component of core items (step 4-5 of the header)
// into parts, returned as lists of item indices.
absl::StatusOr<std::vector<std::vector<int>>> SplitComponent(
    const Context& ctx, const std::vector<int>& items, std::vector<int>* local,
    uint64_t seed) {
  const SpectralOptions& o = *ctx.options;
  const int n = static_cast<int>(items.size());
  std::vector<std::vector<int>> single = {items};
  if (n < 2 * o.min_cluster_size || n < 3) return single;
  for (int i = 0; i < n; ++i) (*local)[items[i]] = i;

  // Component affinity and L = D^-1/2 A D^-1/2.
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd degree = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    for (SparseMatrix::InnerIterator it(ctx.affinity, items[i]); it; ++it) {
      const int j = (*local)[it.row()];
      if (j < 0) continue;
      triplets.emplace_back(j, i, it.value());
      degree[i] += it.value();
    }
  }
  SparseMatrix a(n, n);
  a.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::VectorXd inv_sqrt = degree.cwiseSqrt().cwiseInverse();
  SparseMatrix l = inv_sqrt.asDiagonal() * a * inv_sqrt.asDiagonal();

  const int nev = std::min(o.max_clusters, n - 1);
  absl::StatusOr<Eigen::MatrixXd> x = TopEigenvectors(l, nev);
  if (!x.ok()) {
    for (int item : items) (*local)[item] = -1;
    return x.status();
  }
  std::vector<double> w(n);
  for (int i = 0; i < n; ++i) w[i] = ctx.weights[items[i]];
  if (getenv("CLU_EIG")) { Eigen::VectorXd lx = (x->transpose() * (l * *x)).diagonal(); fprintf(stderr, "  eig n=%d:", n); for (int c = 0; c < nev; ++c) fprintf(stderr, " %.4f", lx[c]); fprintf(stderr, "\n"); }

  // k = argmin over k' of the block ratio (paper eq. 13).
  const int k_max = std::min(nev, n / o.min_cluster_size);
  std::vector<double> ratios;
  std::vector<std::vector<int>> all_labels;
  std::vector<int> best_labels;
  int best_k = 1;
  for (int k = 2; k <= k_max; ++k) {
    Eigen::MatrixXd y = x->leftCols(k).transpose();  // k x n
    for (int i = 0; i < n; ++i) {
      const double norm = y.col(i).norm();
      if (norm > 0.0) y.col(i) /= norm;
    }
    std::vector<int> labels =
        KMeans(y, w, k, o, seed + 0x9E3779B97F4A7C15ULL * k);
    const double ratio = BlockRatio(a, labels, k);
    if (getenv("CLU_DEBUG")) fprintf(stderr, "  comp n=%d k=%d ratio=%g\n", n, k, ratio);
    ratios.push_back(ratio);
    all_labels.push_back(std::move(labels));
  }
  Eigen::VectorXd lam = (x->transpose() * (l * *x)).diagonal();
  int k_gap = 1; double gap = -1;
  for (int k = 1; k <= k_max && k < nev; ++k) { if (lam[k-1]-lam[k] > gap) gap = lam[k-1]-lam[k], k_gap = k; }
  const int ksel = (int)EnvD("KSEL", 0);
  if (ksel == 1) {
    best_k = k_gap; if (k_gap >= 2) best_labels = all_labels[k_gap-2];
  } else if (ksel == 2 || ksel == 3) {
    if (k_gap >= 2 && !ratios.empty()) {
      const double tol = ksel == 2 ? 0.0 : o.ratio_tolerance;
      const double best_ratio = *std::min_element(ratios.begin(), ratios.end());
      for (int k = k_max; k >= 2; --k) if (ratios[k - 2] <= best_ratio + tol) { best_k = k; best_labels = all_labels[k-2]; break; }
    }
  } else
  if (!ratios.empty()) {
    const double best_ratio =
        *std::min_element(ratios.begin(), ratios.end());
    for (int k = k_max; k >= 2; --k) {
      if (ratios[k - 2] <= best_ratio + o.ratio_tolerance) {
        best_k = k;
        best_labels = std::move(all_labels[k - 2]);
        break;
      }
    }
    if (!std::isfinite(best_ratio)) best_k = 1;
  }
  std::vector<std::vector<int>> parts;
  if (best_k < 2) {
    parts = single;
  } else {
    const std::vector<int> labels =
        MergeWithoutValley(ctx, items, *local, best_labels, best_k);
    const int k = *std::max_element(labels.begin(), labels.end()) + 1;
    if (getenv("CLU_DEBUG")) fprintf(stderr, "  comp n=%d best_k=%d merged_k=%d\n", n, best_k, k);
    parts.assign(k, {});
    for (int i = 0; i < n; ++i) parts[labels[i]].push_back(items[i]);
  }
  for (int item : items) (*local)[item] = -1;
  return parts;
}

absl::Status Validate(const ClusterProblem& p, const SpectralOptions& o) {
  if (p.size < 0) return absl::InvalidArgumentError("size < 0");
  if (p.dimension < 1) return absl::InvalidArgumentError("dimension < 1");
  if (!(p.extent >= 0.0)) return absl::InvalidArgumentError("extent < 0");
  if (p.size > 1 && !p.distance) {
    return absl::InvalidArgumentError("distance is empty");
  }
  if (!p.features.empty()) {
    if (static_cast<int>(p.features.size()) != p.size) {
      return absl::InvalidArgumentError("features.size() != size");
    }
    for (const auto& f : p.features) {
      if (f.size() != p.features[0].size() || f.size() == 0) {
        return absl::InvalidArgumentError("features of unequal dimension");
      }
    }
  }
  if (!p.weights.empty()) {
    if (static_cast<int>(p.weights.size()) != p.size) {
      return absl::InvalidArgumentError("weights.size() != size");
    }
    for (double w : p.weights) {
      if (!(w > 0.0)) return absl::InvalidArgumentError("weight <= 0");
    }
  }
  if (p.size > o.dense_limit && p.features.empty()) {
    return absl::InvalidArgumentError("features needed above dense_limit");
  }
  if (o.max_clusters < 2 || o.kmeans_restarts < 1 ||
      o.kmeans_max_iterations < 1 || o.kmeans_sample < 2 || o.knn < 2 ||
      o.density_neighbors < 1 || o.min_cluster_size < 1 ||
      o.dense_limit < 0 || !(o.merge_valley > 0.0) ||
      !(o.ratio_tolerance >= 0.0) ||
      !(o.core_contrast >= 0.0) || !(o.cluster_contrast >= 0.0) ||
      !(o.attach_affinity >= 0.0)) {
    return absl::InvalidArgumentError("spectral options out of range");
  }
  return absl::OkStatus();
}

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

// Medoid and mean distance to it.
void MedoidAndSpread(const ClusterProblem& p, const std::vector<double>& degree,
                     Cluster* c) {
  const std::vector<int>& m = c->members;
  const int n = static_cast<int>(m.size());
  std::vector<int> candidates = m, references = m;
  if (n > kExactMedoidLimit) {
    std::stable_sort(candidates.begin(), candidates.end(),
                     [&](int a, int b) { return degree[a] > degree[b]; });
    candidates.resize(kMedoidCandidates);
    references.clear();
    for (int r = 0; r < kMedoidReferences; ++r) {
      references.push_back(m[static_cast<size_t>(r) * n / kMedoidReferences]);
    }
  }
  double best = std::numeric_limits<double>::infinity();
  for (int cand : candidates) {
    double sum = 0.0;
    for (int r : references) sum += (r == cand) ? 0.0 : p.distance(cand, r);
    if (sum < best) best = sum, c->medoid = cand;
  }
  double total = 0.0;
  for (int i : m) total += (i == c->medoid) ? 0.0 : p.distance(c->medoid, i);
  c->spread = n > 0 ? total / n : 0.0;
}

}  // namespace

absl::StatusOr<Clustering> SpectralClusters(const ClusterProblem& problem,
                                            const SpectralOptions& options) {
  if (absl::Status s = Validate(problem, options); !s.ok()) return s;
  const int n = problem.size;
  const int m = problem.dimension;
  Clustering result;
  result.labels.assign(n, -1);
  if (n < options.min_cluster_size || n == 0) return result;

  Context ctx;
  ctx.problem = &problem;
  ctx.options = &options;
  ctx.weights = problem.weights.empty() ? std::vector<double>(n, 1.0)
                                        : problem.weights;
  const int knn = std::min(options.knn, n - 1);

  // Step 1: distances (dense: all pairs), k-NN lists, D_max.
  Eigen::MatrixXd dense;  // distances, then affinities (dense path only)
  double d_max = 0.0;
  if (n <= options.dense_limit) {
    dense.resize(n, n);
    for (int j = 0; j < n; ++j) {
      dense(j, j) = 0.0;
      for (int i = j + 1; i < n; ++i) {
        dense(i, j) = dense(j, i) = problem.distance(i, j);
        d_max = std::max(d_max, dense(i, j));
      }
    }
    ctx.neighbors.resize(n);
    std::vector<std::pair<double, int>> row(n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) row[j] = {j == i ? -1.0 : dense(j, i), j};
      std::partial_sort(row.begin(), row.begin() + knn + 1, row.end());
      for (int r = 1; r <= knn; ++r) {
        ctx.neighbors[i].emplace_back(row[r].second, row[r].first);
      }
    }
  } else {
    ctx.neighbors = FeatureNeighbors(problem, knn);
    d_max = EstimateMaxDistance(problem);
    for (const auto& list : ctx.neighbors) {
      if (!list.empty()) d_max = std::max(d_max, list.back().second);
    }
  }

  d_max = std::max(d_max, problem.extent);

  // All items coincide: one cluster, nothing else to decide.
  if (!(d_max > 0.0)) {
    Cluster c;
    c.members.resize(n);
    std::iota(c.members.begin(), c.members.end(), 0);
    c.medoid = 0;
    c.weight = std::accumulate(ctx.weights.begin(), ctx.weights.end(), 0.0);
    c.density = std::numeric_limits<double>::infinity();
    result.clusters.push_back(std::move(c));
    result.labels.assign(n, 0);
    result.k = 1;
    return result;
  }

  // Step 2: sigma and the affinity graph.
  const double d_unif = d_max / std::pow(static_cast<double>(n), 1.0 / m);
  const double sigma = d_unif / 2.0;
  const double inv_s2 = 1.0 / ((sigma / 2.0) * (sigma / 2.0));
  result.scale = sigma;
  std::vector<Eigen::Triplet<double>> triplets;
  if (n <= options.dense_limit) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const double a = std::exp(-dense(i, j) * dense(i, j) * inv_s2);
        if (i != j && a >= kAffinityCutoff) triplets.emplace_back(i, j, a);
      }
    }
    dense.resize(0, 0);
  } else {
    // Symmetrised k-NN graph: each unordered pair once, then both triangles.
    std::vector<std::pair<std::pair<int, int>, double>> edges;
    for (int i = 0; i < n; ++i) {
      for (const auto& [j, d] : ctx.neighbors[i]) {
        const double a = std::exp(-d * d * inv_s2);
        if (a >= kAffinityCutoff) {
          edges.push_back({{std::min(i, j), std::max(i, j)}, a});
        }
      }
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end(),
                            [](const auto& x, const auto& y) {
                              return x.first == y.first;
                            }),
                edges.end());
    triplets.reserve(2 * edges.size());
    for (const auto& [ij, a] : edges) {
      triplets.emplace_back(ij.first, ij.second, a);
      triplets.emplace_back(ij.second, ij.first, a);
    }
  }
  ctx.affinity.resize(n, n);
  ctx.affinity.setFromTriplets(triplets.begin(), triplets.end());
  triplets = {};

  // Step 3: degrees, the uniform-spread null g0, core items.
  const double mean_weight =
      std::accumulate(ctx.weights.begin(), ctx.weights.end(), 0.0) / n;
  const double g0 = std::pow(kPi * m / 16.0, m / 2.0) * mean_weight;
  std::vector<double> degree(n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (SparseMatrix::InnerIterator it(ctx.affinity, i); it; ++it) {
      degree[i] += ctx.weights[it.row()] * it.value();
    }
  }
  std::vector<char> core(n);
  for (int i = 0; i < n; ++i) core[i] = degree[i] >= options.core_contrast * g0;

  // Densities for the valley test: r_kd^-m, in logs.
  const int kd = std::min(options.density_neighbors, knn);
  ctx.log_density.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    if (kd < 1 || ctx.neighbors[i].empty()) continue;
    const double r = ctx.neighbors[i][std::min<int>(kd, ctx.neighbors[i].size()) - 1].second;
    ctx.log_density[i] = -m * std::log(std::max(r, 1e-12 * d_max));
  }

  // Step 4: connected components of the core items.
  std::vector<int> component(n, -1);
  std::vector<std::vector<int>> components;
  for (int start = 0; start < n; ++start) {
    if (!core[start] || component[start] >= 0) continue;
    const int id = static_cast<int>(components.size());
    std::vector<int> items = {start};
    component[start] = id;
    for (size_t q = 0; q < items.size(); ++q) {
      for (SparseMatrix::InnerIterator it(ctx.affinity, items[q]); it; ++it) {
        const int j = static_cast<int>(it.row());
        if (core[j] && component[j] < 0) component[j] = id, items.push_back(j);
      }
    }
    std::sort(items.begin(), items.end());
    components.push_back(std::move(items));
  }

  // Steps 4-6: split each component, keep the dense parts.
  std::vector<int> local(n, -1);
  std::vector<int> cluster_of(n, -1);
  std::vector<Cluster> clusters;
  for (size_t c = 0; c < components.size(); ++c) {
    if (static_cast<int>(components[c].size()) < options.min_cluster_size) {
      continue;
    }
    absl::StatusOr<std::vector<std::vector<int>>> parts = SplitComponent(
        ctx, components[c], &local,
        options.seed ^ (0xD1B54A32D192ED03ULL * (components[c][0] + 1)));
    if (!parts.ok()) return parts.status();
    for (std::vector<int>& part : *parts) {
      if (static_cast<int>(part.size()) < options.min_cluster_size) continue;
      const int id = static_cast<int>(clusters.size());
      for (int i : part) cluster_of[i] = id;
      double internal = 0.0, mass = 0.0;
      for (int i : part) {
        for (SparseMatrix::InnerIterator it(ctx.affinity, i); it; ++it) {
          if (cluster_of[it.row()] == id) {
            internal += ctx.weights[i] * ctx.weights[it.row()] * it.value();
          }
        }
        mass += ctx.weights[i];
      }
      const double density = internal / mass / g0;
      if (getenv("CLU_DEBUG2")) fprintf(stderr, "  part size=%zu density=%.2f\n", part.size(), density);
      if (density < options.cluster_contrast) {
        for (int i : part) cluster_of[i] = -1;
        continue;
      }
      Cluster cluster;
      cluster.members = std::move(part);
      cluster.density = density;
      clusters.push_back(std::move(cluster));
    }
  }

  // Step 6: non-core items join the cluster they have most affinity with.
  std::vector<int> attached(n, -1);
  std::vector<double> pull(clusters.size(), 0.0);
  for (int i = 0; i < n; ++i) {
    if (core[i]) continue;
    std::vector<int> touched;
    for (SparseMatrix::InnerIterator it(ctx.affinity, i); it; ++it) {
      const int c = cluster_of[it.row()];
      if (c < 0) continue;
      if (pull[c] == 0.0) touched.push_back(c);
      pull[c] += ctx.weights[it.row()] * it.value();
    }
    int best = -1;
    for (int c : touched) {
      if (pull[c] >= options.attach_affinity &&
          (best < 0 || pull[c] > pull[best] ||
           (pull[c] == pull[best] && c < best))) {
        best = c;
      }
    }
    for (int c : touched) pull[c] = 0.0;
    attached[i] = best;
  }
  for (int i = 0; i < n; ++i) {
    if (attached[i] >= 0) clusters[attached[i]].members.push_back(i);
  }

  // Representatives, order, labels, final block ratio.
  for (Cluster& c : clusters) {
    std::sort(c.members.begin(), c.members.end());
    for (int i : c.members) c.weight += ctx.weights[i];
    MedoidAndSpread(problem, degree, &c);
  }
  std::sort(clusters.begin(), clusters.end(),
            [](const Cluster& a, const Cluster& b) {
              if (a.weight != b.weight) return a.weight > b.weight;
              if (a.density != b.density) return a.density > b.density;
              return a.members[0] < b.members[0];
            });
  for (size_t c = 0; c < clusters.size(); ++c) {
    for (int i : clusters[c].members) result.labels[i] = static_cast<int>(c);
  }
  result.k = static_cast<int>(clusters.size());
  result.block_ratio = BlockRatio(ctx.affinity, result.labels, result.k);
  result.clusters = std::move(clusters);
  return result;
}

}  // namespace isodex
