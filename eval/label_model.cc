#include "eval/label_model.h"

#include <chrono>

#include "core/occt/sampler.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

absl::StatusOr<LabelNet> SampleForLabels(const BrepModel& model, const LabelModelOptions& options,
                                         LabelModelStats* stats) {
  LabelModelStats local;
  if (!stats) stats = &local;
  // Only the points, their areas and their frames are needed: no boundary
  // samples, a token pairing subset.
  SamplingOptions sampling;
  sampling.target_points = options.target_points;
  sampling.pairing_samples = 1;
  sampling.boundary = false;
  SamplingStats sampling_stats;
  const auto t0 = Clock::now();
  absl::StatusOr<SampleNet> net = SampleModel(model, sampling, &sampling_stats);
  stats->sample_ms = Ms(t0, Clock::now());
  if (!net.ok()) return net.status();
  stats->failed_faces = sampling_stats.failed_faces;
  return LabelNet{model.info(), *std::move(net)};
}

absl::StatusOr<LabelNet> SampleFileForLabels(const std::string& path,
                                             const LabelModelOptions& options,
                                             LabelModelStats* stats) {
  LabelModelStats local;
  if (!stats) stats = &local;
  const auto t0 = Clock::now();
  absl::StatusOr<BrepModel> model = BrepModel::Read(path);
  stats->read_ms = Ms(t0, Clock::now());
  if (!model.ok()) return model.status();
  absl::StatusOr<LabelNet> sampled = SampleForLabels(*model, options, stats);
  if (sampled.ok()) sampled->info.path = path;
  return sampled;
}

absl::StatusOr<SymmetryLabels> LabelModel(const BrepModel& model, const LabelModelOptions& options,
                                          LabelModelStats* stats) {
  LabelModelStats local;
  if (!stats) stats = &local;
  ISODEX_ASSIGN_OR_RETURN(const LabelNet sampled, SampleForLabels(model, options, stats));
  const auto t0 = Clock::now();
  SymmetryLabels labels = LabelSymmetry(sampled.net, sampled.info, options.labels);
  stats->label_ms = Ms(t0, Clock::now());
  labels.model = model.info().path;
  return labels;
}

absl::StatusOr<SymmetryLabels> LabelModelFile(const std::string& path,
                                              const LabelModelOptions& options,
                                              LabelModelStats* stats) {
  LabelModelStats local;
  if (!stats) stats = &local;
  ISODEX_ASSIGN_OR_RETURN(const LabelNet sampled, SampleFileForLabels(path, options, stats));
  const auto t0 = Clock::now();
  SymmetryLabels labels = LabelSymmetry(sampled.net, sampled.info, options.labels);
  stats->label_ms = Ms(t0, Clock::now());
  labels.model = path;
  return labels;
}

}  // namespace isodex
