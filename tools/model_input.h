// What the model-reading subcommands (inspect, votes, detect) share: the
// sampling options, reading and sampling with timings, and the JSON of the
// model's description.
#ifndef ISODEX_TOOLS_MODEL_INPUT_H_
#define ISODEX_TOOLS_MODEL_INPUT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "absl/status/statusor.h"
#include "core/occt/brep_model.h"
#include "core/detect.h"
#include "core/occt/sampler.h"
#include "tools/args.h"

namespace isodex::cli {

// Declares --spacing, --target-points, --pairing-samples and --seed.
void AddSamplingOptions(Args& args);
// Reads them back (InvalidArgument naming the option on a bad value).
absl::StatusOr<SamplingOptions> GetSamplingOptions(const Args& args);

struct SampledModel {
  BrepModel model;
  SampleNet net;
  SamplingStats stats;
  double read_ms = 0.0;
  double sample_ms = 0.0;
};

// Reads `path` (ReadModelFile: pre-checked) and samples it; errors name
// the file. Runs OpenCASCADE: call it in a worker (tools/isolated_model.h).
absl::StatusOr<SampledModel> ReadAndSample(const std::string& path,
                                           const SamplingOptions& options);

// Declares --orientation.
void AddOrientationOption(Args& args);
// "combined", "ring", "geometric" (InvalidArgument naming --orientation).
absl::StatusOr<OrientationMethod> ParseOrientation(const std::string& name);
// "spectral", "meanshift6d" (InvalidArgument naming --clustering).
absl::StatusOr<ClusteringMethod> ParseClustering(const std::string& name);

nlohmann::json BoxJson(const Box3& b);
nlohmann::json Vec3Json(const Vec3& v);
// {"path", "format", "faces", "area", "bbox", "diagonal"} plus extra fields.
nlohmann::json ModelJson(const ModelInfo& info);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_MODEL_INPUT_H_
