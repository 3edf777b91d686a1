// Pairing, frame orientation and vote classification: speed, peak memory
// and the orientation rate of both methods on ground truth.
//
//   bench_pairing --benchmark_filter=PairOrientClassify   (speed, memory)
//   bench_pairing --benchmark_filter=OrientationRate      (both methods)
//   bench_pairing --benchmark_filter=ClassAccuracy
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "core/isometry.h"
#include "core/orientation.h"
#include "core/pairing.h"
#include "core/votes.h"
#include "tests/util/synthetic_net.h"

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

// The mixed-copies scene (patch + 6 copies, one per class, parameterisations
// reversed/swapped). Sampling: 0 exact images, 1 copies shifted half a step,
// 2 copies sampled with 0.8x the steps. Built once per argument set.
const Scene& CachedScene(int patch, int sampling, int32_t pairing_count) {
  static std::map<std::tuple<int, int, int32_t>, std::unique_ptr<Scene>> cache;
  auto& slot = cache[{patch, sampling, pairing_count}];
  if (slot) return *slot;
  constexpr double kSpacing = 0.05;
  Scene mixed = synthetic::MixedCopiesScene(
      PatchByIndex(patch), kSpacing, sampling == 1 ? 0.5 : 0.0, pairing_count,
      7);
  if (sampling == 2) {
    std::vector<synthetic::Placement> placements(mixed.transforms.size());
    for (size_t k = 0; k < placements.size(); ++k) {
      placements[k].transform = mixed.transforms[k];
      placements[k].reverse_u = k % 2 == 1;
      placements[k].swap_uv = k % 3 == 2;
      if (k > 0) placements[k].step_scale = 0.8;
    }
    mixed = synthetic::BuildScene(PatchByIndex(patch), placements, kSpacing,
                                  pairing_count, 7);
  }
  slot = std::make_unique<Scene>(std::move(mixed));
  return *slot;
}

std::vector<int32_t> AllPoints(const SampleNet& net) {
  std::vector<int32_t> ids(net.size());
  for (int32_t i = 0; i < net.size(); ++i) ids[i] = i;
  return ids;
}

// Image pairs (non-umbilic): exact ones, or the nearest copy point within
// 0.75 steps when the copies are resampled.
std::vector<PointPair> ImagePairs(const Scene& scene, int sampling) {
  const double tolerance =
      (sampling == 0 ? 1e-6 : 0.75) * scene.net.spacing;
  std::vector<PointPair> out;
  for (const PointPair& p :
       synthetic::TrueImagePairs(scene, AllPoints(scene.net), tolerance))
    if (!scene.net.points[p.a].umbilic && !scene.net.points[p.b].umbilic)
      out.push_back(p);
  return out;
}

const char* MethodName(OrientationMethod m) {
  switch (m) {
    case OrientationMethod::kGeometric:
      return "geometric";
    case OrientationMethod::kCurvatureRing:
      return "curvature_ring";
    default:
      return "combined";
  }
}

// Options from the arguments (method, geometric_hops, ring_hops) at
// state.range(0..2).
OrientationOptions OptionsFromArgs(const benchmark::State& state) {
  OrientationOptions options;
  options.method = static_cast<OrientationMethod>(state.range(0));
  options.geometric_hops = static_cast<int32_t>(state.range(1));
  options.ring_hops = static_cast<int32_t>(state.range(2));
  return options;
}

// (method, geometric_hops, ring_hops) triples worth comparing, each
// followed by `rest`.
void MethodArgs(benchmark::internal::Benchmark* b,
                const std::vector<std::vector<int64_t>>& rest) {
  const int64_t kGeo = static_cast<int64_t>(OrientationMethod::kGeometric);
  const int64_t kRing = static_cast<int64_t>(OrientationMethod::kCurvatureRing);
  const int64_t kBoth = static_cast<int64_t>(OrientationMethod::kCombined);
  const std::vector<std::vector<int64_t>> methods = {
      {kGeo, 1, 3},  {kGeo, 2, 3},  {kGeo, 3, 3},  {kGeo, 4, 3},  // 3: alone
      {kRing, 1, 1}, {kRing, 1, 2}, {kRing, 1, 3}, {kRing, 1, 4},
      {kBoth, 1, 3}, {kBoth, 3, 3}, {kBoth, 1, 4}};  // (1, 3): default
  std::vector<std::vector<int64_t>> all = {{}};
  for (const auto& values : rest) {
    std::vector<std::vector<int64_t>> next;
    for (const auto& prefix : all)
      for (int64_t v : values) {
        next.push_back(prefix);
        next.back().push_back(v);
      }
    all = std::move(next);
  }
  for (const auto& m : methods)
    for (const auto& r : all) {
      std::vector<int64_t> args = m;
      args.insert(args.end(), r.begin(), r.end());
      b->Args(args);
    }
}

// The workload: 5,000 pairing points (of 14,168 net points), up to
// 20 partners each: pairing + orientation + classification, one core.
// Each point queries its 20 nearest matching partners; the union of these
// unordered pairs is what gets oriented and classified.
// VmHWM is the process's peak; run this benchmark alone for a clean number.
void BM_PairOrientClassify(benchmark::State& state) {
  const OrientationMethod method =
      static_cast<OrientationMethod>(state.range(0));
  const Scene& scene = CachedScene(0, 0, 5000);
  VoteOptions options;
  options.pairing.max_partners_per_point = 20;
  options.pairing.relative_tolerance = state.range(1) / 100.0;
  options.orientation.method = method;
  const Vec3 reference = scene.box.Center();
  const double diagonal = scene.box.Diagonal();
  std::vector<Vote> votes;
  size_t pairs = 0;
  for (auto _ : state) {
    const std::vector<PointPair> p =
        PairPointsWithin(scene.net, scene.net.pairing, options.pairing);
    votes = VotesFromPairs(scene.net, scene.net, p, reference, diagonal,
                           options);
    pairs = p.size();
    benchmark::DoNotOptimize(votes.data());
  }
  // Class accuracy over the votes that join a point with its exact image.
  int64_t images = 0, right = 0;
  for (const Vote& v : votes) {
    if (scene.net.points[v.a].face == scene.net.points[v.b].face ||
        (scene.base_positions[v.a] - scene.base_positions[v.b]).norm() >
            1e-6 * scene.net.spacing)
      continue;
    ++images;
    right += v.params.cls ==
             ClassifyIsometry(synthetic::TrueTransform(scene, v.a, v.b),
                              reference, diagonal, options.classify)
                 .cls;
  }
  state.counters["pairing_points"] = scene.net.pairing.size();
  state.counters["pairs"] = pairs;
  state.counters["votes"] = votes.size();
  state.counters["image_votes"] = images;
  state.counters["class_accuracy"] = images ? double(right) / images : 0.0;
  state.counters["VmHWM_kB"] = PeakResidentKb();
  state.SetLabel(MethodName(method));
}
// Args: method (0 geometric, 1 curvature ring, 2 combined; default hops),
// relative tolerance in percent (5: the default; 25 saturates the partner
// bound).
BENCHMARK(BM_PairOrientClassify)
    ->ArgNames({"method", "tol_pct"})
    ->ArgsProduct({{2, 1, 0}, {5, 25}})
    ->Unit(benchmark::kMillisecond);

// The stages alone, same workload.
void BM_Pairing(benchmark::State& state) {
  const Scene& scene = CachedScene(0, 0, 5000);
  size_t pairs = 0;
  for (auto _ : state) {
    const std::vector<PointPair> p =
        PairPointsWithin(scene.net, scene.net.pairing);
    pairs = p.size();
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["pairs"] = pairs;
}
BENCHMARK(BM_Pairing)->Unit(benchmark::kMillisecond);

void BM_Orientation(benchmark::State& state) {
  const Scene& scene = CachedScene(0, 0, 5000);
  const std::vector<PointPair> pairs =
      PairPointsWithin(scene.net, scene.net.pairing);
  const OrientationOptions options = OptionsFromArgs(state);
  for (auto _ : state) {
    const std::vector<FrameOrientation> o =
        OrientPairs(scene.net, scene.net, pairs, options);
    benchmark::DoNotOptimize(o.data());
  }
  state.counters["pairs"] = pairs.size();
  state.SetLabel(MethodName(options.method));
}
BENCHMARK(BM_Orientation)
    ->ArgNames({"method", "geo_hops", "ring_hops"})
    ->Apply([](benchmark::internal::Benchmark* b) { MethodArgs(b, {}); })
    ->Unit(benchmark::kMillisecond);

// Orientation rate against ground truth over all image pairs of the scene.
// Args: method (0 geometric, 1 curvature ring, 2 combined), geometric and
// ring hops, patch (0 bump, 1 saddle, 2 wavy), sampling (0 exact images,
// 1 copies shifted half a step, 2 copies with 0.8x steps).
void BM_OrientationRate(benchmark::State& state) {
  const OrientationOptions options = OptionsFromArgs(state);
  const int patch = static_cast<int>(state.range(3));
  const int sampling = static_cast<int>(state.range(4));
  const Scene& scene = CachedScene(patch, sampling, -1);
  const std::vector<PointPair> truth = ImagePairs(scene, sampling);
  double rate = 0.0;
  for (auto _ : state) rate = synthetic::OrientationRate(scene, truth, options);
  state.counters["rate"] = rate;
  state.counters["pairs"] = truth.size();
  state.SetLabel(MethodName(options.method));
}
BENCHMARK(BM_OrientationRate)
    ->ArgNames({"method", "geo_hops", "ring_hops", "patch", "sampling"})
    ->Apply([](benchmark::internal::Benchmark* b) {
      MethodArgs(b, {{0, 1, 2}, {0, 1, 2}});
    })
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Orientation rate over the pairs that the pairing stage proposes (2,500
// pairing points) whose partner lies within r_tenths / 10 spacings of the
// true image: the votes that feed a cluster. Far from the image the local
// shapes stop matching and local near-symmetries (wave crests) take over,
// so these rates fall with the distance for any method. Args as
// BM_OrientationRate, then r_tenths.
void BM_OrientationRateNearImage(benchmark::State& state) {
  const OrientationOptions options = OptionsFromArgs(state);
  const Scene& scene = CachedScene(static_cast<int>(state.range(3)),
                                   static_cast<int>(state.range(4)), 2500);
  const double radius = state.range(5) / 10.0 * scene.net.spacing;
  std::vector<PointPair> near;
  for (const PointPair& p : PairPointsWithin(scene.net, scene.net.pairing))
    if (scene.net.points[p.a].face != scene.net.points[p.b].face &&
        (scene.base_positions[p.a] - scene.base_positions[p.b]).norm() <
            radius)
      near.push_back(p);
  double rate = 0.0;
  for (auto _ : state) rate = synthetic::OrientationRate(scene, near, options);
  state.counters["rate"] = rate;
  state.counters["pairs"] = near.size();
  state.SetLabel(MethodName(options.method));
}
BENCHMARK(BM_OrientationRateNearImage)
    ->ArgNames({"method", "geo_hops", "ring_hops", "patch", "sampling",
                "r_tenths"})
    ->Apply([](benchmark::internal::Benchmark* b) {
      MethodArgs(b, {{0, 1, 2}, {0, 1, 2}, {15, 30}});
    })
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Class accuracy of the votes of image pairs (true class: the true
// transform classified with the same options). zero_tol 0: strict
// ClassifyOptions{} (1e-6); 1: the VoteOptions default (0.05 rad, 1% of
// the diagonal); 2: 0.05 rad and 2 spacings. With resampled copies the
// votes are inexact, and strict tolerances turn pure rotations,
// reflections and translations into screws and glides.
void BM_ClassAccuracy(benchmark::State& state) {
  const int patch = static_cast<int>(state.range(0));
  const int sampling = static_cast<int>(state.range(1));
  const Scene& scene = CachedScene(patch, sampling, -1);
  const std::vector<PointPair> pairs = ImagePairs(scene, sampling);
  const Vec3 reference = scene.box.Center();
  const double diagonal = scene.box.Diagonal();
  VoteOptions options;
  if (state.range(2) == 0) options.classify = ClassifyOptions{};
  if (state.range(2) == 2) {
    options.classify.zero_shift = 2.0 * scene.net.spacing / diagonal;
    options.classify.zero_angle = 0.05;
  }
  double accuracy = 0.0;
  for (auto _ : state) {
    const std::vector<Vote> votes =
        VotesFromPairs(scene.net, scene.net, pairs, reference, diagonal,
                       options);
    int64_t right = 0;
    for (const Vote& v : votes)
      right += v.params.cls ==
               ClassifyIsometry(synthetic::TrueTransform(scene, v.a, v.b),
                                reference, diagonal, options.classify)
                   .cls;
    accuracy = votes.empty() ? 0.0 : double(right) / votes.size();
  }
  state.counters["class_accuracy"] = accuracy;
  state.counters["pairs"] = pairs.size();
}
BENCHMARK(BM_ClassAccuracy)
    ->ArgNames({"patch", "sampling", "zero_tol"})
    ->ArgsProduct({{0, 1, 2}, {0, 1}, {0, 1, 2}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
