#include "tests/util/planted_clusters.h"

#include <cmath>
#include <memory>
#include <random>

namespace isodex {

PlantedPoints PlantClusters(int m, const std::vector<Blob>& blobs, int noise,
                            uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  PlantedPoints out;
  for (size_t b = 0; b < blobs.size(); ++b) {
    for (int i = 0; i < blobs[b].count; ++i) {
      Eigen::VectorXd x(m);
      for (int d = 0; d < m; ++d)
        x[d] = blobs[b].centre[d] + blobs[b].sd * gauss(rng);
      out.points.push_back(x);
      out.truth.push_back(static_cast<int>(b));
    }
  }
  for (int i = 0; i < noise; ++i) {
    Eigen::VectorXd x(m);
    for (int d = 0; d < m; ++d) {
      x[d] = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    }
    out.points.push_back(x);
    out.truth.push_back(-1);
  }
  return out;
}

Eigen::VectorXd Point(int m, double base, int axis, double shift) {
  Eigen::VectorXd p = Eigen::VectorXd::Constant(m, base);
  if (axis >= 0) p[axis] += shift;
  return p;
}

double KernelScale(int m, int n) {
  return std::sqrt(static_cast<double>(m)) / std::pow(n, 1.0 / m) / 4.0;
}

ClusterProblem EuclideanProblem(const PlantedPoints& planted, int m) {
  auto points =
      std::make_shared<const std::vector<Eigen::VectorXd>>(planted.points);
  ClusterProblem p;
  p.size = static_cast<int>(planted.points.size());
  p.distance = [points](int i, int j) {
    return ((*points)[i] - (*points)[j]).norm();
  };
  p.features = planted.points;
  p.dimension = m;
  p.extent = std::sqrt(static_cast<double>(m));
  return p;
}

}  // namespace isodex
