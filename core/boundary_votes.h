// Isometry votes from pairs of boundary samples (OUR extension, not the
// paper's: method.md "Boundary votes"). Planar and spherical faces give the
// paper's pairing no point (they are umbilic); their edges do: two boundary
// samples with equal signature (edge curvature, dihedral angle, distance to
// the nearer edge end and edge length) define the isometry that maps one's
// frame (inward, normal, tangent) onto the other's. Pure computation over
// SampleNet.
#ifndef ISODEX_CORE_BOUNDARY_VOTES_H_
#define ISODEX_CORE_BOUNDARY_VOTES_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/sample_net.h"
#include "core/votes.h"

namespace isodex {

struct BoundaryVoteOptions {
  // Only samples of faces without a non-umbilic net point vote (planes,
  // spheres): the other faces vote through the paper's pairing already.
  bool umbilic_faces_only = true;
  // Two samples pair when their signatures agree within these tolerances:
  // curvatures (geodesic and normal) within curvature_tolerance times the
  // larger magnitude plus curvature_floor / h; dihedral angles within
  // dihedral_tolerance (radians); distances to the nearer end within
  // end_tolerance * h; edge lengths within length_tolerance * h plus
  // relative_length_tolerance of the length. Closed edges (circles: no
  // ends) never pair: every point of a circle matches every point of an
  // equal circle, which would smear the votes along the circle.
  double curvature_tolerance = 0.05;
  double curvature_floor = 0.01;
  double dihedral_tolerance = 0.05;
  double end_tolerance = 0.5;
  double length_tolerance = 1.0;
  double relative_length_tolerance = 0.01;
  // At most this many samples take part (a seeded uniform subset), and at
  // most max_partners partners per sample (a seeded subset of its matches).
  // Defaults 1,000 and 8 (at most 8,000 votes, about twice that with the
  // middle-of-edge doubles): on the generated mechanical parts 3,000 and 64
  // found no more symmetries but took 2-4 times as long to detect (a
  // 611-face pocket plate: 22.7 s against 6.3 s, measured on the loaded
  // 2-core machine), the extra votes only adding partial symmetries.
  int32_t max_samples = 1000;
  int32_t max_partners = 8;
  uint64_t seed = 1;
  // As VoteOptions::classify.
  ClassifyOptions classify = {0.05, 0.01};
};

// The isometry mapping sample a's frame [inward, normal, tangent] onto b's
// with b's tangent multiplied by `tangent_sign` (+1 or -1).
RigidTransform BoundaryPairTransform(const BoundarySample& a,
                                     const BoundarySample& b, int tangent_sign);

// Intra-model boundary votes. Each unordered pair of matching samples gives
// one vote: the tangents point away from the nearer edge ends, so the frames
// fix the isometry (direct or indirect as the frames' handedness says); a
// pair of samples both within end_tolerance of their edges' middles gives a
// second vote with b's tangent reversed. Vote::a is a's host, Vote::b the
// net point nearest T(host of a) (b's host when none is within 2 h);
// midpoint is that of the two samples. Identity votes are dropped. Empty
// when the net has no boundary samples. `reference`, `diagonal` (> 0) as
// for ClassifyIsometry.
std::vector<Vote> ComputeBoundaryVotes(const SampleNet& net,
                                       const Vec3& reference, double diagonal,
                                       const BoundaryVoteOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_BOUNDARY_VOTES_H_
