// The spectral split of one connected component and the choice of its
// number of clusters (step 4 of core/spectral_clustering.h). Internal to
// core/.
#ifndef ISODEX_CORE_SPECTRAL_SPLIT_H_
#define ISODEX_CORE_SPECTRAL_SPLIT_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/spectral_graph.h"

namespace isodex {
namespace spectral {

// Mean over ordered pairs a != b of ||A_ab||_F / ||A_aa||_F (paper eq. 13)
// for labels in [0, k) (-1: left out). 0 for k < 2; +inf when a cluster has
// no internal affinity (e.g. a singleton).
double BlockRatio(const SparseMatrix& a, const std::vector<int>& labels,
                  int k);

// Parts of one component: labels[i] in 0..k-1 for items[i].
struct Split {
  std::vector<int> labels;
  // The spectral gap after the k-th eigenvalue is large (confident_gap).
  bool confident = false;
};

// Splits one connected component of core items (step 4 of the header):
// L = D^-1/2 A D^-1/2 of the component's affinity, its top eigenvectors,
// k by options.count_rule, k-means of the normalised rows. `local` is
// scratch of size N filled with -1, and left so. Internal when the
// eigensolver fails.
absl::StatusOr<Split> SplitComponent(const Context& ctx,
                                     const std::vector<int>& items,
                                     std::vector<int>* local, uint64_t seed);

}  // namespace spectral
}  // namespace isodex

#endif  // ISODEX_CORE_SPECTRAL_SPLIT_H_
