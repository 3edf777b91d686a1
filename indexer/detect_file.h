// The one pipeline from a model file to a part record: read (core/occt),
// sample, detect (core/detect.h), signatures and descriptors. The indexer's
// workers, the server's uploads, the command line, the evaluation and the
// tests all call it, so a part detected anywhere is the same record.
#ifndef ISODEX_INDEXER_DETECT_FILE_H_
#define ISODEX_INDEXER_DETECT_FILE_H_

#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "core/detect.h"
#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "storage/part_record.h"

namespace isodex {

// What a caller may want back besides the record.
struct DetectFileExtras {
  DetectTrace* trace = nullptr;                // votes and clusters (evaluation)
  std::optional<BrepModel>* model = nullptr;   // the model read (tessellation)
  SampleNet* net = nullptr;                    // the net the trace indexes
};

// PrecheckModelFile (indexer/model_precheck.h), then BrepModel::Read: the
// way every product command reads a model file (in a worker process).
absl::StatusOr<BrepModel> ReadModelFile(const std::string& path);

// Reads (ReadModelFile) and samples the model at `path` and detects its symmetries with
// `detect` (its seed included). Fills model, detection (with read and
// sample timings; total_ms is the sum of the stages), signatures
// (SignaturesFromNet), descriptors (core/descriptors.h) and sets status
// indexed; the identity fields (part_id, source_path, sha256, version)
// stay empty. Errors are the reader's, the sampler's or the detector's,
// each naming the file.
absl::StatusOr<PartRecord> DetectFile(const std::string& path, const SamplingOptions& sampling,
                                      const DetectOptions& detect,
                                      const DetectFileExtras& extras = {});

// DetectFile without the detection: model, signatures, descriptors and
// detection.spacing only. What a similarity query by file needs.
absl::StatusOr<PartRecord> SampleFile(const std::string& path, const SamplingOptions& sampling);

}  // namespace isodex

#endif  // ISODEX_INDEXER_DETECT_FILE_H_
