// Isometry votes from oriented point pairs (method.md sections 3-4; Dang,
// Mouysset, Morin 2013, sections 4.4 and 5): pairing, frame orientation and
// classification chained. Pure computation over SampleNet.
#ifndef ISODEX_CORE_VOTES_H_
#define ISODEX_CORE_VOTES_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/orientation.h"
#include "core/pairing.h"
#include "core/sample_net.h"

namespace isodex {

struct VoteOptions {
  PairingOptions pairing;
  OrientationOptions orientation;
  // Votes are noisy: a partner is a net point near the true image, not the
  // image itself, so frames differ by up to a few degrees and shifts by a
  // fraction of h. Default: angles under 0.05 rad (2.9 degrees) are zero,
  // shifts under 1% of the diagonal are zero.
  ClassifyOptions classify = {0.05, 0.01};
};

// One pair's isometry: T maps point a (of the first net) onto point b (of
// the second) and its oriented frame onto b's: R = Fb Fa^T with frames as
// columns F = [n, t1, t2] (b's directions signed by the orientation),
// t = pb - R pa.
struct Vote {
  int32_t a = -1;
  int32_t b = -1;
  RigidTransform transform;
  IsometryParams params;  // ClassifyIsometry(transform, reference, diagonal)
  // (pa + pb) / 2: the M of the indirect distance (IsometryDistance).
  Vec3 midpoint = Vec3::Zero();
  double orientation_residual = 0.0;   // FrameOrientation::residual
  double orientation_ambiguity = 1.0;  // FrameOrientation::ambiguity
};

// The isometry taking point `pa` with frame columns [n, t1, t2] onto `pb`
// with frame [n, s1 t1, s2 t2].
RigidTransform PairTransform(const SamplePoint& pa, const SamplePoint& pb,
                             int s1, int s2);

// Votes for given pairs (pair.a in `a`, pair.b in `b`), in pair order.
// Votes whose class is kIdentity are dropped. `reference` (the model
// centroid) and `diagonal` (> 0, the model's bounding-box diagonal) are
// passed to ClassifyIsometry.
std::vector<Vote> VotesFromPairs(const SampleNet& a, const SampleNet& b,
                                 const std::vector<PointPair>& pairs,
                                 const Vec3& reference, double diagonal,
                                 const VoteOptions& options = {});

// Intra-model votes: PairPointsWithin(net, net.pairing) then
// VotesFromPairs. Empty (not an error) when the net has fewer than two
// non-umbilic pairing points.
std::vector<Vote> ComputeVotesWithin(const SampleNet& net,
                                     const Vec3& reference, double diagonal,
                                     const VoteOptions& options = {});

// Inter-model votes, isometries from net `a` to net `b`:
// PairPointsBetween(a, a.pairing, b, b.pairing) then VotesFromPairs.
std::vector<Vote> ComputeVotesBetween(const SampleNet& a, const SampleNet& b,
                                      const Vec3& reference, double diagonal,
                                      const VoteOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_VOTES_H_
