// The sample net of a B-rep model (method.md sections 1-2; paper 4.2-4.3):
// per face an arc-length-adapted (u, v) grid of spacing ~h in 3-D, trimmed
// to the face, with signatures from the fundamental forms, grid links and
// cross-face links along shared edges.
#ifndef ISODEX_CORE_OCCT_SAMPLER_H_
#define ISODEX_CORE_OCCT_SAMPLER_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/occt/brep_model.h"
#include "core/sample_net.h"

namespace isodex {

struct SamplingOptions {
  // Net spacing h in mm. 0 (default) chooses h from the model's area so that
  // the net has about target_points points: h = sqrt(area / target_points).
  double spacing = 0.0;
  // Used only when spacing == 0. Default 30,000: dense enough to resolve
  // features of a few percent of the part, cheap enough to sample in well
  // under a second.
  int32_t target_points = 30000;
  // Size of the seeded uniform subset of non-umbilic points used for
  // pairing. Default 4,000.
  int32_t pairing_samples = 4000;
  uint64_t seed = 1;
  // A face whose grid would exceed this many cells gets a coarser grid (its
  // own spacing grows); protects against faces far larger than h^2 allows.
  int64_t max_cells_per_face = 4'000'000;
  // Cross-face links join border points at most this many h apart.
  double link_radius = 2.0;
  // Umbilic threshold relative to the curvature magnitude (see
  // SignatureOptions); the absolute floor is 1e-3 / diagonal.
  double relative_umbilic = 1e-3;
  // Also sample along every face boundary (SampleNet::boundary; OUR
  // extension, see core/occt/boundary_sampler.h). Default on.
  bool boundary = true;
};

struct SamplingStats {
  double grid_ms = 0.0;    // arc-length steps and trim polygons
  double eval_ms = 0.0;    // trimming, derivatives and signatures
  double link_ms = 0.0;    // net assembly and cross-face links
  int64_t cells = 0;       // grid cells evaluated (inside or not)
  int32_t failed_faces = 0;  // faces skipped because OpenCASCADE failed
  double boundary_ms = 0.0;  // boundary samples (SampleBoundaries)
  int32_t boundary_edges = 0;  // edge sides sampled
};

// Samples every face. Faces on which OpenCASCADE throws are skipped and
// counted in stats->failed_faces; the call fails (InvalidArgument) only when
// no face could be sampled.
absl::StatusOr<SampleNet> SampleModel(const BrepModel& model,
                                      const SamplingOptions& options,
                                      SamplingStats* stats = nullptr);

}  // namespace isodex

#endif  // ISODEX_CORE_OCCT_SAMPLER_H_
