#include "tools/model_input.h"

#include <chrono>

#include "indexer/detect_file.h"

namespace isodex::cli {
namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
}  // namespace

void AddSamplingOptions(Args& args) {
  const SamplingOptions defaults;
  args.Option("spacing", "H", "net spacing h in mm", "sqrt(area / target points)");
  args.Option("target-points", "N", "net size aimed at when --spacing is not given",
              std::to_string(defaults.target_points));
  args.Option("pairing-samples", "N", "size of the pairing subset",
              std::to_string(defaults.pairing_samples));
  args.Option("seed", "S", "seed of the pairing subset (and of everything random after it)",
              std::to_string(defaults.seed));
}

absl::StatusOr<SamplingOptions> GetSamplingOptions(const Args& args) {
  SamplingOptions options;
  auto spacing = args.GetDouble("spacing", 0.0, 1e-9, 1e12);
  if (!spacing.ok()) return spacing.status();
  auto target = args.GetInt("target-points", options.target_points, 1, 50'000'000);
  if (!target.ok()) return target.status();
  auto pairing = args.GetInt("pairing-samples", options.pairing_samples, 0, 50'000'000);
  if (!pairing.ok()) return pairing.status();
  auto seed = args.GetInt("seed", static_cast<int64_t>(options.seed), 0, INT64_MAX);
  if (!seed.ok()) return seed.status();
  options.spacing = *spacing;
  options.target_points = static_cast<int32_t>(*target);
  options.pairing_samples = static_cast<int32_t>(*pairing);
  options.seed = static_cast<uint64_t>(*seed);
  return options;
}

absl::StatusOr<SampledModel> ReadAndSample(const std::string& path,
                                           const SamplingOptions& options) {
  const auto t0 = Clock::now();
  absl::StatusOr<BrepModel> model = ReadModelFile(path);
  const auto t1 = Clock::now();
  if (!model.ok()) return model.status();
  SamplingStats stats;
  absl::StatusOr<SampleNet> net = SampleModel(*model, options, &stats);
  const auto t2 = Clock::now();
  if (!net.ok()) return net.status();
  return SampledModel{*std::move(model), *std::move(net), stats, Ms(t0, t1), Ms(t1, t2)};
}

void AddOrientationOption(Args& args) {
  args.Option("orientation", "METHOD",
              "frame orientation: combined (the mismatches of both methods multiplied),\n"
              "                          ring (the paper's curvature rings) or geometric",
              "combined");
}

absl::StatusOr<OrientationMethod> ParseOrientation(const std::string& name) {
  if (name == "combined") return OrientationMethod::kCombined;
  if (name == "ring") return OrientationMethod::kCurvatureRing;
  if (name == "geometric") return OrientationMethod::kGeometric;
  return absl::InvalidArgumentError(
      "--orientation must be combined, ring or geometric, got '" + name + "'");
}

absl::StatusOr<ClusteringMethod> ParseClustering(const std::string& name) {
  if (name == "spectral") return ClusteringMethod::kSpectral;
  if (name == "meanshift6d") return ClusteringMethod::kMeanShift6D;
  return absl::InvalidArgumentError(
      "--clustering must be spectral or meanshift6d, got '" + name + "'");
}

nlohmann::json Vec3Json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json BoxJson(const Box3& b) { return {Vec3Json(b.min), Vec3Json(b.max)}; }

nlohmann::json ModelJson(const ModelInfo& info) {
  return {{"path", info.path},
          {"format", std::string(ModelFormatName(info.format))},
          {"faces", info.faces.size()},
          {"area", info.area},
          {"bbox", BoxJson(info.bbox)},
          {"diagonal", info.diagonal}};
}

}  // namespace isodex::cli
