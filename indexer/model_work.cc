#include "indexer/model_work.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "indexer/detect_file.h"

namespace isodex {

ModelWork DetectionWork(const SamplingOptions& sampling, const DetectOptions& detect) {
  return [sampling, detect](const std::string& path) { return DetectFile(path, sampling, detect); };
}

std::string DetectorConfig(std::string_view version, const SamplingOptions& s) {
  const SamplingOptions d;
  std::string out(version);
  if (s.spacing != d.spacing) absl::StrAppend(&out, absl::StrFormat(" spacing=%.17g", s.spacing));
  if (s.spacing == 0 && s.target_points != d.target_points)
    absl::StrAppend(&out, " target-points=", s.target_points);
  if (s.pairing_samples != d.pairing_samples)
    absl::StrAppend(&out, " pairing-samples=", s.pairing_samples);
  if (s.seed != d.seed) absl::StrAppend(&out, " seed=", s.seed);
  if (s.max_cells_per_face != d.max_cells_per_face)
    absl::StrAppend(&out, " max-cells-per-face=", s.max_cells_per_face);
  if (s.link_radius != d.link_radius)
    absl::StrAppend(&out, absl::StrFormat(" link-radius=%.17g", s.link_radius));
  if (s.relative_umbilic != d.relative_umbilic)
    absl::StrAppend(&out, absl::StrFormat(" relative-umbilic=%.17g", s.relative_umbilic));
  return out;
}

}  // namespace isodex
