// Speed of validation by region growing: the mirrored pair of three-face
// free-form patches at several net spacings, grown from one seed with a
// reflection tilted by 1 degree (so that refinement has work to do).
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "core/validation.h"
#include "tests/util/synthetic_net.h"
#include "tests/util/synthetic_scenes.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

const RigidTransform& TrueMirror() {
  static const RigidTransform t = RigidTransform::Mirror(Vec3(1.0, 0.2, -0.1), 3.0);
  return t;
}

const synthetic::Scene& SceneAt(double spacing) {
  static std::map<double, std::unique_ptr<synthetic::Scene>> cache;
  auto& slot = cache[spacing];
  if (!slot) {
    slot = std::make_unique<synthetic::Scene>(synthetic::BuildMultiFaceScene(
        synthetic::FreeFormBump(),
        synthetic::StripsAlongU(synthetic::FreeFormBump(), {-0.3, 0.35}),
        {{RigidTransform{}, 0.0}, {TrueMirror(), 0.5}}, spacing, true, 0));
  }
  return *slot;
}

void BM_GrowPatchPair(benchmark::State& state) {
  const double spacing = 1.0 / state.range(0);
  const synthetic::Scene& scene = SceneAt(spacing);
  const SampleNet& net = scene.net;
  Vec3 reference = Vec3::Zero();
  for (const SamplePoint& p : net.points) reference += p.position;
  reference /= net.size();
  const double diagonal = scene.box.Diagonal();
  // Seed: the first face's middle point and the net point nearest its image.
  const int32_t a = net.face_first[0] + net.face_count[0] / 2;
  const Vec3 image = TrueMirror().Apply(net.points[a].position);
  int32_t b = 0;
  for (int32_t i = 0; i < net.size(); ++i)
    if ((net.points[i].position - image).norm() <
        (net.points[b].position - image).norm())
      b = i;
  Vote seed;
  seed.a = a;
  seed.b = b;
  const RigidTransform tilted =
      RigidTransform::Rotation(Vec3(0.3, 1.0, 0.2), kPi / 180.0, image).Compose(TrueMirror());
  size_t accepted = 0;
  double rms = 0.0;
  for (auto _ : state) {
    const std::optional<GrownPatchPair> pair =
        GrowPatchPair(net, net, tilted, IsometryClass::kReflection, {seed},
                      reference, diagonal);
    if (!pair) state.SkipWithError("did not validate");
    accepted = pair ? pair->matches.a.size() : 0;
    rms = pair ? pair->rms / spacing : 0.0;
  }
  state.counters["net_points"] = net.size();
  state.counters["accepted"] = static_cast<double>(accepted);
  state.counters["rms_over_h"] = rms;
}
// Spacing 1/20 .. 1/100 of the patch's half-width: ~4k to ~100k net points.
BENCHMARK(BM_GrowPatchPair)->Arg(20)->Arg(50)->Arg(100)->Unit(
    benchmark::kMillisecond);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
