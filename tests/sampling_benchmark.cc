// Sampling + signatures: time per net point (issue: at most ~1 us per point
// per core end to end). Run: build/bin/bench_sampling
#include <benchmark/benchmark.h>

#include <filesystem>

#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "eval/models/shapes.h"

namespace isodex {
namespace {

void SampleAndReport(benchmark::State& state, const BrepModel& model, int32_t target) {
  SamplingOptions options;
  options.target_points = target;
  int64_t points = 0;
  for (auto _ : state) {
    absl::StatusOr<SampleNet> net = SampleModel(model, options);
    if (!net.ok()) {
      state.SkipWithError(std::string(net.status().message()).c_str());
      return;
    }
    points = net->size();
    benchmark::DoNotOptimize(net->points.data());
  }
  state.counters["points"] = static_cast<double>(points);
  // Seconds per net point (printed with an SI prefix: 500n = 0.5 us).
  state.counters["time_per_point"] = benchmark::Counter(
      static_cast<double>(points),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_SampleFreeFormPatch(benchmark::State& state) {
  const BrepModel model = *BrepModel::FromShape(shapes::FreeFormPatch(60, 40, 10, 3), "patch");
  SampleAndReport(state, model, static_cast<int32_t>(state.range(0)));
}
BENCHMARK(BM_SampleFreeFormPatch)->Arg(30000)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_SampleOcctModel(benchmark::State& state, const char* path) {
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("model not installed (occt-misc)");
    return;
  }
  const absl::StatusOr<BrepModel> model = BrepModel::Read(path);
  if (!model.ok()) {
    state.SkipWithError(std::string(model.status().message()).c_str());
    return;
  }
  SampleAndReport(state, *model, 30000);
}
BENCHMARK_CAPTURE(BM_SampleOcctModel, bottle, "/usr/share/opencascade/data/occ/bottle.brep")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleOcctModel, pump_topcover,
                  "/usr/share/opencascade/data/occ/Pump_TopCover.brep")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampleOcctModel, bearing_iges, "/usr/share/opencascade/data/iges/bearing.iges")
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
