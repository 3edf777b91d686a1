#include "core/mean_shift.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <flann/flann.hpp>
#include <limits>
#include <map>
#include <numeric>
#include <utility>

#include "absl/status/status.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;
// The Gaussian kernel is truncated at this many bandwidths.
constexpr double kGaussianSupport = 3.0;

using Index = flann::Index<flann::L2<double>>;

// Integral of the (untruncated) kernel over R^m, for bandwidth h.
double KernelMass(MeanShiftKernel kernel, int m, double h) {
  if (kernel == MeanShiftKernel::kGaussian) {
    return std::pow(2.0 * kPi, m / 2.0) * std::pow(h, m);
  }
  return std::pow(kPi, m / 2.0) / std::tgamma(m / 2.0 + 1.0) * std::pow(h, m);
}

// Weighted kernel mean and kernel density around x.
struct KernelStep {
  Eigen::VectorXd mean;
  double density = 0.0;
};

// Reusable radius-query results.
struct Scratch {
  std::vector<std::vector<int>> indices;
  std::vector<std::vector<double>> dists;  // squared
};

KernelStep Step(const Index& index, const std::vector<Eigen::VectorXd>& points,
                const std::vector<double>& w, const MeanShiftOptions& o,
                const Eigen::VectorXd& x, Scratch* scratch) {
  const double h = o.bandwidth;
  const double support =
      o.kernel == MeanShiftKernel::kGaussian ? kGaussianSupport * h : h;
  Eigen::VectorXd query = x;
  flann::Matrix<double> q(query.data(), 1, query.size());
  std::vector<std::vector<int>>& indices = scratch->indices;
  std::vector<std::vector<double>>& dists = scratch->dists;
  index.radiusSearch(q, indices, dists, static_cast<float>(support * support),
                     flann::SearchParams(-1, 0.0f, false));
  KernelStep step;
  step.mean = Eigen::VectorXd::Zero(x.size());
  for (size_t r = 0; r < indices[0].size(); ++r) {
    const int j = indices[0][r];
    const double k = o.kernel == MeanShiftKernel::kGaussian
                         ? std::exp(-0.5 * dists[0][r] / (h * h))
                         : 1.0;
    step.mean += w[j] * k * points[j];
    step.density += w[j] * k;
  }
  if (step.density > 0.0) {
    step.mean /= step.density;
  } else {
    step.mean = x;  // nothing within reach: x is its own mode
  }
  return step;
}

absl::Status Validate(const std::vector<Eigen::VectorXd>& points,
                      const std::vector<double>& weights,
                      const MeanShiftOptions& o) {
  if (!(o.bandwidth > 0.0)) {
    return absl::InvalidArgumentError("bandwidth must be > 0");
  }
  if (o.max_iterations < 1 || !(o.tolerance > 0.0) ||
      !(o.seed_bin_size >= 0.0) || o.min_cluster_size < 1 ||
      !(o.min_contrast >= 0.0) || !(o.min_mode_mass >= 0.0) ||
      !(o.min_item_contrast >= 0.0)) {
    return absl::InvalidArgumentError("mean-shift options out of range");
  }
  if (o.domain_min.size() != o.domain_max.size() ||
      (o.domain_min.size() > 0 && !points.empty() &&
       o.domain_min.size() != points[0].size()) ||
      (o.domain_min.size() > 0 &&
       !(o.domain_min.array() <= o.domain_max.array()).all())) {
    return absl::InvalidArgumentError("bad domain");
  }
  for (const auto& p : points) {
    if (p.size() == 0 || p.size() != points[0].size()) {
      return absl::InvalidArgumentError("points of unequal or zero dimension");
    }
  }
  if (!weights.empty()) {
    if (weights.size() != points.size()) {
      return absl::InvalidArgumentError("weights.size() != points.size()");
    }
    for (double w : weights) {
      if (!(w > 0.0)) return absl::InvalidArgumentError("weight <= 0");
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Clustering> MeanShiftClusters(
    const std::vector<Eigen::VectorXd>& points,
    const std::vector<double>& weights, const MeanShiftOptions& options) {
  if (absl::Status s = Validate(points, weights, options); !s.ok()) return s;
  const int n = static_cast<int>(points.size());
  Clustering result;
  result.labels.assign(n, -1);
  result.scale = options.bandwidth;
  if (n < options.min_cluster_size || n == 0) return result;
  const int m = static_cast<int>(points[0].size());
  const double h = options.bandwidth;
  const std::vector<double> w =
      weights.empty() ? std::vector<double>(n, 1.0) : weights;

  std::vector<double> buffer(static_cast<size_t>(n) * m);
  Eigen::VectorXd lo = points[0], hi = points[0];
  for (int i = 0; i < n; ++i) {
    std::copy(points[i].data(), points[i].data() + m,
              buffer.begin() + static_cast<size_t>(i) * m);
    lo = lo.cwiseMin(points[i]);
    hi = hi.cwiseMax(points[i]);
  }
  Index index(flann::Matrix<double>(buffer.data(), n, m),
              flann::KDTreeSingleIndexParams(16));
  index.buildIndex();

  // Seeds: every item, or the weighted mean of each occupied grid cell.
  const double cell = options.seed_bin_size;
  auto cell_of = [&](const Eigen::VectorXd& x) {
    std::vector<int64_t> key(m);
    for (int d = 0; d < m; ++d) {
      key[d] = static_cast<int64_t>(std::floor((x[d] - lo[d]) / cell));
    }
    return key;
  };
  std::vector<Eigen::VectorXd> seeds;
  std::vector<int> seed_of(n);
  if (cell > 0.0) {
    std::map<std::vector<int64_t>, int> cells;  // ordered: deterministic
    std::vector<double> seed_mass;
    for (int i = 0; i < n; ++i) {
      auto [it, inserted] =
          cells.emplace(cell_of(points[i]), static_cast<int>(seeds.size()));
      if (inserted) {
        seeds.push_back(Eigen::VectorXd::Zero(m));
        seed_mass.push_back(0.0);
      }
      seeds[it->second] += w[i] * points[i];
      seed_mass[it->second] += w[i];
      seed_of[i] = it->second;
    }
    for (size_t s = 0; s < seeds.size(); ++s) seeds[s] /= seed_mass[s];
  } else {
    seeds = points;
    std::iota(seed_of.begin(), seed_of.end(), 0);
  }

  // Mode seeking. With cells, a trajectory that enters a cell an earlier
  // trajectory passed through stops and takes that trajectory's mode.
  const int n_seeds = static_cast<int>(seeds.size());
  std::vector<Eigen::VectorXd> modes(n_seeds);
  std::vector<double> mode_density(n_seeds);
  std::vector<double> seed_density(n_seeds);
  std::map<std::vector<int64_t>, int> visited;  // cell -> seed
  std::vector<std::vector<int64_t>> path;
  Scratch scratch;
  for (int s = 0; s < n_seeds; ++s) {
    Eigen::VectorXd x = seeds[s];
    path.clear();
    int adopted = -1;
    KernelStep step = Step(index, points, w, options, x, &scratch);
    seed_density[s] = step.density;
    for (int iter = 0; iter < options.max_iterations; ++iter) {
      const double moved = (step.mean - x).norm();
      x = step.mean;
      if (cell > 0.0) {
        std::vector<int64_t> key = cell_of(x);
        const auto it = visited.find(key);
        if (it != visited.end()) {
          adopted = it->second;
          break;
        }
        path.push_back(std::move(key));
      }
      step = Step(index, points, w, options, x, &scratch);
      if (moved < options.tolerance * h) break;
    }
    if (adopted >= 0) {
      modes[s] = modes[adopted];
      mode_density[s] = mode_density[adopted];
    } else {
      modes[s] = x;
      mode_density[s] = step.density;
    }
    for (auto& key : path) {
      visited.emplace(std::move(key), adopted >= 0 ? adopted : s);
    }
  }

  // Merge modes, densest first: a mode joins the earliest kept mode within
  // the merge radius (a k-d tree over all modes finds the candidates).
  const double merge =
      options.merge_radius > 0.0 ? options.merge_radius : 0.5 * h;
  std::vector<int> order(n_seeds);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return mode_density[a] > mode_density[b];
  });
  std::vector<double> mode_buffer(static_cast<size_t>(n_seeds) * m);
  for (int s = 0; s < n_seeds; ++s) {
    std::copy(modes[s].data(), modes[s].data() + m,
              mode_buffer.begin() + static_cast<size_t>(s) * m);
  }
  Index mode_index(flann::Matrix<double>(mode_buffer.data(), n_seeds, m),
                   flann::KDTreeSingleIndexParams(16));
  mode_index.buildIndex();
  std::vector<int> kept;                  // seed index of each kept mode
  std::vector<int> kept_id(n_seeds, -1);  // seed -> its index in kept
  std::vector<int> mode_of(n_seeds, -1);  // seed -> kept mode
  for (int s : order) {
    flann::Matrix<double> q(mode_buffer.data() + static_cast<size_t>(s) * m, 1,
                            m);
    mode_index.radiusSearch(q, scratch.indices, scratch.dists,
                            static_cast<float>(merge * merge),
                            flann::SearchParams(-1, 0.0f, false));
    for (size_t r = 0; r < scratch.indices[0].size(); ++r) {
      const int id = kept_id[scratch.indices[0][r]];
      if (id >= 0 && scratch.dists[0][r] < merge * merge &&
          (mode_of[s] < 0 || id < mode_of[s])) {
        mode_of[s] = id;
      }
    }
    if (mode_of[s] < 0) {
      mode_of[s] = kept_id[s] = static_cast<int>(kept.size());
      kept.push_back(s);
    }
  }

  // Significance against the uniform density over the padded bounding box.
  if (options.domain_min.size() == m) {
    lo = lo.cwiseMin(options.domain_min);
    hi = hi.cwiseMax(options.domain_max);
  }
  double volume = 1.0;
  for (int d = 0; d < m; ++d) volume *= (hi[d] - lo[d]) + 2.0 * h;
  const double total_weight = std::accumulate(w.begin(), w.end(), 0.0);
  const double null_density =
      total_weight / volume * KernelMass(options.kernel, m, h);
  std::vector<std::vector<int>> members(kept.size());
  for (int i = 0; i < n; ++i) {
    if (options.min_item_contrast > 0.0) {
      // Exact seeds are the items; with cells, the cell's mean stands in.
      const double own = seed_density[seed_of[i]] - w[i];
      if (own < options.min_item_contrast * null_density) continue;
    }
    members[mode_of[seed_of[i]]].push_back(i);
  }
  std::vector<Cluster> clusters;
  for (size_t k = 0; k < kept.size(); ++k) {
    const double contrast = mode_density[kept[k]] / null_density;
    if (static_cast<int>(members[k].size()) < options.min_cluster_size ||
        contrast < options.min_contrast ||
        mode_density[kept[k]] < options.min_mode_mass) {
      continue;
    }
    Cluster c;
    c.members = std::move(members[k]);
    c.density = contrast;
    double best = std::numeric_limits<double>::infinity();
    for (int i : c.members) {
      c.weight += w[i];
      const double d = (points[i] - modes[kept[k]]).squaredNorm();
      if (d < best) best = d, c.medoid = i;
    }
    double sum = 0.0;
    for (int i : c.members) sum += (points[i] - points[c.medoid]).norm();
    c.spread = sum / c.members.size();
    clusters.push_back(std::move(c));
  }
  SetOrderedClusters(std::move(clusters), &result);
  return result;
}

absl::StatusOr<Clustering> MeanShiftClusters(
    const std::vector<Eigen::VectorXd>& points,
    const MeanShiftOptions& options) {
  return MeanShiftClusters(points, {}, options);
}

}  // namespace isodex
