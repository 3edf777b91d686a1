#include "indexer/model_work.h"

#include <chrono>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/descriptors.h"
#include "core/occt/brep_model.h"

namespace isodex {
namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

absl::StatusOr<PartRecord> DetectModel(const std::string& path, const SamplingOptions& sampling,
                                       const DetectOptions& detect) {
  const auto t0 = Clock::now();
  absl::StatusOr<BrepModel> model = BrepModel::Read(path);
  const auto t1 = Clock::now();
  if (!model.ok()) return model.status();
  absl::StatusOr<SampleNet> net = SampleModel(*model, sampling);
  const auto t2 = Clock::now();
  if (!net.ok()) return net.status();
  const ModelInfo& info = model->info();
  absl::StatusOr<Detection> detection = DetectSymmetries(*net, info, detect);
  if (!detection.ok())
    return absl::Status(detection.status().code(),
                        absl::StrCat(info.path, ": ", detection.status().message()));
  // The same timing bookkeeping as `isodex detect`.
  StageTimings& t = detection->timings;
  t.read_ms = Ms(t0, t1);
  t.sample_ms = Ms(t1, t2);
  t.total_ms = t.read_ms + t.sample_ms + t.pair_ms + t.cluster_ms + t.validate_ms;

  PartRecord record;
  record.status = PartStatus::kIndexed;
  record.model = info;
  record.detection = *std::move(detection);
  record.signatures = SignaturesFromNet(*net);
  Descriptors descriptors = ComputeDescriptors(*net, info);
  record.descriptors.global = std::move(descriptors.global);
  record.descriptors.per_face = std::move(descriptors.per_face);
  return record;
}

ModelWork DetectionWork(const SamplingOptions& sampling, const DetectOptions& detect) {
  return [sampling, detect](const std::string& path) { return DetectModel(path, sampling, detect); };
}

std::string DetectorConfig(std::string_view version, const SamplingOptions& s) {
  const SamplingOptions d;
  std::string out(version);
  if (s.spacing != d.spacing) absl::StrAppend(&out, absl::StrFormat(" spacing=%.17g", s.spacing));
  if (s.spacing == 0 && s.target_points != d.target_points)
    absl::StrAppend(&out, " target-points=", s.target_points);
  if (s.pairing_samples != d.pairing_samples)
    absl::StrAppend(&out, " pairing-samples=", s.pairing_samples);
  if (s.seed != d.seed) absl::StrAppend(&out, " seed=", s.seed);
  if (s.max_cells_per_face != d.max_cells_per_face)
    absl::StrAppend(&out, " max-cells-per-face=", s.max_cells_per_face);
  if (s.link_radius != d.link_radius)
    absl::StrAppend(&out, absl::StrFormat(" link-radius=%.17g", s.link_radius));
  if (s.relative_umbilic != d.relative_umbilic)
    absl::StrAppend(&out, absl::StrFormat(" relative-umbilic=%.17g", s.relative_umbilic));
  return out;
}

}  // namespace isodex
