// Planted clusters for the clustering tests and benchmarks: Gaussian blobs
// and uniform noise in the unit cube [0, 1]^m, with ground-truth labels.
#ifndef ISODEX_TESTS_UTIL_PLANTED_CLUSTERS_H_
#define ISODEX_TESTS_UTIL_PLANTED_CLUSTERS_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/spectral_clustering.h"

namespace isodex {

struct Blob {
  Eigen::VectorXd centre;
  double sd = 0.0;  // per coordinate
  int count = 0;
};

struct PlantedPoints {
  std::vector<Eigen::VectorXd> points;
  std::vector<int> truth;  // blob index, or -1 for a noise point
};

// The blobs' points (in order), then `noise` points uniform in [0, 1]^m.
// Deterministic in `seed`.
PlantedPoints PlantClusters(int m, const std::vector<Blob>& blobs, int noise,
                            uint64_t seed);

// The point (base, ..., base) plus `shift` along axis `axis` (if >= 0).
Eigen::VectorXd Point(int m, double base, int axis = -1, double shift = 0.0);

// sigma / 2, the kernel scale of SpectralClusters for n items of dimension m
// when D_max = sqrt(m) (the diagonal of the unit cube, passed as extent).
double KernelScale(int m, int n);

// Euclidean distances, the points as features, dimension m, extent sqrt(m).
ClusterProblem EuclideanProblem(const PlantedPoints& planted, int m);

}  // namespace isodex

#endif  // ISODEX_TESTS_UTIL_PLANTED_CLUSTERS_H_
