// Wall time and peak memory of vote clustering on one class: the spectral
// method's sparse path on 50,000 items (target < 10 s, < 2 GB on the 2-core
// machine), its dense path on 2,000, and the mean-shift baseline on the same
// data. Items: 5 Gaussian blobs + 20% uniform noise in [0, 1]^4, Euclidean
// distance, the coordinates as features.
// Counters: k (clusters found), ari (against the planted labels),
// noise_rejected (fraction of noise items labelled -1), peak_rss_mb (VmHWM
// of the process, reset before each benchmark through /proc/self/clear_refs).
#include <benchmark/benchmark.h>

#include <fstream>
#include <string>
#include <vector>

#include "core/clustering.h"
#include "core/mean_shift.h"
#include "core/spectral_clustering.h"
#include "tests/util/planted_clusters.h"

namespace isodex {
namespace {

constexpr int kDim = 4;
constexpr double kBlobSd = 0.03;

PlantedPoints Votes(int n) {
  std::vector<Blob> blobs;
  const int per_blob = n * 8 / 10 / 5;
  for (int b = 0; b < 5; ++b) {
    Eigen::VectorXd centre(kDim);
    for (int d = 0; d < kDim; ++d) {
      centre[d] = 0.15 + 0.7 * ((b * 37 + d * 11) % 7) / 6.0;
    }
    blobs.push_back({centre, kBlobSd, per_blob});
  }
  return PlantClusters(kDim, blobs, n - 5 * per_blob, 42);
}

// Resets the peak RSS to the current RSS (Linux >= 4.0).
void ResetPeakRss() { std::ofstream("/proc/self/clear_refs") << "5"; }

double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024;
  }
  return -1.0;
}

void Report(benchmark::State& state, const PlantedPoints& planted,
            const Clustering& c) {
  int noise = 0, rejected = 0;
  for (size_t i = 0; i < planted.truth.size(); ++i) {
    if (planted.truth[i] < 0) {
      ++noise;
      if (c.labels[i] < 0) ++rejected;
    }
  }
  state.counters["k"] = c.k;
  state.counters["ari"] = AdjustedRandIndex(planted.truth, c.labels);
  state.counters["noise_rejected"] = static_cast<double>(rejected) / noise;
  state.counters["peak_rss_mb"] = PeakRssMb();
  state.SetItemsProcessed(state.iterations() * planted.points.size());
}

// range(0): items; range(1): dense_limit.
void BM_SpectralClusters(benchmark::State& state) {
  const PlantedPoints planted = Votes(static_cast<int>(state.range(0)));
  const ClusterProblem problem = EuclideanProblem(planted, kDim);
  SpectralOptions options;
  options.dense_limit = static_cast<int>(state.range(1));
  ResetPeakRss();
  Clustering result;
  for (auto _ : state) {
    absl::StatusOr<Clustering> c = SpectralClusters(problem, options);
    if (!c.ok()) {
      state.SkipWithError(std::string(c.status().message()).c_str());
      return;
    }
    result = *std::move(c);
  }
  Report(state, planted, result);
  state.SetLabel(problem.size > options.dense_limit ? "sparse" : "dense");
}
BENCHMARK(BM_SpectralClusters)
    ->Args({50000, 2500})
    ->Args({10000, 2500})
    ->Args({2000, 2500})
    ->Args({2000, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// range(0): items; range(1): 1 for bin seeding (cells of bandwidth / 2).
void BM_MeanShiftClusters(benchmark::State& state) {
  const PlantedPoints planted = Votes(static_cast<int>(state.range(0)));
  MeanShiftOptions options;
  options.bandwidth = kBlobSd;
  options.seed_bin_size = state.range(1) ? kBlobSd / 2 : 0.0;
  options.domain_min = Eigen::VectorXd::Zero(kDim);
  options.domain_max = Eigen::VectorXd::Ones(kDim);
  ResetPeakRss();
  Clustering result;
  for (auto _ : state) {
    absl::StatusOr<Clustering> c = MeanShiftClusters(planted.points, options);
    if (!c.ok()) {
      state.SkipWithError(std::string(c.status().message()).c_str());
      return;
    }
    result = *std::move(c);
  }
  Report(state, planted, result);
  state.SetLabel(state.range(1) ? "binned" : "exact");
}
BENCHMARK(BM_MeanShiftClusters)
    ->Args({2000, 0})
    ->Args({50000, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
