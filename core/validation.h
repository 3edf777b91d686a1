// Validation of clustered isometries by region growing over the sample net
// (method.md section 7; Dang, Mouysset, Morin 2013, section 7; the
// "patching" step of Mitra, Guibas, Pauly 2006). Pure computation over
// SampleNet.
//
// A cluster of votes stands for one isometry T. Starting from the cluster's
// seed pairs, a patch of net A grows breadth-first over the net links (grid
// links inside a face, cross links across face borders and seams): a point
// q is accepted when T(q) lies on the surface of net B with agreeing normal.
// The accepted points and their images are the two patches; T is refined by
// a least-squares fit to them (keeping the cluster's class) and the growth
// repeated with the refined T. Clusters whose refined isometries agree are
// merged; patches too small to matter are dropped.
#ifndef ISODEX_CORE_VALIDATION_H_
#define ISODEX_CORE_VALIDATION_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "core/detection.h"
#include "core/geometry.h"
#include "core/isometry.h"
#include "core/sample_net.h"
#include "core/votes.h"

namespace isodex {

// Lengths are in units of the net spacing h (the larger of the two nets'
// spacings) unless said otherwise.
struct ValidationOptions {
  // A point q of A is accepted when some net point p of B lies within
  // match_radius * h of T(q) such that, on p's osculating quadric (its
  // position, normal, principal frame and curvatures: the surface of B
  // near p to second order), T(q) is at most distance_tolerance * h above
  // or below the surface and R n_q is within normal_tolerance_deg of the
  // quadric's normal there; the nearest such p is q's match. A surface
  // point is at most ~0.71 h from the nearest point of a grid of step h,
  // hence match_radius 1.0; the quadric is accurate to third order in that
  // offset, so the tolerances can be tight (0.1 h, 10 degrees) where a
  // tangent-plane test would need ~0.5 h on curved faces.
  double match_radius = 1.0;
  double distance_tolerance = 0.5;
  double normal_tolerance_deg = 10.0;
  // At most this many seed pairs start a growth (seeds whose point is
  // already inside the patch are skipped without counting). Seeds are taken
  // in order of how well T maps them (|T(pa) - pb|).
  int32_t max_seeds = 30;
  // A seed pair is used only when |T(pa) - pb| <= seed_radius * h; a vote
  // counts as support when it maps that well under the refined T.
  double seed_radius = 2.0;
  // Growth rounds: grow, refine, grow again with the refined T, ... until
  // the patch stops growing and T stops moving (see GrowPatchPair) or this
  // many refinements ran.
  int32_t growth_rounds = 4;
  // Iterations of the least-squares refinement per round (see
  // GrowPatchPair), and the most points they fit (evenly spread over the
  // patch; bounds the cost on big nets).
  int32_t refine_iterations = 8;
  int32_t max_refine_points = 2000;
  // The refined T must still be the cluster's isometry, not another one
  // that the growth slid to: its rotation may differ from the cluster's T
  // by at most max_rotation_drift_deg, and at least min_support_fraction of
  // the seeds that T maps within seed_radius must still map that well.
  // (A representative vote is typically 1-3 degrees off: frames at points
  // that are not exact images.)
  double max_rotation_drift_deg = 5.0;
  double min_support_fraction = 0.25;
  // The final patch pair must fit well inside the acceptance band: its RMS
  // deviation at most max_rms_fraction * distance_tolerance * h. A true
  // symmetry's deviations are far below the tolerance except along the
  // patch border; a chance fit of two similar-looking pieces of surface
  // (two points of similar curvature agree to second order around them)
  // fills the band, RMS about half the tolerance.
  double max_rms_fraction = 0.25;
  double max_deviation_bounded_fraction = 0.25;
  // A patch pair is dropped when it has fewer points than this...
  int32_t min_patch_points = 12;
  // ... or when both patches are smaller than this fraction of the model's
  // area (ValidateClustersWithin only).
  double min_patch_area_fraction = 0.01;
  // Two isometries are the same (merge, identity test) when they move no
  // corner of the model's bounding box further apart than
  // merge_tolerance * diagonal (model units, relative to the diagonal). An
  // isometry this close to the identity is never reported.
  double merge_tolerance = 0.01;
  // Classification of refined transforms (as for the votes).
  ClassifyOptions classify;
};

// Point correspondences of a patch pair: net point a[k] of net A maps onto
// net point b[k] of net B, at distance deviation[k] (model units) from b[k]'s
// tangent plane. a holds distinct points, in growth order.
struct PatchCorrespondence {
  std::vector<int32_t> a, b;
  std::vector<double> deviation;
};

// A validated patch pair: `transform` maps the points matches.a onto (the
// surface near) matches.b.
struct GrownPatchPair {
  RigidTransform transform;  // refined, kept in the cluster's class
  IsometryParams params;     // ClassifyIsometry(transform)
  PatchCorrespondence matches;
  double rms = 0.0;     // RMS of matches.deviation, model units
  int32_t support = 0;  // seed votes that T maps within seed_radius * h
};

// The largest distance between T1(x) and T2(x) over the 8 corners x of
// `box` (model units). 0 for an empty box.
double TransformDiscrepancy(const RigidTransform& t1, const RigidTransform& t2,
                            const Box3& box);

// Total area of the net (sum of its points' areas).
double NetArea(const SampleNet& net);

// Least-squares rigid fit of dst ~ T(src) in class `cls` (the cluster's),
// so that a refined reflection stays a reflection rather than becoming a
// glide or rotoreflection by a hair:
//   translation: R = I, t = mean(dst - src) (exact least squares);
//   reflection:  the least-squares mirror, in closed form: with
//                u = src - dst and w = (src + dst) / 2, the cost is
//                sum |u|^2 - (m.u)^2 + 4 (m.w - d)^2, so m is the least
//                eigenvector of 4 Cov(w) - sum u u^T and d = mean(m.w);
//   rotation:    FitRigid, and when that is a screw its shift along the
//                axis dropped (the least-squares t for the fitted R);
//   other classes: FitRigid (det R = -1 for indirect ones), whatever class
//                it lands in (a screw cluster's fit may come out a rotation).
// src and dst have equal sizes (>= 3 for a unique answer; empty gives the
// identity).
RigidTransform FitRigidInClass(const std::vector<Vec3>& src,
                               const std::vector<Vec3>& dst, IsometryClass cls,
                               const Vec3& reference, double diagonal,
                               const ClassifyOptions& options = {});

// Grows the patch pair of one cluster: isometry `t` of class `cls` from net
// `a` to net `b` (the same object for intra-model symmetry), `seeds` the
// cluster's votes (a, b indices into nets a and b; for a == b a vote whose
// pair T maps better the other way round is used swapped). `reference` and
// `diagonal` (> 0) are the model centroid and bounding-box diagonal.
//
// Per round: every unused seed in order starts a breadth-first growth over
// the net links of A, accepting points by the test of ValidationOptions (a
// rejected point stays rejected: the test depends on T only, so the patch
// is the union of the connected accepted regions that contain a seed). When
// T is an involution (T o T ~ identity, e.g. a reflection or a half-turn)
// and a == b, a seed whose pair is already covered the other way round is
// skipped, so that the two mirror halves end up on the two sides. Then T is
// refined (point-to-surface least squares, ICP): Gauss-Newton steps on the
// heights of the accepted points' images (at most max_refine_points of
// them, evenly spread) above their matches' osculating quadrics, matched
// again on each step, each step brought back into `cls` by
// FitRigidInClass; stopped when converged (no point moves by 1e-6 h) or
// not converging. Rounds repeat while the patch grows (by more than 1%) or
// T moves (by more than 0.01 h on A's bounding box), at most growth_rounds
// times; a refinement that moves T by no more than 1e-6 h ends them without
// a new growth. The final pair is the growth under the last T.
//
// Returns nullopt when no seed maps within seed_radius, when fewer than
// max(3, min_patch_points) points are accepted, when the refined T is no
// longer the cluster's (max_rotation_drift_deg, min_support_fraction), when
// the patch fits loosely (max_rms_fraction), or when T is within
// merge_tolerance of the identity (on A's bounding box).
std::optional<GrownPatchPair> GrowPatchPair(const SampleNet& a,
                                            const SampleNet& b,
                                            const RigidTransform& t,
                                            IsometryClass cls,
                                            const std::vector<Vote>& seeds,
                                            const Vec3& reference,
                                            double diagonal,
                                            const ValidationOptions& options =
                                                {});

// The Symmetry of a grown pair (id 0): patch_a from matches.a, patch_b from
// the distinct matches.b (sorted faces, summed point areas, point counts),
// support, rms and transform/params copied. Coverage: when a and b are the
// same object, the area of the union of the two point sets divided by
// `model_area`; otherwise patch_a.area / model_area (the coverage of A).
Symmetry SymmetryFromPatchPair(const SampleNet& a, const SampleNet& b,
                               const GrownPatchPair& pair, double model_area);

// One cluster of votes to validate: indices into a votes vector.
struct ClusterCandidate {
  int32_t representative = -1;   // its transform and class are the cluster's
  std::vector<int32_t> members;  // the seed votes (usually includes it)
};

struct ValidationResult {
  // Ids 0..n-1 in this order: by coverage, largest first (ties: more
  // support first).
  std::vector<Symmetry> symmetries;
  // Per symmetry: its point correspondences in the net.
  std::vector<PatchCorrespondence> correspondences;
  // Per candidate cluster: the id of the symmetry it validated into (after
  // merging, possibly shared), or -1.
  std::vector<int32_t> cluster_symmetry;
};

// Intra-model validation of every candidate, largest (most members)
// first: a candidate whose representative's transform (or its inverse)
// agrees within merge_tolerance with an isometry validated already joins
// it without a growth of its own; otherwise GrowPatchPair on (net, net),
// and the result joins a validated isometry its refined transform agrees
// with, if any. Each merged group is grown again from its first isometry
// with the union of its clusters' seeds (kept if it covers no less). Then
// pairs whose patches are both below min_patch_area_fraction of the net's
// area (or have fewer than min_patch_points points) are dropped. `box` is
// the model's bounding box (its diagonal > 0), `reference` its centroid.
ValidationResult ValidateClustersWithin(
    const SampleNet& net, const std::vector<Vote>& votes,
    const std::vector<ClusterCandidate>& clusters, const Vec3& reference,
    const Box3& box, const ValidationOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_VALIDATION_H_
