// Isometry votes from oriented point pairs (method.md sections 3-4; Dang,
// Mouysset, Morin 2013, sections 4.4 and 5): pairing, frame orientation and
// classification chained. Pure computation over SampleNet.
#ifndef ISODEX_CORE_VOTES_H_
#define ISODEX_CORE_VOTES_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/model_info.h"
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
// Also the votes of pairs with an unoriented point whose signatures
// match with one point turned over (AddFlippedVotes).
std::vector<Vote> ComputeVotesWithin(const SampleNet& net,
                                     const Vec3& reference, double diagonal,
                                     const VoteOptions& options = {});

// Appends the votes of PairFlippedPoints(a, FlippedNet(a), a_ids, b, b_ids,
// same_net): each the isometry taking a's point, turned over (normal -n,
// frame (t2, t1)), onto b's. Nothing when every point of a_ids and b_ids
// is oriented. Vote::a / Vote::b index a and b as usual.
void AddFlippedVotes(const SampleNet& a, const std::vector<int32_t>& a_ids, const SampleNet& b,
                     const std::vector<int32_t>& b_ids, bool same_net, const Vec3& reference,
                     double diagonal, const VoteOptions& options, std::vector<Vote>* votes);

// Which votes are self-maps of a continuous family (issue 9; our
// extension, docs/method.md section 10). A surface of revolution or an
// extrusion maps onto itself under a continuum of rotations or
// translations, so its point pairs vote all along that continuum: lines,
// not clusters, that take the clustering's and validation's budget from
// the discrete symmetries.
struct ContinuousVoteOptions {
  // A direction is mapped onto itself (R d = +-d) within this angle.
  // Default 0.1 rad: votes' frames are a few degrees off.
  double angle = 0.1;
  // The axis line is mapped onto itself when T moves its point nearest
  // the vote (at distance r from the axis) at most
  // max(axis_spacings * h, axis_relative * r) away from it.
  double axis_spacings = 2.0;
  double axis_relative = 0.15;
  // A slide along an extrusion direction of more than slide_spacings * h
  // is continuous.
  double slide_spacings = 0.6;
};

// True when the vote `v` (points v.a, v.b of `net`) is a continuous
// self-map, given the faces' invariance (FaceInfo, indexed by
// SamplePoint::face; points of faces out of range are never dropped):
// - both points lie on surfaces of revolution about one axis line L, T
//   maps L onto itself, and T is not a reflection in a plane normal to L
//   (rotations about L, screws and translations along it, mirrors through
//   it and the half-turns and rotoreflections that reverse it all come in
//   continua; the mirror normal to L is the only discrete one);
// - or both lie on surfaces invariant under translation along one
//   direction d (cylinders, extrusions), R d = d, and T slides along d by
//   more than slide_spacings * h (the discrete part of such a map, a
//   rotation about an axis along d, a translation normal to d, a mirror
//   through d, is kept when it does not slide).
bool IsContinuousSelfMap(const Vote& v, const SampleNet& net,
                         const std::vector<FaceInfo>& faces,
                         const ContinuousVoteOptions& options = {});

// Removes the votes IsContinuousSelfMap flags (order kept); returns how
// many were removed.
int32_t DropContinuousSelfMaps(const SampleNet& net,
                               const std::vector<FaceInfo>& faces,
                               std::vector<Vote>* votes,
                               const ContinuousVoteOptions& options = {});

// Inter-model votes, isometries from net `a` to net `b`:
// PairPointsBetween(a, a.pairing, b, b.pairing) then VotesFromPairs.
std::vector<Vote> ComputeVotesBetween(const SampleNet& a, const SampleNet& b,
                                      const Vec3& reference, double diagonal,
                                      const VoteOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_VOTES_H_
