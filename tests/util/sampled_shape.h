// Sampling a shape built in memory, as the tests and benchmarks of the
// sampler, the detector and the similarity search need it: the model and
// its net, or a part record without detection.
#ifndef ISODEX_TESTS_UTIL_SAMPLED_SHAPE_H_
#define ISODEX_TESTS_UTIL_SAMPLED_SHAPE_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "core/occt/brep_model.h"
#include "core/occt/sampler.h"
#include "storage/part_record.h"

class TopoDS_Shape;

namespace isodex::testing {

struct SampledShape {
  BrepModel model;
  SampleNet net;
};

// BrepModel::FromShape(shape, name), then SampleModel with `options`.
// Errors: the first of the two that fails.
absl::StatusOr<SampledShape> SampleShape(const TopoDS_Shape& shape,
                                         const SamplingOptions& options = {},
                                         const std::string& name = "test");

// The default options with the net spacing set to `h` (mm).
SamplingOptions WithSpacing(double h);
// The default options with target_points = `points` and, when
// pairing_samples > 0, that pairing subset size.
SamplingOptions WithTargetPoints(int32_t points, int32_t pairing_samples = 0);

// A record as the indexer makes it, without the detection: part_id and
// model.path `part_id`, source_path part_id + ".brep", sha256 64 zeros,
// detector_version "test", status indexed, the model, detection.spacing,
// the signatures and the descriptors of the net. Errors: SampleShape's.
absl::StatusOr<PartRecord> RecordOfShape(const TopoDS_Shape& shape, const std::string& part_id,
                                         const SamplingOptions& options);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_SAMPLED_SHAPE_H_
