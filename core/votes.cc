#include "core/votes.h"

#include <algorithm>
#include <cassert>
#include <cmath>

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
  std::vector<Vote> votes =
      VotesFromPairs(net, net, PairPointsWithin(net, net.pairing, options.pairing), reference,
                     diagonal, options);
  AddFlippedVotes(net, net.pairing, net, net.pairing, /*same_net=*/true, reference, diagonal,
                  options, &votes);
  return votes;
}

void AddFlippedVotes(const SampleNet& a, const std::vector<int32_t>& a_ids, const SampleNet& b,
                     const std::vector<int32_t>& b_ids, bool same_net, const Vec3& reference,
                     double diagonal, const VoteOptions& options, std::vector<Vote>* votes) {
  bool any = false;
  for (const std::vector<int32_t>* ids : {&a_ids, &b_ids})
    for (int32_t i : *ids) any = any || !(ids == &a_ids ? a : b).points[i].oriented;
  if (!any) return;
  const SampleNet flipped = FlippedNet(a);
  const std::vector<PointPair> pairs =
      PairFlippedPoints(a, flipped, a_ids, b, b_ids, same_net, options.pairing);
  std::vector<Vote> more = VotesFromPairs(flipped, b, pairs, reference, diagonal, options);
  votes->insert(votes->end(), more.begin(), more.end());
}

namespace {

// Coaxial within the exact-geometry tolerances of the B-rep reader.
bool Coaxial(const FaceInfo& a, const FaceInfo& b, double length) {
  if (std::abs(a.axis_direction.dot(b.axis_direction)) < std::cos(1e-3)) return false;
  return (b.axis_point - a.axis_point).cross(a.axis_direction).norm() <= length;
}

}  // namespace

bool IsContinuousSelfMap(const Vote& v, const SampleNet& net,
                         const std::vector<FaceInfo>& faces,
                         const ContinuousVoteOptions& options) {
  const SamplePoint& pa = net.points[v.a];
  const SamplePoint& pb = net.points[v.b];
  const int32_t n = static_cast<int32_t>(faces.size());
  if (pa.face < 0 || pb.face < 0 || pa.face >= n || pb.face >= n) return false;
  const FaceInfo& fa = faces[pa.face];
  const FaceInfo& fb = faces[pb.face];
  const Mat3& r = v.transform.rotation;
  const double cos_angle = std::cos(options.angle);
  const double h = net.spacing;
  if (fa.revolution_surface && fb.revolution_surface) {
    if (pa.face == pb.face || Coaxial(fa, fb, 0.1 * h)) {
      const Vec3 d = fa.axis_direction.normalized();
      const double along = (r * d).dot(d);
      if (std::abs(along) >= cos_angle) {
        const Vec3 mid = 0.5 * (pa.position + pb.position);
        const Vec3 p0 = fa.axis_point + (mid - fa.axis_point).dot(d) * d;
        const double radius = (pa.position - p0).norm();
        const Vec3 image = v.transform.Apply(p0);
        const double off = (image - fa.axis_point).cross(d).norm();
        if (off <= std::max(options.axis_spacings * h, options.axis_relative * radius)) {
          const bool normal_mirror =
              along < 0 && v.params.cls == IsometryClass::kReflection;
          if (!normal_mirror) return true;
        }
      }
    }
  }
  if (fa.extrusion_surface && fb.extrusion_surface &&
      std::abs(fa.extrusion_direction.dot(fb.extrusion_direction)) >= cos_angle) {
    const Vec3 d = fa.extrusion_direction.normalized();
    if ((r * d).dot(d) >= cos_angle &&
        std::abs(v.transform.translation.dot(d)) > options.slide_spacings * h)
      return true;
  }
  return false;
}

int32_t DropContinuousSelfMaps(const SampleNet& net,
                               const std::vector<FaceInfo>& faces,
                               std::vector<Vote>* votes,
                               const ContinuousVoteOptions& options) {
  const size_t before = votes->size();
  votes->erase(std::remove_if(votes->begin(), votes->end(),
                              [&](const Vote& v) {
                                return IsContinuousSelfMap(v, net, faces, options);
                              }),
               votes->end());
  return static_cast<int32_t>(before - votes->size());
}

std::vector<Vote> ComputeVotesBetween(const SampleNet& a, const SampleNet& b,
                                      const Vec3& reference, double diagonal,
                                      const VoteOptions& options) {
  std::vector<Vote> votes = VotesFromPairs(
      a, b, PairPointsBetween(a, a.pairing, b, b.pairing, options.pairing),
      reference, diagonal, options);
  AddFlippedVotes(a, a.pairing, b, b.pairing, /*same_net=*/false, reference, diagonal, options,
                  &votes);
  return votes;
}

}  // namespace isodex
