// Samples along face boundaries (OUR extension of the method, not the
// paper's: method.md "Boundary samples"). Planar and spherical faces have no
// principal frame, but their edges have one: edge tangent, face normal and
// the inward direction, with the edge's curvature and the dihedral angle to
// the neighbouring face as signature.
#ifndef ISODEX_CORE_OCCT_BOUNDARY_SAMPLER_H_
#define ISODEX_CORE_OCCT_BOUNDARY_SAMPLER_H_

#include <vector>

#include "core/occt/brep_model.h"
#include "core/sample_net.h"

namespace isodex {

struct BoundaryStats {
  int32_t edges = 0;         // edge sides sampled (an edge of two faces: 2)
  int32_t failed_edges = 0;  // edge sides skipped because OpenCASCADE failed
};

// Samples every edge of every face at arc-length spacing ~`spacing` (at
// least one sample per edge; sample k of n at arc length (k + 1/2) L / n),
// on that face's side: see BoundarySample. Seam edges (the face on both
// sides) and degenerate edges are skipped. `net` is the model's assembled
// net: each sample's host is the nearest net point of its face (-1 when the
// face has none). Samples come face by face, in face order. Never fails:
// edges on which OpenCASCADE throws are skipped and counted.
std::vector<BoundarySample> SampleBoundaries(const BrepModel& model,
                                             const SampleNet& net,
                                             double spacing,
                                             BoundaryStats* stats = nullptr);

}  // namespace isodex

#endif  // ISODEX_CORE_OCCT_BOUNDARY_SAMPLER_H_
