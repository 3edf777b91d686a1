// Orientation of the principal frames of a point pair (method.md section 3;
// Dang, Mouysset, Morin 2013, section 4.4). Pure computation over SampleNet.
//
// The signs of t1 and t2 follow the parameterisation, not the geometry. With
// the frame (n_i, t1_i, t2_i) of the first point fixed, the second point's
// frame can be (n_j, s1 t1_j, s2 t2_j) for four sign pairs (s1, s2); the
// pair's isometry is direct when s1 == s2 and indirect otherwise. Normals
// are outward on both sides and are never flipped.
//
// Second-order surface shape (the osculating quadric) is symmetric under all
// four sign flips, so every method has to look at third-order variation
// over a neighbourhood of a few net spacings.
#ifndef ISODEX_CORE_ORIENTATION_H_
#define ISODEX_CORE_ORIENTATION_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/pairing.h"
#include "core/sample_net.h"

namespace isodex {

// Persistent values (options may be stored): do not renumber.
enum class OrientationMethod : int {
  // Maps the first point's neighbourhood into the second point's candidate
  // frame and measures its distance to the surface there; the surface
  // around a point is its least-squares cubic height function over its own
  // neighbourhood (a nearest-point tangent plane is off by O(k h^2), the
  // order of the third-order signal). Symmetrised: the second
  // neighbourhood is measured against the first surface too.
  kGeometric = 0,
  // The paper's method: the curvatures (k1, k2) of the neighbours, ordered
  // by angle around the point in its tangent plane, one ring per hop
  // distance, resampled at fixed angles; the candidate whose rings best
  // match the first point's (sum of squared differences) wins.
  kCurvatureRing = 1,
  // Both: each method's four mismatches as shares of their sum, multiplied
  // per candidate. Neighbour curvatures carry the third-order shape at
  // first order in the distance (strong where the odd part of the shape is
  // weak); the one-hop height comparison is the least disturbed when the
  // second point is a few spacings off the true image.
  kCombined = 2,
};

struct OrientationOptions {
  // Default kCombined. Measured rates of correct choices (bench_pairing:
  // three free-form patches, six copies each in all classes with reversed
  // or swapped parameterisations): on exact image pairs every method
  // scores 1.000; with the copies resampled (half-step shift, 0.8x steps)
  // ring 0.994-1.000, geometric 0.984-1.000, combined 0.995-1.000; on the
  // pairs the pairing proposes within 1.5 (3) spacings of the true image
  // ring >= 0.965 (0.83), geometric >= 0.93 (0.75), combined >= 0.979
  // (0.85). On the OCCT truth scenes (votes_truth_test's pairs, within one
  // spacing of the image): geometric 0.971, ring 0.980, combined 0.979.
  OrientationMethod method = OrientationMethod::kCombined;
  // Neighbourhood sizes, in link hops (grid and cross-face links, breadth
  // first; a hop is about one net spacing, 3 hops a 7 x 7 grid patch).
  // kGeometric and the geometric part of kCombined; <= 0 (default) means 1
  // within kCombined (the minimum-norm cubic through the 3 x 3 stencil: in
  // the product it is the part least disturbed by pairs a few spacings off
  // the true image) and 3 for kGeometric alone (alone, 1 hop is the
  // weakest: 0.956 against 0.971 on the OCCT truth scenes).
  int32_t geometric_hops = 0;
  // kCurvatureRing and the ring part of kCombined. Default 3: one hop is
  // the least robust, beyond 3 the rates barely move and the cost grows
  // with hops^2.
  int32_t ring_hops = 3;
  // Neighbours whose normal makes a larger angle with the centre's normal
  // (dot product below this) are left out: across a sharp edge the
  // neighbour belongs to another surface.
  double min_normal_dot = 0.5;
  // Ring samples per ring, at angles 2 pi k / ring_samples from t1. Even,
  // >= 4.
  int32_t ring_samples = 16;
};

// The chosen signs for the second point's principal directions.
struct FrameOrientation {
  int s1 = 1;
  int s2 = 1;
  // Mismatch of the chosen candidate. kGeometric and kCombined: RMS
  // distance (model units) between the neighbourhoods mapped onto each
  // other's surface; kCurvatureRing: RMS curvature difference
  // (1 / model units).
  double residual = 0.0;
  // Best score / second-best score, in [0, 1]: near 0 a clear choice, near
  // 1 no evidence (locally symmetric surface, no neighbours).
  double ambiguity = 1.0;
};

// Frame as columns [n, s1 t1, s2 t2] (s1, s2 in {+1, -1}).
Mat3 OrientedFrame(const SamplePoint& p, int s1 = 1, int s2 = 1);

// Orients every pair (a-point pair.a, b-point pair.b); result i belongs to
// pairs[i]. Per-point neighbourhood descriptors are computed once and
// shared by all pairs of that point (and by both sides when `a` and `b` are
// the same object). Ids out of range are a programmer error (asserted).
std::vector<FrameOrientation> OrientPairs(const SampleNet& a,
                                          const SampleNet& b,
                                          const std::vector<PointPair>& pairs,
                                          const OrientationOptions& options =
                                              {});

// One pair: OrientPairs for {i, j}.
FrameOrientation OrientPair(const SampleNet& a, int32_t i, const SampleNet& b,
                            int32_t j, const OrientationOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_ORIENTATION_H_
