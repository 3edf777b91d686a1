#include "core/kmeans.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <utility>

namespace isodex {
namespace spectral {
namespace {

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

// k-means++: first centre by weight, the next ones by weight * D^2.
void SeedCenters(const Eigen::MatrixXd& points, const std::vector<double>& w,
                 int k, std::mt19937_64& rng, Eigen::MatrixXd* centers) {
  const int n = static_cast<int>(points.cols());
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
}

// Lloyd iterations from *centers until no label changes. Returns labels;
// *dist2 gets each column's squared distance to its centre.
std::vector<int> LloydLabels(const Eigen::MatrixXd& points,
                             const std::vector<double>& w, int k,
                             int max_iterations, Eigen::MatrixXd* centers,
                             std::vector<double>* dist2) {
  const int n = static_cast<int>(points.cols());
  const int d = static_cast<int>(points.rows());
  std::vector<int> labels(n, -1);
  dist2->assign(n, 0.0);
  for (int iter = 0; iter < max_iterations; ++iter) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (int c = 0; c < k; ++c) {
        const double dd = (points.col(i) - centers->col(c)).squaredNorm();
        if (dd < best_d) best_d = dd, best = c;
      }
      (*dist2)[i] = best_d;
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
            std::max_element(dist2->begin(), dist2->end()) - dist2->begin());
        centers->col(c) = points.col(far);
        (*dist2)[far] = 0.0;
      }
    }
  }
  return labels;
}

// One seeded weighted k-means run (k-means++ seeding, Lloyd iterations) on
// the columns of `points` (d x n). Returns labels; *inertia gets the
// weighted sum of squared distances.
std::vector<int> KMeansRun(const Eigen::MatrixXd& points,
                           const std::vector<double>& w, int k,
                           int max_iterations, std::mt19937_64& rng,
                           Eigen::MatrixXd* centers, double* inertia) {
  const int n = static_cast<int>(points.cols());
  centers->resize(points.rows(), k);
  SeedCenters(points, w, k, rng, centers);
  std::vector<double> dist2;
  std::vector<int> labels =
      LloydLabels(points, w, k, max_iterations, centers, &dist2);
  *inertia = 0.0;
  for (int i = 0; i < n; ++i) *inertia += w[i] * dist2[i];
  return labels;
}

// A seeded subsample of `sample` columns (in column order) and their weights.
void Subsample(const Eigen::MatrixXd& points, const std::vector<double>& w,
               int sample, std::mt19937_64& rng, Eigen::MatrixXd* fit_points,
               std::vector<double>* fit_w) {
  const int n = static_cast<int>(points.cols());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  for (int i = 0; i < sample; ++i) {  // partial shuffle
    const int j = i + static_cast<int>(rng() % (n - i));
    std::swap(order[i], order[j]);
  }
  order.resize(sample);
  std::sort(order.begin(), order.end());
  fit_points->resize(points.rows(), sample);
  fit_w->resize(sample);
  for (int i = 0; i < sample; ++i) {
    fit_points->col(i) = points.col(order[i]);
    (*fit_w)[i] = w[order[i]];
  }
}

}  // namespace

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
    Subsample(points, w, options.kmeans_sample, rng, &fit_points, &fit_w);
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

}  // namespace spectral
}  // namespace isodex
