// The model-reading subcommands (inspect, votes, detect, report, export,
// render, similar --file) read each model in a worker process
// (indexer/worker_process.h) under a time and a memory limit, as isodex
// index does, so that a hostile or broken file that makes OpenCASCADE
// loop, crash or exhaust memory ends the command with an error naming the
// file (issue 15 item 12). No OpenCASCADE code runs in the command's own
// process.
#ifndef ISODEX_TOOLS_ISOLATED_MODEL_H_
#define ISODEX_TOOLS_ISOLATED_MODEL_H_

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "absl/status/statusor.h"
#include "core/detect.h"
#include "core/occt/sampler.h"
#include "indexer/worker_process.h"
#include "storage/part_record.h"
#include "tools/args.h"

namespace isodex::cli {

inline constexpr double kDefaultModelTimeoutS = 300.0;

// Declares --timeout S (default 300; `timeout_help` replaces the help
// line when given) and --max-memory-mb M (default 4096, 0: none).
void AddWorkerOptions(Args& args, const std::string& timeout_help = "");
// Reads them back; a usage error for a value out of range.
absl::StatusOr<WorkerLimits> GetWorkerLimits(const Args& args);

// Runs `work(path)` in a worker under `limits`: its bytes, or its error.
// An error that does not name the file gets "PATH: " in front ("m.step:
// timed out after 300 s").
absl::StatusOr<std::string> RunInWorker(const std::string& path, ModelBytesWork work,
                                        const WorkerLimits& limits);

// RunInWorker for work whose result is a JSON document (sent as CBOR).
using JsonWork = std::function<absl::StatusOr<nlohmann::json>(const std::string& path)>;
absl::StatusOr<nlohmann::json> RunJsonInWorker(const std::string& path, JsonWork work,
                                               const WorkerLimits& limits);

// DetectFile and SampleFile (indexer/detect_file.h) in a worker; the
// record comes back over the indexer's wire (range-checked).
absl::StatusOr<PartRecord> DetectInWorker(const std::string& path, const SamplingOptions& sampling,
                                          const DetectOptions& detect, const WorkerLimits& limits);
absl::StatusOr<PartRecord> SampleInWorker(const std::string& path, const SamplingOptions& sampling,
                                          const WorkerLimits& limits);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_ISOLATED_MODEL_H_
