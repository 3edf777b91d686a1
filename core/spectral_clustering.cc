#include "core/spectral_clustering.h"

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <utility>

#include "absl/status/status.h"
#include "core/spectral_graph.h"
#include "core/spectral_merge.h"
#include "core/spectral_split.h"

namespace isodex {
namespace {

using spectral::Context;
using spectral::SparseMatrix;
using spectral::Split;
using spectral::Tags;

constexpr double kPi = 3.14159265358979323846;
// Medoids are exact up to this many members.
constexpr int kExactMedoidLimit = 1000;
// Above it: this many densest members are candidates...
constexpr int kMedoidCandidates = 64;
// ...scored against this many evenly strided members.
constexpr int kMedoidReferences = 1000;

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
    absl::StatusOr<Split> split = spectral::SplitComponent(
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
  spectral::MergePartsWithoutValley(ctx, &part, &n_parts, &tags);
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

// All items coincide: one cluster, nothing else to decide.
Clustering OneCluster(int n, const std::vector<double>& weights,
                      Clustering result) {
  Cluster c;
  c.members.resize(n);
  std::iota(c.members.begin(), c.members.end(), 0);
  c.medoid = 0;
  c.weight = std::accumulate(weights.begin(), weights.end(), 0.0);
  c.density = std::numeric_limits<double>::infinity();
  result.clusters.push_back(std::move(c));
  result.labels.assign(n, 0);
  result.k = 1;
  return result;
}

// Step 3: the weighted degrees (into *degree) and which items are core.
std::vector<char> CoreItems(const Context& ctx, double g0,
                            std::vector<double>* degree) {
  const int n = static_cast<int>(ctx.weights.size());
  degree->assign(n, 0.0);
  std::vector<char> core(n);
  for (int i = 0; i < n; ++i) {
    for (SparseMatrix::InnerIterator it(ctx.affinity, i); it; ++it) {
      (*degree)[i] += ctx.weights[it.row()] * it.value();
    }
    core[i] = (*degree)[i] >= ctx.options->core_contrast * g0;
  }
  return core;
}

// Valley-test densities r_kd^-m, in logs.
std::vector<double> LogDensities(const spectral::NeighborLists& neighbors,
                                 int kd, int m, double d_max) {
  const int n = static_cast<int>(neighbors.size());
  std::vector<double> log_density(n, 0.0);
  for (int i = 0; i < n; ++i) {
    const auto& list = neighbors[i];
    if (list.empty()) continue;
    const double r = list[std::min<int>(kd, list.size()) - 1].second;
    log_density[i] = -m * std::log(std::max(r, 1e-12 * d_max));
  }
  return log_density;
}

// Representatives, order, labels, final block ratio.
void FinishClusters(const ClusterProblem& problem, const Context& ctx,
                    const std::vector<double>& degree,
                    std::vector<Cluster> clusters, Clustering* result) {
  for (Cluster& c : clusters) {
    std::sort(c.members.begin(), c.members.end());
    for (int i : c.members) c.weight += ctx.weights[i];
    MedoidAndSpread(problem, degree, &c);
  }
  SetOrderedClusters(std::move(clusters), result);
  result->block_ratio = spectral::BlockRatio(ctx.affinity, result->labels, result->k);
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
      std::max(spectral::NeighborsAndMaxDistance(problem, knn, dense,
                                                 &ctx.neighbors, &distances),
               problem.extent);
  if (!(d_max > 0.0)) return OneCluster(n, ctx.weights, std::move(result));

  // Step 2: sigma (paper eq. 12) and the affinity (eq. 11).
  const double d_unif = d_max / std::pow(static_cast<double>(n), 1.0 / m);
  const double sigma = d_unif / 2.0;
  result.scale = sigma;
  ctx.affinity =
      spectral::AffinityGraph(ctx.neighbors, distances, dense, sigma / 2.0);
  distances.resize(0, 0);

  // Step 3: degrees, the uniform-spread null g0, core items.
  const double mean_weight =
      std::accumulate(ctx.weights.begin(), ctx.weights.end(), 0.0) / n;
  const double g0 = std::pow(kPi * m / 16.0, m / 2.0) * mean_weight;
  std::vector<double> degree;
  const std::vector<char> core = CoreItems(ctx, g0, &degree);
  ctx.log_density = LogDensities(
      ctx.neighbors, std::min(options.density_neighbors, knn), m, d_max);

  // Steps 4-6.
  absl::StatusOr<std::vector<std::vector<int>>> parts = CoreParts(ctx, core);
  if (!parts.ok()) return parts.status();
  std::vector<Cluster> clusters = DenseParts(ctx, *std::move(parts), g0);
  AttachFringe(ctx, core, mean_weight, &clusters);
  FinishClusters(problem, ctx, degree, std::move(clusters), &result);
  return result;
}

}  // namespace isodex
