// Pairing, frame orientation and vote classification: speed, peak memory
// and the orientation rate of both methods on ground truth.
//
//   bench_pairing --benchmark_filter=PairOrientClassify
//   bench_pairing --benchmark_filter=OrientationRate
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "core/orientation.h"
#include "core/pairing.h"
#include "core/votes.h"
#include "tests/synthetic_net.h"

namespace isodex {
namespace {

using synthetic::Scene;

// Peak resident set size of the process (kB), -1 when unavailable.
double PeakResidentKb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return -1;
  char line[256];
  double kb = -1;
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, "VmHWM:", 6) == 0) {
      kb = std::atof(line + 6);
      break;
    }
  }
  std::fclose(f);
  return kb;
}

synthetic::Patch PatchByIndex(int index) {
  switch (index) {
    case 0:
      return synthetic::FreeFormBump();
    case 1:
      return synthetic::Saddle();
    default:
      return synthetic::WavyPatch();
  }
}

// Scenes are built once per (patch, shift, pairing count).
const Scene& CachedScene(int patch, double shift, int32_t pairing_count) {
  static std::map<std::tuple<int, double, int32_t>, std::unique_ptr<Scene>>
      cache;
  auto& slot = cache[{patch, shift, pairing_count}];
  if (!slot) {
    slot = std::make_unique<Scene>(synthetic::MixedCopiesScene(
        PatchByIndex(patch), 0.05, shift, pairing_count, 7));
  }
  return *slot;
}

// 5,000 pairing points (of 11,767 net points), up to 20 partners each:
// pairing + orientation + classification.
void BM_PairOrientClassify(benchmark::State& state) {
  const OrientationMethod method = static_cast<OrientationMethod>(state.range(0));
  const Scene& scene = CachedScene(0, 0.0, 5000);
  VoteOptions options;
  options.pairing.max_partners_per_point = 20;
  options.orientation.method = method;
  const Vec3 reference = scene.box.Center();
  const double diagonal = scene.box.Diagonal();
  size_t votes = 0, pairs = 0;
  for (auto _ : state) {
    const std::vector<PointPair> p =
        PairPointsWithin(scene.net, scene.net.pairing, options.pairing);
    const std::vector<Vote> v =
        VotesFromPairs(scene.net, scene.net, p, reference, diagonal, options);
    pairs = p.size();
    votes = v.size();
    benchmark::DoNotOptimize(v.data());
  }
  state.counters["pairing_points"] = scene.net.pairing.size();
  state.counters["pairs"] = pairs;
  state.counters["votes"] = votes;
  state.counters["VmHWM_kB"] = PeakResidentKb();
}
BENCHMARK(BM_PairOrientClassify)
    ->Arg(static_cast<int>(OrientationMethod::kGeometric))
    ->Arg(static_cast<int>(OrientationMethod::kCurvatureRing))
    ->Unit(benchmark::kMillisecond);

void BM_Pairing(benchmark::State& state) {
  const Scene& scene = CachedScene(0, 0.0, 5000);
  PairingOptions options;
  size_t pairs = 0;
  for (auto _ : state) {
    const std::vector<PointPair> p =
        PairPointsWithin(scene.net, scene.net.pairing, options);
    pairs = p.size();
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["pairs"] = pairs;
}
BENCHMARK(BM_Pairing)->Unit(benchmark::kMillisecond);

// Orientation rate against ground truth: every net point paired with its
// true images in the other copies. Args: method, hops, patch (0 bump,
// 1 saddle, 2 wavy), grid shift of the copies in percent of a step (0:
// exact images; otherwise the nearest copy point within 0.75 steps).
void BM_OrientationRate(benchmark::State& state) {
  OrientationOptions options;
  options.method = static_cast<OrientationMethod>(state.range(0));
  options.hops = static_cast<int32_t>(state.range(1));
  const int patch = static_cast<int>(state.range(2));
  const double shift = state.range(3) / 100.0;
  const Scene& scene = CachedScene(patch, shift, -1);
  std::vector<int32_t> all(scene.net.size());
  for (int32_t i = 0; i < scene.net.size(); ++i) all[i] = i;
  const double tolerance =
      shift == 0.0 ? 1e-6 * scene.net.spacing : 0.75 * scene.net.spacing;
  std::vector<PointPair> truth;
  for (const PointPair& p : synthetic::TrueImagePairs(scene, all, tolerance))
    if (!scene.net.points[p.a].umbilic && !scene.net.points[p.b].umbilic)
      truth.push_back(p);
  double rate = 0.0;
  for (auto _ : state) {
    rate = synthetic::OrientationRate(scene, truth, options);
  }
  state.counters["rate"] = rate;
  state.counters["pairs"] = truth.size();
  state.SetLabel(options.method == OrientationMethod::kGeometric
                     ? "geometric"
                     : "curvature_ring");
}
BENCHMARK(BM_OrientationRate)
    ->ArgNames({"method", "hops", "patch", "shift_pct"})
    ->ArgsProduct({{0, 1}, {1, 2, 3, 4}, {0, 1, 2}, {0, 50}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
