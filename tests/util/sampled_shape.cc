#include "tests/util/sampled_shape.h"

#include <TopoDS_Shape.hxx>

#include <utility>

#include "core/descriptors.h"
#include "core/status_macros.h"

namespace isodex::testing {

absl::StatusOr<SampledShape> SampleShape(const TopoDS_Shape& shape, const SamplingOptions& options,
                                         const std::string& name) {
  ISODEX_ASSIGN_OR_RETURN(BrepModel model, BrepModel::FromShape(shape, name));
  ISODEX_ASSIGN_OR_RETURN(SampleNet net, SampleModel(model, options));
  return SampledShape{std::move(model), std::move(net)};
}

SamplingOptions WithSpacing(double h) {
  SamplingOptions o;
  o.spacing = h;
  return o;
}

SamplingOptions WithTargetPoints(int32_t points, int32_t pairing_samples) {
  SamplingOptions o;
  o.target_points = points;
  if (pairing_samples > 0) o.pairing_samples = pairing_samples;
  return o;
}

absl::StatusOr<PartRecord> RecordOfShape(const TopoDS_Shape& shape, const std::string& part_id,
                                         const SamplingOptions& options) {
  ISODEX_ASSIGN_OR_RETURN(const SampledShape s, SampleShape(shape, options, part_id));
  PartRecord r;
  r.part_id = part_id;
  r.source_path = part_id + ".brep";
  r.sha256 = std::string(64, '0');
  r.detector_version = "test";
  r.status = PartStatus::kIndexed;
  r.model = s.model.info();
  r.detection.spacing = s.net.spacing;
  r.signatures = SignaturesFromNet(s.net);
  Descriptors d = ComputeDescriptors(s.net, r.model);
  r.descriptors.global = std::move(d.global);
  r.descriptors.per_face = std::move(d.per_face);
  return r;
}

}  // namespace isodex::testing
