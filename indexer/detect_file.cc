#include "indexer/detect_file.h"

#include <chrono>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/descriptors.h"
#include "indexer/model_precheck.h"
#include "query/similar_search.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Sampled {
  std::optional<BrepModel> model;
  SampleNet net;
  double read_ms = 0.0;
  double sample_ms = 0.0;
};

absl::StatusOr<Sampled> ReadAndSample(const std::string& path, const SamplingOptions& sampling) {
  const auto t0 = Clock::now();
  absl::StatusOr<BrepModel> model = ReadModelFile(path);
  const auto t1 = Clock::now();
  if (!model.ok()) return model.status();
  absl::StatusOr<SampleNet> net = SampleModel(*model, sampling);
  const auto t2 = Clock::now();
  if (!net.ok()) return net.status();
  Sampled out;
  out.model.emplace(*std::move(model));
  out.net = *std::move(net);
  out.read_ms = Ms(t0, t1);
  out.sample_ms = Ms(t1, t2);
  return out;
}

// Model, signatures and descriptors of a sampled model. The descriptors
// come from the whole net; the signatures kept are the net verification
// uses (ThinRecordSignatures to kStoredNetPoints), which is all a stored
// part's signatures serve.
PartRecord RecordOf(const Sampled& s) {
  PartRecord record;
  record.status = PartStatus::kIndexed;
  record.model = s.model->info();
  record.detection.spacing = s.net.spacing;
  record.detection.net_points = s.net.size();
  record.signatures = SignaturesFromNet(s.net);
  Descriptors descriptors = ComputeDescriptors(s.net, record.model);
  record.descriptors.global = std::move(descriptors.global);
  record.descriptors.per_face = std::move(descriptors.per_face);
  ThinRecordSignatures(&record, kStoredNetPoints);
  return record;
}

}  // namespace

absl::StatusOr<BrepModel> ReadModelFile(const std::string& path) {
  absl::Status checked = PrecheckModelFile(path);
  if (!checked.ok()) return checked;
  return BrepModel::Read(path);
}

absl::StatusOr<PartRecord> DetectFile(const std::string& path, const SamplingOptions& sampling,
                                      const DetectOptions& detect,
                                      const DetectFileExtras& extras) {
  absl::StatusOr<Sampled> sampled = ReadAndSample(path, sampling);
  if (!sampled.ok()) return sampled.status();
  const ModelInfo& info = sampled->model->info();
  absl::StatusOr<Detection> detection =
      DetectSymmetries(sampled->net, info, detect, extras.trace);
  if (!detection.ok())
    return absl::Status(detection.status().code(),
                        absl::StrCat(info.path, ": ", detection.status().message()));
  StageTimings& t = detection->timings;
  t.read_ms = sampled->read_ms;
  t.sample_ms = sampled->sample_ms;
  t.total_ms = t.read_ms + t.sample_ms + t.pair_ms + t.cluster_ms + t.validate_ms;

  PartRecord record = RecordOf(*sampled);
  record.detection = *std::move(detection);
  if (extras.model != nullptr) *extras.model = std::move(sampled->model);
  if (extras.net != nullptr) *extras.net = std::move(sampled->net);
  return record;
}

absl::StatusOr<PartRecord> SampleFile(const std::string& path, const SamplingOptions& sampling) {
  absl::StatusOr<Sampled> sampled = ReadAndSample(path, sampling);
  if (!sampled.ok()) return sampled.status();
  return RecordOf(*sampled);
}

}  // namespace isodex
