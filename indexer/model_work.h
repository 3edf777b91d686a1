// The work the indexer does per model, in a worker process: DetectFile
// (indexer/detect_file.h) bound to its options, and the detector version
// stored with each result.
#ifndef ISODEX_INDEXER_MODEL_WORK_H_
#define ISODEX_INDEXER_MODEL_WORK_H_

#include <string>
#include <string_view>

#include "core/detect.h"
#include "core/occt/sampler.h"
#include "indexer/worker_process.h"

namespace isodex {

// DetectFile bound to its options.
ModelWork DetectionWork(const SamplingOptions& sampling, const DetectOptions& detect);

// The detector version stored with each result: `version`, followed by
// every sampling setting that differs from its default, e.g.
// "isodex-detect-0.1 target-points=2000 seed=3". A result computed with
// other settings then counts as stale, like one of another version.
std::string DetectorConfig(std::string_view version, const SamplingOptions& sampling);

}  // namespace isodex

#endif  // ISODEX_INDEXER_MODEL_WORK_H_
