// The input of isodex report, export and render: a model file detected on
// the spot, or a stored part (its detection from the database, its source
// file re-read, and checked unchanged, for the tessellation). Also the
// assembly of the report JSON, with --similar.
#ifndef ISODEX_TOOLS_PICTURE_INPUT_H_
#define ISODEX_TOOLS_PICTURE_INPUT_H_

#include <nlohmann/json.hpp>
#include <string>

#include "absl/status/statusor.h"
#include "core/detect.h"
#include "core/detection.h"
#include "core/model_info.h"
#include "core/occt/sampler.h"
#include "core/occt/tessellation.h"
#include "indexer/worker_process.h"
#include "tools/args.h"
#include "tools/report_overview.h"
#include "tools/report_scene.h"

namespace isodex::cli {

struct PictureOptions {
  SamplingOptions sampling;
  DetectOptions detect;
  TessellationOptions tessellation;
  OverviewOptions overview;
  // The worker that reads the model (tools/isolated_model.h).
  WorkerLimits limits;
};

struct Picture {
  std::string name;  // the model path or the part id
  ModelInfo info;
  Detection detection;
  ModelMesh mesh;
  ReportScene scene;
};

// Reads, samples, detects and meshes a model file, in a worker process.
// Errors name the file.
absl::StatusOr<Picture> LoadModelPicture(const std::string& path, const PictureOptions& options);

// The stored part `part_id` of the database `db` (its source file read and
// meshed in a worker process): NotFound for an unknown
// part; FailedPrecondition when it failed to index, when its source file
// is gone, or when the file's sha256 differs from the stored one (the
// stored face numbers may no longer match), or its face count does.
absl::StatusOr<Picture> LoadStoredPicture(const std::string& db, const std::string& part_id,
                                          const PictureOptions& options);

// The isodex.report/1 JSON of `picture` alone.
nlohmann::json PictureReport(const Picture& picture);

// Declares --similar and --top.
void AddSimilarOptions(Args& args);

// The isodex.report/1 JSON of `picture` (and, with --similar, of its
// closest parts in the --db database, each read under `limits`). A usage
// error (IsUsageError) for --similar without --db or a bad --top or
// --deflection.
absl::StatusOr<nlohmann::json> BuildReport(const Args& args, const Picture& picture,
                                           const WorkerLimits& limits);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_PICTURE_INPUT_H_
