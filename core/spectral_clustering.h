// Spectral clustering of the votes of one isometry class (method.md section
// 6; Dang, Mouysset, Morin 2013, section 6 and Algorithm 1; the number of
// clusters by the Frobenius block ratio of Mouysset et al.).
//
// Generic: the caller supplies the items through an exact distance and a
// Euclidean embedding used only to find candidate neighbours. Pure
// computation over Eigen and std types.
//
// The method, per call (one class, N items, space of dimension m):
//  1. D_max = max_ij d_ij (exact on the dense path; on the sparse path a
//     lower bound from four farthest-point sweeps, exact for the usual
//     "two far ends" shapes and never below D_max / 2), raised to the
//     caller's `extent` if given; D_unif = D_max / N^(1/m),
//     sigma = D_unif / 2 (paper eq. 12).
//  2. Affinity A_ij = exp(-d_ij^2 / (sigma/2)^2), A_ii = 0 (paper eq. 11);
//     affinities below 1e-4 (d > ~1.5 sigma) are dropped. Dense path
//     (N <= dense_limit): all pairs. Sparse path: the symmetrised k-nearest-
//     neighbour graph of the features, with exact distances on its edges.
//  3. Noise (beyond the paper). The degree deg_i = sum_j w_j A_ij is a kernel
//     density. A uniform random spread of the N items over a cube whose
//     diagonal is D_max gives E[deg] = g0 = (pi m / 16)^(m/2) (0.39 for m = 2,
//     0.95 for m = 5). Items with deg_i >= core_contrast * g0 are "core".
//  4. Core items are split into connected components of the affinity graph
//     (groups farther apart than ~1.5 sigma share no edge). Each component
//     is clustered on its own as in the paper's Algorithm 1:
//     L = D^-1/2 A D^-1/2, its top max_clusters eigenvectors (computed once;
//     dense solver up to 400 items, Spectra Lanczos above), k-means
//     (k-means++ seeding, seeded, restarts) on the normalised rows of the
//     first k. The number k (1 = the component is one cluster) comes from
//     the eigengap (default) or the paper's block ratio (eq. 13), see
//     ClusterCountRule.
//  5. Over-split guard (beyond the paper): with a kernel much narrower than
//     a cluster (low m, many items) the spectrum is flat and k-means cuts
//     one cluster into pieces. Adjacent parts (linked by k-NN lists, within
//     or across components) merge unless a density valley separates them:
//     the high quantile of the k-NN densities on their boundary must be
//     below merge_valley times the smaller of the two parts' (with a
//     significance margin). Parts of a confident split (a large relative
//     eigengap) never merge.
//  6. A part is reported only with >= min_cluster_size items whose mean
//     within-part degree is >= cluster_contrast * g0; the rest is noise.
//     Non-core items then join the cluster they have the most affinity with
//     when it is >= attach_affinity; otherwise they are noise (-1).
// So a class of uniformly scattered votes yields no cluster, and votes of a
// real symmetry (a dense clump among scattered votes) yield one cluster with
// the scattered votes labelled -1. Nothing needs tuning per model: every
// scale derives from D_unif; the thresholds are dimensionless contrasts.
// The kernel follows the paper, so clusters are resolved at its scale:
// two clusters closer than ~sigma merge, and clusters far wider than sigma
// (m = 2 with many items) may come out split.
//
// Cost: dense path N^2 / 2 distance evaluations and up to ~90 N^2 bytes
// (when all pairs are within the kernel's reach; fine up to a few thousand
// items); sparse path N (knn + 4) distance evaluations, O(N knn) memory and
// Lanczos over sparse matrices; both add up to ~10^6 evaluations per
// cluster for its medoid. 50,000 items (4-D, five clusters and noise):
// ~2 s and ~110 MB on one core (tests/clustering_benchmark.cc); one cluster
// far wider than sigma (a flat spectrum) is the slow case, ~5-10 s.
// Deterministic: equal inputs and seed give identical output.
#ifndef ISODEX_CORE_SPECTRAL_CLUSTERING_H_
#define ISODEX_CORE_SPECTRAL_CLUSTERING_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/clustering.h"

namespace isodex {

// The items of one clustering problem.
struct ClusterProblem {
  // Number of items N (>= 0).
  int size = 0;
  // Exact distance between items i and j: symmetric, >= 0, zero for i == j.
  // Called from one thread only.
  std::function<double(int, int)> distance;
  // Euclidean embedding of the items (all of one dimension), used only to
  // find candidate nearest neighbours on the sparse path (the exact
  // `distance` is then evaluated on the candidates). It should roughly
  // preserve neighbourhoods of `distance`. Required when size > dense_limit;
  // may be empty otherwise.
  std::vector<Eigen::VectorXd> features;
  // m, the number of free parameters of the space (>= 1): it sets the
  // paper's D_unif = D_max / N^(1/m) and the density exponent.
  int dimension = 0;
  // Optional diameter of the space the items live in (>= 0), e.g. the
  // largest value `distance` can take. D_max is replaced by
  // max(D_max, extent). Without it (0, the paper's rule) a class holding
  // nothing but one clump has D_max = the clump's own diameter, so the clump
  // looks like a uniform spread and is reported as noise.
  double extent = 0.0;
  // Optional per-item weights (> 0); empty means all 1. They scale each
  // item's contribution to densities and to k-means centroids.
  std::vector<double> weights;
};

// How the number of clusters of a connected component is chosen.
enum class ClusterCountRule {
  // k = argmax over k in [1, k_max] of lambda_k - lambda_{k+1}, with
  // k_max = min(max_clusters - 1, component size / min_cluster_size);
  // the eigengap of L (von Luxburg 2007, the paper's [Von07a]); k = 1 means
  // a single cluster.
  kEigengap,
  // The paper's rule (eq. 13): k = 1 when the eigengap says so; otherwise
  // the largest k' in [2, k_max] whose block ratio r_k' is
  // <= min r + ratio_tolerance (a plain argmin prefers lumping nearly
  // disconnected groups, which also scores ~0). Costs one k-means per k'.
  kBlockRatio,
};

// Every field is dimensionless or a count; none depends on the model.
struct SpectralOptions {
  // How k is chosen per component. The eigengap measures better on planted
  // clusters (touching ones especially); the block ratio is the paper's.
  ClusterCountRule count_rule = ClusterCountRule::kEigengap;
  // alpha_k: the largest number of clusters tried per connected component
  // (>= 2). More costs eigenvectors and k-means runs, linearly.
  int max_clusters = 12;
  // k-means restarts per k' (>= 1); the lowest-inertia run is kept. More is
  // more robust and proportionally slower.
  int kmeans_restarts = 6;
  // Lloyd iterations per k-means run.
  int kmeans_max_iterations = 100;
  // Components larger than this run k-means on a seeded subsample of this
  // size and then assign every item to the nearest centroid.
  int kmeans_sample = 4000;
  // Seed of every random choice (k-means++ seeding, subsamples).
  uint64_t seed = 1;
  // Up to this many items: dense affinity over all pairs. Above: sparse k-NN
  // graph (needs features). Dense costs ~20 N^2 bytes and N^2 / 2 distance
  // calls.
  int dense_limit = 2500;
  // Neighbours per item in the sparse graph and in the k-NN lists used for
  // densities and boundaries (>= 2). More: closer to the dense affinity,
  // slower. Should be well above cluster_contrast * g0 (the sparse degree is
  // capped near knn).
  int knn = 30;
  // Neighbour rank whose distance r gives the density ~ r^-m of the valley
  // test, and that defines boundary items (capped at knn).
  int density_neighbors = 10;
  // Smallest reported cluster, counted in core items (>= 1). Smaller groups
  // are noise.
  int min_cluster_size = 5;
  // Core items have a degree >= core_contrast * g0 (see step 3). Higher:
  // fewer, denser clusters; lower: noise starts to form clusters.
  double core_contrast = 4.0;
  // Reported clusters have a mean within-cluster degree >= cluster_contrast *
  // g0.
  double cluster_contrast = 8.0;
  // A non-core item joins a cluster when its summed affinity to the
  // cluster's members, weighted and divided by the mean weight, is at least
  // this (0.02 ~ one member within sigma). Higher leaves more of a cluster's
  // fringe as noise.
  double attach_affinity = 0.02;
  // A split into k parts is confident when 1 - lambda_{k+1} >=
  // confident_gap * (1 - lambda_k) (>= 1): the parts are much easier to cut
  // apart than any of them internally. The valley test never merges the
  // parts of a confident split.
  double confident_gap = 4.0;
  // kBlockRatio only: tolerance of the argmin (>= 0; 0 = plain argmin).
  double ratio_tolerance = 0.05;
  // Valley test of step 5, in (0, 1]: adjacent parts merge when the
  // valley_quantile of their boundary items' densities is >= merge_valley
  // times the smaller of the parts' valley_quantile densities. Higher keeps
  // more splits (a blob cut through its middle scores ~1, two Gaussian blobs
  // 4 sd apart ~0.3-0.6 depending on how well the densities are resolved).
  double merge_valley = 0.7;
  // Quantile in (0, 1] standing for "the highest densities" of a part and of
  // a boundary; 1 is the maximum, noisier.
  double valley_quantile = 0.9;
  // A split is kept only when its valley is below merge_valley by this many
  // standard errors (>= 0) of the compared medians; guards small parts and
  // short boundaries against density noise.
  double valley_significance = 3.0;
};

// Clusters the items of `problem`. Clustering::scale is sigma, and
// block_ratio is that of the reported clusters.
// InvalidArgument when: size < 0, dimension < 1, distance is empty while
// size > 1, features or weights have the wrong count, features of unequal
// dimension, a weight <= 0, size > dense_limit without features, or options
// out of range. Internal when the eigensolver does not converge.
// Fewer than min_cluster_size items give no cluster (all noise).
absl::StatusOr<Clustering> SpectralClusters(
    const ClusterProblem& problem, const SpectralOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_SPECTRAL_CLUSTERING_H_
