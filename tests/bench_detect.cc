// isodex detect end to end on a generated 100-face model (issue 4: under
// 5 s on the project's 2-core machine), with the per-stage times as
// counters (ms): sample, pair (pairing + orientation + votes), cluster,
// validate (validation + merging + groups). Run: build/bin/bench_detect
// (or `make bench`). BM_DetectPlanar500 (issue 9: under 10 s): a posed
// plate with a 10 x 10 grid of rectangular pockets, 506 faces, all planar
// (eval/models/mechanical_parts.h MakePocketPlate).
#include <benchmark/benchmark.h>

#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRep_Tool.hxx>
#include <Geom_Surface.hxx>
#include <TopoDS_Face.hxx>

#include <chrono>
#include <cmath>
#include <vector>

#include "core/detect.h"
#include "core/occt/brep_model.h"
#include "eval/models/mechanical_parts.h"
#include "core/occt/sampler.h"
#include "eval/models/shapes.h"

namespace isodex {
namespace {

// A free-form patch cut into nu x nv sewn faces, in `copies` copies rotated
// about z (a C_copies pattern): copies * nu * nv faces.
TopoDS_Shape RotatedPatchPattern(int nu, int nv, int copies) {
  const TopoDS_Face face = shapes::FreeFormPatch(40.0, 30.0, 10.0, 7);
  Handle(Geom_Surface) surface = BRep_Tool::Surface(face);
  std::vector<TopoDS_Shape> parts;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j)
      parts.push_back(BRepBuilderAPI_MakeFace(surface, double(i) / nu, double(i + 1) / nu,
                                              double(j) / nv, double(j + 1) / nv, 1e-7)
                          .Face());
  const TopoDS_Shape patch = shapes::Sew(parts);
  std::vector<TopoDS_Shape> pieces;
  for (int k = 0; k < copies; ++k) {
    // Shifted off the axis, then turned about it.
    const RigidTransform t = RigidTransform::Rotation(Vec3::UnitZ(), 2 * M_PI * k / copies)
                                 .Compose(RigidTransform::Translation(Vec3(35, -15, 0)));
    pieces.push_back(shapes::Transformed(patch, t));
  }
  return shapes::Compound(pieces);
}

void DetectModel(benchmark::State& state, const TopoDS_Shape& shape, const char* name) {
  absl::StatusOr<BrepModel> model = BrepModel::FromShape(shape, name);
  if (!model.ok()) {
    state.SkipWithError(std::string(model.status().message()).c_str());
    return;
  }
  SamplingOptions sampling;  // the CLI's defaults: ~30,000 net points
  DetectOptions options;
  double sample_ms = 0, pair_ms = 0, cluster_ms = 0, validate_ms = 0;
  size_t symmetries = 0, faces = 0;
  int64_t iterations = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    absl::StatusOr<SampleNet> net = SampleModel(*model, sampling);
    const auto t1 = std::chrono::steady_clock::now();
    if (!net.ok()) {
      state.SkipWithError(std::string(net.status().message()).c_str());
      return;
    }
    absl::StatusOr<Detection> d = DetectSymmetries(*net, model->info(), options);
    if (!d.ok()) {
      state.SkipWithError(std::string(d.status().message()).c_str());
      return;
    }
    sample_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    pair_ms += d->timings.pair_ms;
    cluster_ms += d->timings.cluster_ms;
    validate_ms += d->timings.validate_ms;
    symmetries = d->symmetries.size();
    faces = model->info().faces.size();
    ++iterations;
  }
  const double n = static_cast<double>(std::max<int64_t>(1, iterations));
  state.counters["faces"] = static_cast<double>(faces);
  state.counters["symmetries"] = static_cast<double>(symmetries);
  state.counters["sample_ms"] = sample_ms / n;
  state.counters["pair_ms"] = pair_ms / n;
  state.counters["cluster_ms"] = cluster_ms / n;
  state.counters["validate_ms"] = validate_ms / n;
}

void BM_Detect100Faces(benchmark::State& state) {
  // 4 copies of a patch of 5 x 5 faces: 100 faces, C_4.
  DetectModel(state, RotatedPatchPattern(5, 5, 4), "c4-of-25-faces");
}
BENCHMARK(BM_Detect100Faces)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

void BM_DetectPlanar500(benchmark::State& state) {
  const MechanicalPart plate = MakePocketPlate(10, 1);
  if (plate.shape.IsNull()) {
    state.SkipWithError("could not build the pocket plate");
    return;
  }
  DetectModel(state, plate.shape, "pocket-plate-10x10");
}
BENCHMARK(BM_DetectPlanar500)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
