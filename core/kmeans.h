// Seeded weighted k-means for spectral clustering (step 4 of
// core/spectral_clustering.h). Internal to core/.
#ifndef ISODEX_CORE_KMEANS_H_
#define ISODEX_CORE_KMEANS_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/spectral_clustering.h"

namespace isodex {
namespace spectral {

// Labels in [0, k) of the columns of `points` (d x n) with weights w: the
// best (least weighted inertia) of options.kmeans_restarts runs of
// k-means++ seeding and Lloyd iterations (at most
// options.kmeans_max_iterations). Above options.kmeans_sample columns the
// runs fit a seeded subsample and every column is then assigned to its
// nearest centre. Deterministic for a given seed.
std::vector<int> KMeans(const Eigen::MatrixXd& points,
                        const std::vector<double>& w, int k,
                        const SpectralOptions& options, uint64_t seed);

}  // namespace spectral
}  // namespace isodex

#endif  // ISODEX_CORE_KMEANS_H_
