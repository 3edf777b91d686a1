// The neighbour lists and the affinity graph of spectral clustering (steps
// 1-2 of core/spectral_clustering.h), and what the later steps read of
// them. Internal to core/.
#ifndef ISODEX_CORE_SPECTRAL_GRAPH_H_
#define ISODEX_CORE_SPECTRAL_GRAPH_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <utility>
#include <vector>

#include "core/spectral_clustering.h"

namespace isodex {
namespace spectral {

// Affinities below this are no edge: d > sqrt(ln 1e4) (sigma/2) ~ 3.03 sigma/2.
constexpr double kAffinityCutoff = 1e-4;

// Per item: (neighbour, exact distance), ascending distance, self excluded.
using NeighborLists = std::vector<std::vector<std::pair<int, double>>>;
using SparseMatrix = Eigen::SparseMatrix<double>;  // column-major

// Everything the per-component steps read.
struct Context {
  const SpectralOptions* options;
  std::vector<double> weights;
  SparseMatrix affinity;    // symmetric, zero diagonal, entries >= cutoff
  NeighborLists neighbors;  // k-NN lists (exact distances)
  std::vector<double> log_density;  // -m log r_kd, the valley-test density
};

// Step 1: k-NN lists (exact distances) into *neighbors, and D_max. Sparse
// path: FLANN k-d tree candidates from the features, D_max a lower bound
// (four farthest-point sweeps, raised to the longest k-NN distance). Dense
// path: all pairwise distances, returned in *distances, D_max exact.
double NeighborsAndMaxDistance(const ClusterProblem& p, int knn, bool dense,
                               NeighborLists* neighbors,
                               Eigen::MatrixXd* distances);

// Step 2: the affinity graph, exp(-d^2 / s^2) >= kAffinityCutoff, over all
// pairs (dense) or the symmetrised k-NN graph.
SparseMatrix AffinityGraph(const NeighborLists& neighbors,
                           const Eigen::MatrixXd& distances, bool dense,
                           double s);

}  // namespace spectral
}  // namespace isodex

#endif  // ISODEX_CORE_SPECTRAL_GRAPH_H_
