#include "core/spectral_clustering.h"

#include <Spectra/MatOp/SparseGenMatProd.h>
#include <Spectra/SymEigsSolver.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <flann/flann.hpp>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <utility>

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

// The q-quantile (0 <= q <= 1, nearest rank) of a sample; -inf if empty.
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return -std::numeric_limits<double>::infinity();
  const size_t rank = std::min(
      v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + rank, v.end());
  return v[rank];
}

// Squared standard error of the median of a sample, from its median absolute
// deviation: (1.2533 * 1.4826 MAD)^2 / n (normal approximation).
double MedianVariance(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double med = Quantile(v, 0.5);
  std::vector<double> dev(v.size());
  for (size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - med);
  const double sd = 1.4826 * Quantile(dev, 0.5);
  return 1.5708 * sd * sd / static_cast<double>(v.size());
}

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
      nearest[i] =
          std::min(nearest[i], (points.col(i) - centers->col(c)).squaredNorm());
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
  // Both triangles are stored: the general product is the faster one.
  // Tolerance 1e-5: the Rayleigh quotients (eigengaps) come out accurate to
  // ~1e-10 and k-means needs no more; tighter costs twice the restarts on
  // flat spectra.
  Spectra::SparseGenMatProd<double> op(l);
  int ncv = std::min(n, std::max(2 * nev + 1, nev + 40));
  for (int attempt = 0; attempt < 3; ++attempt) {
    Spectra::SymEigsSolver<Spectra::SparseGenMatProd<double>> solver(op, nev,
                                                                     ncv);
    solver.init();
    solver.compute(Spectra::SortRule::LargestAlge, 1000, 1e-5);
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
  const SpectralOptions* options;
  std::vector<double> weights;
  SparseMatrix affinity;    // symmetric, zero diagonal, entries >= cutoff
  NeighborLists neighbors;  // k-NN lists (exact distances)
  std::vector<double> log_density;  // -m log r_kd, the valley-test density
};

// Per part: the (component, sibling) pairs of the confident spectral splits
// it descends from. Parts holding different siblings of one confident split
// never merge.
using Tags = std::vector<std::pair<int, int>>;

bool TagsConflict(const Tags& x, const Tags& y) {
  for (const auto& [split_x, sibling_x] : x) {
    for (const auto& [split_y, sibling_y] : y) {
      if (split_x == split_y && sibling_x != sibling_y) return true;
    }
  }
  return false;
}

// True when `item` is among the first k entries of `list`.
bool InFirstNeighbors(const std::vector<std::pair<int, double>>& list, int item,
                      int k) {
  const int end = std::min<int>(k, list.size());
  for (int r = 0; r < end; ++r) {
    if (list[r].first == item) return true;
  }
  return false;
}

// Merges adjacent parts that no density valley separates (step 5 of the
// header). labels[i] is item i's part in [0, *n_parts) or -1 (not in any
// part). The boundary of parts a and b: the items with a mutual k-NN link
// into the other part (mutual, so that sparse items, whose neighbour lists
// reach far, do not crowd the boundary and fake a valley). Each round merges
// the qualifying pairs in order of decreasing valley ratio, each part at most
// once, until no pair qualifies. Compacts labels, tags and *n_parts.
void MergePartsWithoutValley(const Context& ctx, std::vector<int>* labels,
                             int* n_parts, std::vector<Tags>* tags) {
  const SpectralOptions& o = *ctx.options;
  const int kb = std::min(o.density_neighbors, o.knn);
  const double log_threshold = std::log(o.merge_valley);
  std::vector<int>& label = *labels;
  const int n = static_cast<int>(label.size());
  while (*n_parts > 1) {
    const int k = *n_parts;
    std::vector<std::vector<double>> part_density(k);
    std::map<std::pair<int, int>, std::vector<double>> boundary;
    std::vector<int> seen;
    for (int i = 0; i < n; ++i) {
      const int a = label[i];
      if (a < 0) continue;
      part_density[a].push_back(ctx.log_density[i]);
      seen.clear();
      const auto& list = ctx.neighbors[i];
      for (int r = 0; r < std::min<int>(kb, list.size()); ++r) {
        const int j = list[r].first;
        const int b = label[j];
        if (b < 0 || b == a ||
            std::find(seen.begin(), seen.end(), b) != seen.end() ||
            !InFirstNeighbors(ctx.neighbors[j], i, kb)) {
          continue;
        }
        seen.push_back(b);
        boundary[{std::min(a, b), std::max(a, b)}].push_back(
            ctx.log_density[i]);
      }
    }
    std::vector<double> peak(k), var(k);
    for (int a = 0; a < k; ++a) {
      peak[a] = Quantile(part_density[a], o.valley_quantile);
      var[a] = MedianVariance(part_density[a]);
    }
    struct Candidate {
      double valley;
      int a, b;
    };
    std::vector<Candidate> candidates;
    for (const auto& [ab, border] : boundary) {
      if (static_cast<int>(border.size()) < kMinBoundary ||
          TagsConflict((*tags)[ab.first], (*tags)[ab.second])) {
        continue;
      }
      const int low = peak[ab.first] <= peak[ab.second] ? ab.first : ab.second;
      const double valley = Quantile(border, o.valley_quantile) - peak[low];
      const double se = std::sqrt(MedianVariance(border) + var[low]);
      if (valley >= log_threshold - o.valley_significance * se) {
        candidates.push_back({valley, ab.first, ab.second});
      }
    }
    if (candidates.empty()) break;
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const Candidate& x, const Candidate& y) {
                       return x.valley > y.valley;
                     });
    std::vector<int> target(k);
    std::iota(target.begin(), target.end(), 0);
    std::vector<char> used(k, 0);
    for (const Candidate& c : candidates) {
      if (used[c.a] || used[c.b]) continue;
      used[c.a] = used[c.b] = 1;
      target[c.b] = c.a;
      (*tags)[c.a].insert((*tags)[c.a].end(), (*tags)[c.b].begin(),
                          (*tags)[c.b].end());
    }
    std::vector<int> compact(k, -1);
    std::vector<Tags> new_tags;
    int next = 0;
    for (int a = 0; a < k; ++a) {
      if (target[a] == a) {
        compact[a] = next++;
        new_tags.push_back(std::move((*tags)[a]));
      }
    }
    *tags = std::move(new_tags);
    for (int& l : label) {
      if (l >= 0) l = compact[target[l]];
    }
    *n_parts = next;
  }
}

// Parts of one component: labels[i] in 0..k-1 for items[i].
struct Split {
  std::vector<int> labels;
  // The spectral gap after the k-th eigenvalue is large (confident_gap).
  bool confident = false;
};

// Splits one connected component of core items (step 4 of the header).
// `local` is scratch of size N filled with -1, and left so.
absl::StatusOr<Split> SplitComponent(const Context& ctx,
                                     const std::vector<int>& items,
                                     std::vector<int>* local, uint64_t seed) {
  const SpectralOptions& o = *ctx.options;
  const int n = static_cast<int>(items.size());
  const Split single{std::vector<int>(n, 0), false};
  if (n < 2 * o.min_cluster_size || n < 3) return single;
  for (int i = 0; i < n; ++i) (*local)[items[i]] = i;

  // Component affinity (local indices keep the order of the items, so rows
  // arrive sorted) and L = D^-1/2 A D^-1/2.
  Eigen::Index nnz = 0;
  for (int i = 0; i < n; ++i) {
    for (SparseMatrix::InnerIterator it(ctx.affinity, items[i]); it; ++it) {
      if ((*local)[it.row()] >= 0) ++nnz;
    }
  }
  SparseMatrix a(n, n);
  a.reserve(nnz);
  Eigen::VectorXd degree = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    a.startVec(i);
    for (SparseMatrix::InnerIterator it(ctx.affinity, items[i]); it; ++it) {
      const int j = (*local)[it.row()];
      if (j < 0) continue;
      a.insertBack(j, i) = it.value();
      degree[i] += it.value();
    }
  }
  a.finalize();
  for (int item : items) (*local)[item] = -1;
  const Eigen::VectorXd inv_sqrt = degree.cwiseSqrt().cwiseInverse();
  SparseMatrix l = a;
  for (int col = 0; col < n; ++col) {
    for (SparseMatrix::InnerIterator it(l, col); it; ++it) {
      it.valueRef() *= inv_sqrt[it.row()] * inv_sqrt[col];
    }
  }

  // Eigenvectors once for max_clusters; every k' uses a prefix.
  const int nev = std::min(o.max_clusters, n - 1);
  absl::StatusOr<Eigen::MatrixXd> x = TopEigenvectors(l, nev);
  if (!x.ok()) return x.status();
  const Eigen::VectorXd lambda = (x->transpose() * (l * *x)).diagonal();
  const int k_max = std::min(nev - 1, n / o.min_cluster_size);
  if (k_max < 2) return single;

  // Eigengap: the largest drop lambda_k - lambda_{k+1}, k in [1, k_max].
  int k_gap = 1;
  for (int k = 2; k <= k_max; ++k) {
    if (lambda[k - 1] - lambda[k] > lambda[k_gap - 1] - lambda[k_gap]) {
      k_gap = k;
    }
  }
  if (k_gap == 1) return single;

  std::vector<double> w(n);
  for (int i = 0; i < n; ++i) w[i] = ctx.weights[items[i]];
  auto cluster_rows = [&](int k) {
    Eigen::MatrixXd y = x->leftCols(k).transpose();  // k x n, rows of X
    for (int i = 0; i < n; ++i) {
      const double norm = y.col(i).norm();
      if (norm > 0.0) y.col(i) /= norm;
    }
    return KMeans(y, w, k, o, seed + 0x9E3779B97F4A7C15ULL * k);
  };
  // Confident: 1 - lambda_{k+1} >= confident_gap * (1 - lambda_k).
  auto confident = [&](int k) {
    return 1.0 - lambda[k] >= o.confident_gap * (1.0 - lambda[k - 1]);
  };
  if (o.count_rule == ClusterCountRule::kEigengap) {
    return Split{cluster_rows(k_gap), confident(k_gap)};
  }

  // Block ratio (paper eq. 13) over k' in [2, k_max], near-ties to larger k.
  std::vector<double> ratios;
  std::vector<std::vector<int>> labelings;
  for (int k = 2; k <= k_max; ++k) {
    labelings.push_back(cluster_rows(k));
    ratios.push_back(BlockRatio(a, labelings.back(), k));
  }
  const double best = *std::min_element(ratios.begin(), ratios.end());
  if (!std::isfinite(best)) return single;
  for (int k = k_max; k >= 2; --k) {
    if (ratios[k - 2] <= best + o.ratio_tolerance) {
      return Split{std::move(labelings[k - 2]), confident(k)};
    }
  }
  return single;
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
      o.density_neighbors < 1 || o.min_cluster_size < 1 || o.dense_limit < 0 ||
      !(o.merge_valley > 0.0) || !(o.ratio_tolerance >= 0.0) ||
      !(o.valley_quantile > 0.0) || !(o.valley_quantile <= 1.0) ||
      !(o.confident_gap >= 1.0) || !(o.core_contrast >= 0.0) ||
      !(o.cluster_contrast >= 0.0) || !(o.attach_affinity >= 0.0)) {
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

// Step 1: k-NN lists (exact distances) and D_max; fills ctx.neighbors.
// Dense path: all pairwise distances, returned in *distances.
double NeighborsAndMaxDistance(const ClusterProblem& p, int knn, bool dense,
                               Context* ctx, Eigen::MatrixXd* distances) {
  const int n = p.size;
  if (!dense) {
    ctx->neighbors = FeatureNeighbors(p, knn);
    double d_max = EstimateMaxDistance(p);
    for (const auto& list : ctx->neighbors) {
      if (!list.empty()) d_max = std::max(d_max, list.back().second);
    }
    return d_max;
  }
  double d_max = 0.0;
  Eigen::MatrixXd& d = *distances;
  d.resize(n, n);
  for (int j = 0; j < n; ++j) {
    d(j, j) = 0.0;
    for (int i = j + 1; i < n; ++i) {
      d(i, j) = d(j, i) = p.distance(i, j);
      d_max = std::max(d_max, d(i, j));
    }
  }
  ctx->neighbors.assign(n, {});
  std::vector<std::pair<double, int>> row(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) row[j] = {j == i ? -1.0 : d(j, i), j};
    std::partial_sort(row.begin(), row.begin() + knn + 1, row.end());
    for (int r = 1; r <= knn; ++r) {
      ctx->neighbors[i].emplace_back(row[r].second, row[r].first);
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
    for (int j = 0; j < n; ++j) {
      affinity.startVec(j);
      for (int i = 0; i < n; ++i) {
        const double a = std::exp(-distances(i, j) * distances(i, j) * inv_s2);
        if (i != j && a >= kAffinityCutoff) affinity.insertBack(i, j) = a;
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

// Step 4: connected components of the core items, each sorted, in order of
// their smallest item.
std::vector<std::vector<int>> CoreComponents(const SparseMatrix& affinity,
                                             const std::vector<char>& core) {
  const int n = static_cast<int>(core.size());
  std::vector<char> seen(n, 0);
  std::vector<std::vector<int>> components;
  for (int start = 0; start < n; ++start) {
    if (!core[start] || seen[start]) continue;
    std::vector<int> items = {start};
    seen[start] = 1;
    for (size_t q = 0; q < items.size(); ++q) {
      for (SparseMatrix::InnerIterator it(affinity, items[q]); it; ++it) {
        const int j = static_cast<int>(it.row());
        if (core[j] && !seen[j]) seen[j] = 1, items.push_back(j);
      }
    }
    std::sort(items.begin(), items.end());
    components.push_back(std::move(items));
  }
  return components;
}

// Steps 4-5: parts of the core items, as item lists.
absl::StatusOr<std::vector<std::vector<int>>> CoreParts(
    const Context& ctx, const std::vector<char>& core) {
  const int n = static_cast<int>(core.size());
  const std::vector<std::vector<int>> components =
      CoreComponents(ctx.affinity, core);
  std::vector<int> local(n, -1);
  std::vector<int> part(n, -1);
  std::vector<Tags> tags;
  int n_parts = 0;
  for (size_t c = 0; c < components.size(); ++c) {
    absl::StatusOr<Split> split = SplitComponent(
        ctx, components[c], &local,
        ctx.options->seed ^ (0xD1B54A32D192ED03ULL * (components[c][0] + 1)));
    if (!split.ok()) return split.status();
    const int k =
        *std::max_element(split->labels.begin(), split->labels.end()) + 1;
    for (size_t i = 0; i < components[c].size(); ++i) {
      part[components[c][i]] = n_parts + split->labels[i];
    }
    for (int sibling = 0; sibling < k; ++sibling) {
      tags.push_back(split->confident ? Tags{{static_cast<int>(c), sibling}}
                                      : Tags{});
    }
    n_parts += k;
  }
  // Across components too: a fringe piece of a cluster may hang on by k-NN
  // links only.
  MergePartsWithoutValley(ctx, &part, &n_parts, &tags);
  std::vector<std::vector<int>> parts(n_parts);
  for (int i = 0; i < n; ++i) {
    if (part[i] >= 0) parts[part[i]].push_back(i);
  }
  return parts;
}

// Step 6: the parts with >= min_cluster_size items and a mean within-part
// degree >= cluster_contrast * g0 become clusters (members, density).
std::vector<Cluster> DenseParts(const Context& ctx,
                                std::vector<std::vector<int>> parts,
                                double g0) {
  const SpectralOptions& o = *ctx.options;
  std::vector<int> part_of(ctx.affinity.rows(), -1);
  std::vector<Cluster> clusters;
  for (size_t p = 0; p < parts.size(); ++p) {
    if (static_cast<int>(parts[p].size()) < o.min_cluster_size) continue;
    for (int i : parts[p]) part_of[i] = static_cast<int>(p);
    double internal = 0.0, mass = 0.0;
    for (int i : parts[p]) {
      for (SparseMatrix::InnerIterator it(ctx.affinity, i); it; ++it) {
        if (part_of[it.row()] == static_cast<int>(p)) {
          internal += ctx.weights[i] * ctx.weights[it.row()] * it.value();
        }
      }
      mass += ctx.weights[i];
    }
    const double density = internal / mass / g0;
    if (density >= o.cluster_contrast) {
      Cluster cluster;
      cluster.members = std::move(parts[p]);
      cluster.density = density;
      clusters.push_back(std::move(cluster));
    }
  }
  return clusters;
}

// Step 6: each non-core item joins the cluster it has the most affinity
// with (at least attach_affinity, in units of the mean weight).
void AttachFringe(const Context& ctx, const std::vector<char>& core,
                  double mean_weight, std::vector<Cluster>* clusters) {
  const int n = static_cast<int>(core.size());
  std::vector<int> cluster_of(n, -1);
  for (size_t c = 0; c < clusters->size(); ++c) {
    for (int i : (*clusters)[c].members) cluster_of[i] = static_cast<int>(c);
  }
  std::vector<double> pull(clusters->size(), 0.0);
  std::vector<int> touched;
  for (int i = 0; i < n; ++i) {
    if (core[i]) continue;
    touched.clear();
    for (SparseMatrix::InnerIterator it(ctx.affinity, i); it; ++it) {
      const int c = cluster_of[it.row()];
      if (c < 0) continue;
      if (pull[c] == 0.0) touched.push_back(c);
      pull[c] += ctx.weights[it.row()] * it.value();
    }
    int best = -1;
    for (int c : touched) {
      if (pull[c] >= ctx.options->attach_affinity * mean_weight &&
          (best < 0 || pull[c] > pull[best] ||
           (pull[c] == pull[best] && c < best))) {
        best = c;
      }
    }
    for (int c : touched) pull[c] = 0.0;
    if (best >= 0) (*clusters)[best].members.push_back(i);
  }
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
  ctx.options = &options;
  ctx.weights =
      problem.weights.empty() ? std::vector<double>(n, 1.0) : problem.weights;
  const int knn = std::min(options.knn, n - 1);
  const bool dense = n <= options.dense_limit;

  // Step 1: k-NN lists and D_max (at least the caller's extent).
  Eigen::MatrixXd distances;
  const double d_max =
      std::max(NeighborsAndMaxDistance(problem, knn, dense, &ctx, &distances),
               problem.extent);
  if (!(d_max > 0.0)) {
    // All items coincide: one cluster, nothing else to decide.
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

  // Step 2: sigma (paper eq. 12) and the affinity (eq. 11).
  const double d_unif = d_max / std::pow(static_cast<double>(n), 1.0 / m);
  const double sigma = d_unif / 2.0;
  result.scale = sigma;
  ctx.affinity = AffinityGraph(ctx.neighbors, distances, dense, sigma / 2.0);
  distances.resize(0, 0);

  // Step 3: degrees, the uniform-spread null g0, core items.
  const double mean_weight =
      std::accumulate(ctx.weights.begin(), ctx.weights.end(), 0.0) / n;
  const double g0 = std::pow(kPi * m / 16.0, m / 2.0) * mean_weight;
  std::vector<double> degree(n, 0.0);
  std::vector<char> core(n);
  for (int i = 0; i < n; ++i) {
    for (SparseMatrix::InnerIterator it(ctx.affinity, i); it; ++it) {
      degree[i] += ctx.weights[it.row()] * it.value();
    }
    core[i] = degree[i] >= options.core_contrast * g0;
  }

  // Valley-test densities r_kd^-m, in logs.
  const int kd = std::min(options.density_neighbors, knn);
  ctx.log_density.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    const auto& list = ctx.neighbors[i];
    if (list.empty()) continue;
    const double r = list[std::min<int>(kd, list.size()) - 1].second;
    ctx.log_density[i] = -m * std::log(std::max(r, 1e-12 * d_max));
  }

  // Steps 4-6.
  absl::StatusOr<std::vector<std::vector<int>>> parts = CoreParts(ctx, core);
  if (!parts.ok()) return parts.status();
  std::vector<Cluster> clusters = DenseParts(ctx, *std::move(parts), g0);
  AttachFringe(ctx, core, mean_weight, &clusters);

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
