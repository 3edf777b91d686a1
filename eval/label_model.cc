#include "eval/label_model.h"

#include <chrono>

#include "core/occt/sampler.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

absl::StatusOr<SymmetryLabels> LabelModel(const BrepModel& model, const LabelModelOptions& options,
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
  const auto t1 = Clock::now();
  stats->sample_ms = Ms(t0, t1);
  if (!net.ok()) return net.status();
  stats->failed_faces = sampling_stats.failed_faces;
  SymmetryLabels labels = LabelSymmetry(*net, model.info(), options.labels);
  stats->label_ms = Ms(t1, Clock::now());
  labels.model = model.info().path;
  return labels;
}

absl::StatusOr<SymmetryLabels> LabelModelFile(const std::string& path,
                                              const LabelModelOptions& options,
                                              LabelModelStats* stats) {
  LabelModelStats local;
  if (!stats) stats = &local;
  const auto t0 = Clock::now();
  absl::StatusOr<BrepModel> model = BrepModel::Read(path);
  stats->read_ms = Ms(t0, Clock::now());
  if (!model.ok()) return model.status();
  absl::StatusOr<SymmetryLabels> labels = LabelModel(*model, options, stats);
  if (labels.ok()) labels->model = path;
  return labels;
}

}  // namespace isodex
