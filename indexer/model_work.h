// The work the indexer does per model, in a worker process: read the
// file, sample its net, detect its symmetries (exactly as `isodex detect`
// does with the same options), and return them as a record to store.
#ifndef ISODEX_INDEXER_MODEL_WORK_H_
#define ISODEX_INDEXER_MODEL_WORK_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/detect.h"
#include "core/occt/sampler.h"
#include "indexer/worker_process.h"
#include "storage/part_record.h"

namespace isodex {

// Reads and samples the model at `path` and detects its symmetries with
// `detect` (its seed included). Fills model, detection (with read and
// sample timings), signatures (SignaturesFromNet), descriptors
// (ComputeDescriptors, core/descriptors.h) and sets status indexed;
// the identity fields stay empty. Errors are the reader's, the sampler's or
// the detector's, each naming the file.
absl::StatusOr<PartRecord> DetectModel(const std::string& path, const SamplingOptions& sampling,
                                       const DetectOptions& detect);

// DetectModel bound to its options.
ModelWork DetectionWork(const SamplingOptions& sampling, const DetectOptions& detect);

// The detector version stored with each result: `version`, followed by
// every sampling setting that differs from its default, e.g.
// "isodex-detect-0.1 target-points=2000 seed=3". A result computed with
// other settings then counts as stale, like one of another version.
std::string DetectorConfig(std::string_view version, const SamplingOptions& sampling);

}  // namespace isodex

#endif  // ISODEX_INDEXER_MODEL_WORK_H_
