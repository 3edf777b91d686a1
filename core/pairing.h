// Pairing of sample points with matching curvature signatures (method.md
// section 3; Dang, Mouysset, Morin 2013, section 4.4). Pure computation.
//
// Two points pair when both principal curvatures agree within a tolerance
// relative to the curvature magnitude. Umbilic points never pair (they have
// no principal frame). The same code pairs points of one net (intra-model
// symmetry) and points of two nets (inter-model similarity, method.md
// section 9).
#ifndef ISODEX_CORE_PAIRING_H_
#define ISODEX_CORE_PAIRING_H_

#include <cstdint>
#include <vector>

#include "core/sample_net.h"

namespace isodex {

struct PairingOptions {
  // Points p, q match when
  //   |k1p - k1q| <= relative_tolerance * max(|k1p|, |k1q|, curvature_floor)
  // and the same holds for k2. In (0, 1). Default 0.05: tighter loses pairs
  // of sampled free-form surfaces, looser floods the votes with noise.
  double relative_tolerance = 0.05;
  // Each query point keeps at most this many partners, the nearest in
  // signature (ties broken pseudo-randomly but deterministically, so that
  // a face of constant curvature, e.g. a cylinder, gets partners spread
  // over it). Bounds the work and the number of votes: near-linear.
  int32_t max_partners_per_point = 20;
  // Curvature magnitude below which a surface counts as about flat
  // (1 / model units): the tolerance never gets smaller than
  // relative_tolerance * curvature_floor. <= 0 means 1 / D, D the largest
  // bounding-box diagonal of the nets being paired.
  double curvature_floor = 0.0;
  // Within one net only: pairs of points closer than
  // min_separation * net.spacing are dropped (coincident points on shared
  // edges and seams would cast identity-like votes). Default 0.25.
  double min_separation = 0.25;
};

// A pair of point indices: `a` into the first net, `b` into the second (the
// same net for PairPointsWithin).
struct PointPair {
  int32_t a = -1;
  int32_t b = -1;
  bool operator==(const PointPair& o) const { return a == o.a && b == o.b; }
  bool operator<(const PointPair& o) const {
    return a != o.a ? a < o.a : b < o.b;
  }
};

// True when p and q match under the criterion of PairingOptions (umbilic
// flags are not looked at). `curvature_floor` must be > 0.
bool SignaturesMatch(const SamplePoint& p, const SamplePoint& q,
                     double relative_tolerance, double curvature_floor);

// Pairs points of one net. `ids` are the candidate points (usually
// net.pairing); umbilic ids and duplicates are ignored, ids out of range
// are a programmer error (asserted). Each id queries its
// max_partners_per_point nearest matching ids; the union of these pairs is
// returned with a < b, each unordered pair once, sorted: at most
// ids.size() * max_partners_per_point pairs, and a point never pairs with
// itself. Pairs on one face are allowed (a face can be symmetric in itself).
// Deterministic. Empty when fewer than two non-umbilic ids.
std::vector<PointPair> PairPointsWithin(const SampleNet& net,
                                        const std::vector<int32_t>& ids,
                                        const PairingOptions& options = {});

// Orientation independence (ours, issue 14; method.md, "Orientation"). A
// point whose normal's sign is arbitrary (SamplePoint::oriented false)
// has the signature (k1, k2) one way and (-k2, -k1) the other: the normal
// -n, the frame (-n, t2, t1). FlippedNet is the net with every point
// turned so (links and pairing unchanged).
SampleNet FlippedNet(const SampleNet& net);

// The pairs (a, b), a of `a_ids`, b of `b_ids`, whose signatures match
// with a turned over (a_flipped = FlippedNet(a)) and of which at least one
// point is unoriented; empty when none of the points is. With `same_net`
// (a and b one net, a_flipped its flip): a point never pairs with itself,
// pairs closer than min_separation h are dropped, and each unordered pair
// is kept once, as (min, max) (its vote from the lower id's flipped frame
// is the inverse of the other's). Sorted, deterministic.
std::vector<PointPair> PairFlippedPoints(const SampleNet& a, const SampleNet& a_flipped,
                                         const std::vector<int32_t>& a_ids,
                                         const SampleNet& b,
                                         const std::vector<int32_t>& b_ids, bool same_net,
                                         const PairingOptions& options = {});

// Pairs points of net `a` (ids a_ids) with points of net `b` (ids b_ids):
// each non-umbilic a-point gets up to max_partners_per_point matching
// non-umbilic b-points, nearest in signature first. Sorted by (a, b),
// deterministic; at most a_ids.size() * max_partners_per_point pairs.
// Passing the same net twice pairs it with itself in both directions,
// including a point with itself: use PairPointsWithin for that case.
std::vector<PointPair> PairPointsBetween(const SampleNet& a,
                                         const std::vector<int32_t>& a_ids,
                                         const SampleNet& b,
                                         const std::vector<int32_t>& b_ids,
                                         const PairingOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_PAIRING_H_
