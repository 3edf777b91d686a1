// Result types shared by the vote-clustering methods (spectral clustering,
// core/spectral_clustering.h; the mean-shift baseline, core/mean_shift.h),
// and the adjusted Rand index that compares two labelings.
// Pure computation over std types.
#ifndef ISODEX_CORE_CLUSTERING_H_
#define ISODEX_CORE_CLUSTERING_H_

#include <vector>

namespace isodex {

// One reported cluster of items (votes).
struct Cluster {
  // Item indices, ascending.
  std::vector<int> members;
  // The representative member: the one with the least summed distance to the
  // members (exact up to 1000 members; above that the best of the densest
  // members against a fixed subsample). Mean shift: the member nearest the
  // mode.
  int medoid = -1;
  // Mean distance from the medoid to the members.
  double spread = 0.0;
  // How many times denser the cluster is than a uniform spread of all items
  // (each method documents its null model); always >= its reporting
  // threshold.
  double density = 0.0;
  // Sum of the members' weights (their number when unweighted).
  double weight = 0.0;
};

// A labeling of items 0..n-1 into clusters and noise.
struct Clustering {
  // Reported clusters, largest weight first (ties: denser first, then
  // smallest member index).
  std::vector<Cluster> clusters;
  // Per item: index into `clusters`, or -1 for noise.
  std::vector<int> labels;
  // clusters.size().
  int k = 0;
  // Mean over ordered pairs of distinct clusters (a, b) of
  // ||A_ab||_F / ||A_aa||_F on the method's affinity A (Mouysset et al.,
  // paper eq. 13); 0 when k < 2. Low means well separated.
  double block_ratio = 0.0;
  // The kernel scale used: spectral sigma (paper eq. 12), mean-shift
  // bandwidth.
  double scale = 0.0;
};

// Adjusted Rand index (Hubert & Arabie 1985) of two labelings of the same
// items: 1 for identical partitions (up to renaming), about 0 for independent
// ones, can be negative. Labels are arbitrary ints compared for equality
// (-1 is an ordinary label, so "all noise" is one group). When the index is
// undefined (both labelings put everything in one group, or everything in
// singletons) it is 1 if the partitions are equal and 0 otherwise.
// Sizes must match (asserted); empty inputs give 1.
double AdjustedRandIndex(const std::vector<int>& a, const std::vector<int>& b);

// Puts `clusters` into `result` in the reported order (largest weight
// first; ties: denser first, then smallest member index) and sets k and
// the labels of their members (result->labels must already be sized to
// the item count, -1 for noise).
void SetOrderedClusters(std::vector<Cluster> clusters, Clustering* result);

}  // namespace isodex

#endif  // ISODEX_CORE_CLUSTERING_H_
