#include "core/votes.h"

#include <cassert>

namespace isodex {

RigidTransform PairTransform(const SamplePoint& pa, const SamplePoint& pb,
                             int s1, int s2) {
  RigidTransform t;
  t.rotation = OrientedFrame(pb, s1, s2) * OrientedFrame(pa).transpose();
  t.translation = pb.position - t.rotation * pa.position;
  return t;
}

std::vector<Vote> VotesFromPairs(const SampleNet& a, const SampleNet& b,
                                 const std::vector<PointPair>& pairs,
                                 const Vec3& reference, double diagonal,
                                 const VoteOptions& options) {
  assert(diagonal > 0.0);
  const std::vector<FrameOrientation> orientations =
      OrientPairs(a, b, pairs, options.orientation);
  std::vector<Vote> votes;
  votes.reserve(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    const SamplePoint& pa = a.points[pairs[k].a];
    const SamplePoint& pb = b.points[pairs[k].b];
    const FrameOrientation& o = orientations[k];
    Vote v;
    v.a = pairs[k].a;
    v.b = pairs[k].b;
    v.transform = PairTransform(pa, pb, o.s1, o.s2);
    v.params =
        ClassifyIsometry(v.transform, reference, diagonal, options.classify);
    if (v.params.cls == IsometryClass::kIdentity) continue;
    v.midpoint = 0.5 * (pa.position + pb.position);
    v.orientation_residual = o.residual;
    v.orientation_ambiguity = o.ambiguity;
    votes.push_back(v);
  }
  return votes;
}

std::vector<Vote> ComputeVotesWithin(const SampleNet& net,
                                     const Vec3& reference, double diagonal,
                                     const VoteOptions& options) {
  return VotesFromPairs(net, net,
                        PairPointsWithin(net, net.pairing, options.pairing),
                        reference, diagonal, options);
}

std::vector<Vote> ComputeVotesBetween(const SampleNet& a, const SampleNet& b,
                                      const Vec3& reference, double diagonal,
                                      const VoteOptions& options) {
  return VotesFromPairs(
      a, b, PairPointsBetween(a, a.pairing, b, b.pairing, options.pairing),
      reference, diagonal, options);
}

}  // namespace isodex
