// Per-call cost of ClassifyIsometry and IsometryDistance (the inner loop of
// pairing and of the affinity matrix).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "core/isometry.h"

namespace isodex {
namespace {

const Vec3 kReference(0.0, 0.0, 0.0);
constexpr double kDiagonal = 2.0;
constexpr int kCount = 4096;

// Random frame-to-frame transforms as pairing produces them: R = Fj Fi^T,
// t = pj - R pi; half direct, half indirect.
struct Votes {
  std::vector<RigidTransform> transforms;
  std::vector<Vec3> midpoints;
};

Votes MakeVotes(bool indirect_too) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Votes v;
  for (int i = 0; i < kCount; ++i) {
    const Mat3 fi = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    Mat3 fj = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    if (indirect_too && i % 2 == 1) fj.col(2) = -fj.col(2);
    const Vec3 pi(u(rng), u(rng), u(rng));
    const Vec3 pj(u(rng), u(rng), u(rng));
    RigidTransform t;
    t.rotation = fj * fi.transpose();
    t.translation = pj - t.rotation * pi;
    v.transforms.push_back(t);
    v.midpoints.push_back(0.5 * (pi + pj));
  }
  return v;
}

void BM_ClassifyIsometry(benchmark::State& state) {
  const Votes votes = MakeVotes(true);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ClassifyIsometry(votes.transforms[i], kReference, kDiagonal));
    i = (i + 1) % kCount;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ClassifyIsometry);

// Distances within one class, as in the affinity matrix.
void BM_IsometryDistance(benchmark::State& state) {
  const bool indirect = state.range(0) != 0;
  const Votes votes = MakeVotes(true);
  std::vector<IsometryParams> params;
  std::vector<Vec3> mids;
  const IsometryClass wanted =
      indirect ? IsometryClass::kRotoreflection : IsometryClass::kScrew;
  for (int i = 0; i < kCount; ++i) {
    const IsometryParams p =
        ClassifyIsometry(votes.transforms[i], kReference, kDiagonal);
    if (p.cls == wanted) {
      params.push_back(p);
      mids.push_back(votes.midpoints[i]);
    }
  }
  const size_t n = params.size();
  size_t i = 0, j = n / 2;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        IsometryDistance(params[i], mids[i], params[j], mids[j], kDiagonal));
    i = (i + 1) % n;
    j = (j + 3) % n;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(indirect ? "rotoreflection" : "screw");
}
BENCHMARK(BM_IsometryDistance)->Arg(0)->Arg(1);

void BM_IsometryFeatures(benchmark::State& state) {
  const Votes votes = MakeVotes(true);
  std::vector<IsometryParams> params;
  for (const RigidTransform& t : votes.transforms) {
    params.push_back(ClassifyIsometry(t, kReference, kDiagonal));
  }
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        IsometryFeatures(params[i], votes.midpoints[i], kDiagonal));
    i = (i + 1) % kCount;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IsometryFeatures);

// Classify a vote and compare it with the previous vote of the same
// handedness: the combined per-pair cost.
void BM_ClassifyAndDistance(benchmark::State& state) {
  const Votes votes = MakeVotes(false);
  IsometryParams previous =
      ClassifyIsometry(votes.transforms[0], kReference, kDiagonal);
  int i = 1;
  double sum = 0.0;
  for (auto _ : state) {
    const IsometryParams p =
        ClassifyIsometry(votes.transforms[i], kReference, kDiagonal);
    if (p.cls == previous.cls) {
      sum += IsometryDistance(p, votes.midpoints[i], previous,
                              votes.midpoints[i - 1], kDiagonal);
    }
    previous = p;
    i = i + 1 < kCount ? i + 1 : 1;
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ClassifyAndDistance);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
