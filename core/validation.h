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
#include "core/rigid_fit.h"  // FitRigidInClass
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
  // hence match_radius 1.0. The quadric is accurate to third order in that
  // offset, so an exact symmetry's deviations come out ~0 (a tangent-plane
  // test would see k h^2 / 4); distance_tolerance 0.5 admits approximate
  // copies (0.2% perturbations of a 40 mm patch are ~0.3 h), and the fit
  // tests below keep chance fits out.
  double match_radius = 1.0;
  double distance_tolerance = 0.5;
  double normal_tolerance_deg = 10.0;
  // Model p's surface exactly where its curvatures say it is a cylinder
  // (one principal curvature under 2% of the other), the quadric
  // elsewhere (SurfaceNear, core/growth.h). The quadric holds within a small fraction of the
  // radius of curvature; a pin of radius h/4 has net points a radius
  // apart and more, so on such faces no neighbour's quadric passes the
  // image and the face stays unmatched. Off for detection (its tables were
  // measured with the quadric); inter-model verification turns it on
  // (ModelMatchOptions::validation).
  bool exact_surfaces = false;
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
  // The final patch pair must fit tightly, RMS deviation at most
  // max_rms_fraction * distance_tolerance * h, or end where the surface
  // ends: at most max_deviation_bounded_fraction of the growth's rejected
  // (frontier) points missed the surface by a little (height beyond the
  // tolerance, or normal within twice its tolerance) rather than falling
  // off it or onto a surface turned away. Two similar pieces of surface
  // (points of equal curvature agree to second order around them) match
  // up to where their deviation reaches the tolerance all around, and fill
  // the band (RMS ~ half the tolerance); a true symmetry fits far inside it,
  // or, approximate, is bounded by the copies' borders.
  double max_rms_fraction = 0.25;
  double max_deviation_bounded_fraction = 0.25;
  // ValidateClustersWithin only: a symmetry needs at least this many votes
  // (of any cluster) per pairing point of patch A whose pair it maps (one
  // point in A, the other within seed_radius * h of its image). A true
  // symmetry maps most pairing points onto pairing partners (measured
  // 0.3-0.9 on exact and perturbed copies); a chance fit of two pieces of
  // surface that agree to second order around one point only those near
  // it (measured 0.01-0.18 on patches over 3% of the model). Fits with an
  // RMS deviation at most exact_rms_fraction * distance_tolerance * h are
  // exempt: on a surface of revolution (a torus, a bore) each point has a
  // whole circle of equal-signature partners, so any one of its many exact
  // symmetries gets few votes; chance fits do not come out that exact.
  double min_support_density = 0.2;
  double exact_rms_fraction = 0.02;
  // ValidateClustersWithin only: the members of a cluster that its
  // validated isometry does not explain (maps neither way within
  // seed_radius) are validated again, with the member whose transform
  // explains most of them as representative, when there are at least
  // max(min_remainder_votes, min_remainder_fraction * members) of them; at
  // most max_splits_per_cluster times per cluster. (Clusterings mix
  // symmetries: the 60, 120 and 180 degree rotations of a C_6 in one.)
  int32_t max_splits_per_cluster = 3;
  int32_t min_remainder_votes = 20;
  double min_remainder_fraction = 0.1;
  // ValidateClustersWithin only: the two patches together must fill at
  // least min_face_fill of the area of the faces they touch (area of the
  // union of both patches over the summed area of every face either
  // touches). A symmetry maps features, which a B-rep models as faces, onto
  // features: patches of true symmetries fill their faces (measured
  // 0.99-1.0 on the evaluation scenes: copies, patterns, mirror halves);
  // the local self-maps of smooth surfaces that agree to second order
  // around a point, and partial matches between unrelated pieces, cover a
  // small disc in the middle of a face (measured 0.01-0.10). 0 disables.
  double min_face_fill = 0.5;
  // ValidateClustersWithin only: a work budget, in surface tests (growth
  // visits and refinement matches) per net point. Once spent, the clusters
  // not yet validated (the smaller ones: they go largest first) are
  // skipped and merged groups are not grown again;
  // ValidationResult::budget_exhausted says so. It bounds the time on
  // parts made of many surfaces of revolution (a bearing: every ring
  // validates under dozens of rotations, each a growth over most of the
  // part). Deterministic (counted, not timed). Default 400 (about 12
  // million tests at 30,000 net points, a few seconds); 0: no budget.
  double max_tests_per_point = 400.0;
  // A patch pair is dropped when it has fewer points than this...
  int32_t min_patch_points = 12;
  // ... or when both patches are smaller than this fraction of the model's
  // area (ValidateClustersWithin only). Default 0.02: on the evaluation
  // scenes (isodex generate --family truth) every false positive left had
  // patches of 1-2% (free-form faces agree within tolerance over a few
  // percent around points of equal curvature); 0.01 keeps smaller
  // features at that price.
  double min_patch_area_fraction = 0.02;
  // Two isometries are the same (merge, identity test) when they move no
  // corner of the model's bounding box further apart than
  // merge_tolerance * diagonal (model units, relative to the diagonal). An
  // isometry this close to the identity is never reported.
  double merge_tolerance = 0.01;
  // Classification of refined transforms (as for the votes).
  ClassifyOptions classify;
};

// Point correspondences of a patch pair: net point a[k] of net A maps onto
// net point b[k] of net B, deviation[k] (model units) above or below b[k]'s
// osculating quadric. a holds distinct points, in growth order.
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
  // The final growth's rejected (frontier) points, and those of them that
  // missed the surface by a little (height beyond the tolerance, or normal
  // within twice its tolerance) rather than falling off it or onto a
  // surface turned away (see max_deviation_bounded_fraction).
  int64_t frontier = 0;
  int64_t frontier_by_deviation = 0;
};

// The largest distance between T1(x) and T2(x) over the 8 corners x of
// `box` (model units). 0 for an empty box.
double TransformDiscrepancy(const RigidTransform& t1, const RigidTransform& t2,
                            const Box3& box);

// Total area of the net (sum of its points' areas).
double NetArea(const SampleNet& net);

// FitRigidInClass (core/rigid_fit.h, included above) is the least-squares
// fit that keeps a refined isometry in its cluster's class.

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
// a new growth. Then, when the fit's class has a simpler neighbour (screw:
// rotation, or translation for an angle <= max_rotation_drift_deg;
// rotation by such an angle: translation; glide: reflection;
// rotoreflection: reflection, glide) whose FitRigidInClass onto the
// matches moves no accepted point by more than seed_radius * h and grows at
// least 98% as many points with an RMS at most 0.1 * distance_tolerance * h
// larger, the simpler one is taken: votes of
// a reflection come out glides and rotoreflections by a hair, and their
// clusters with them. The final pair is the growth under the last T.
//
// Returns nullopt when no seed maps within seed_radius, when fewer than
// max(3, min_patch_points) points are accepted, when the refined T is no
// longer the cluster's (max_rotation_drift_deg, min_support_fraction), when
// the patch neither fits tightly nor ends where the surface ends
// (max_rms_fraction, max_deviation_bounded_fraction), or when T is within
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
  // Candidates of higher priority are validated first (then, within a
  // priority, larger first). The clustered votes have 0; whole-part
  // hypotheses (core/face_hypotheses.h) more, so that the isometries they
  // validate are there for the clusters to join.
  int32_t priority = 0;
};

struct ValidationResult {
  // Ids 0..n-1 in this order: by coverage, largest first (ties: more
  // support first).
  std::vector<Symmetry> symmetries;
  // Per symmetry: its point correspondences in the net.
  std::vector<PatchCorrespondence> correspondences;
  // Per candidate cluster: the id of the symmetry its representative (or
  // its replacement) validated into (after merging, possibly shared), or
  // -1. Symmetries found in a cluster's remainder are not listed here.
  std::vector<int32_t> cluster_symmetry;
  // The work budget (ValidationOptions::max_tests_per_point) ran out.
  bool budget_exhausted = false;
};

// Intra-model validation of every candidate, highest priority first, then
// largest (most members) first: a candidate whose representative's
// transform (or its inverse)
// agrees within merge_tolerance with an isometry validated already joins
// it without a growth of its own; otherwise GrowPatchPair on (net, net) with
// the members as seeds, and the result joins a validated isometry its
// refined transform agrees with, if any. A representative that fails is
// replaced once by the member whose transform explains at least twice as
// many members; members the validated isometry does not explain are
// validated again (see max_splits_per_cluster). Each merged group is grown
// again from its first isometry with the union of its seeds (kept if it
// covers no less). Then a symmetry is dropped when its votes are too few
// for its patch (min_support_density; its `support` is that count of
// votes of any cluster), when its patches fill too little of the faces
// they touch (min_face_fill), when both patches are below
// min_patch_area_fraction of the net's area, or when they have fewer than
// min_patch_points points. `box` is the model's bounding box (its
// diagonal > 0), `reference` its centroid.
ValidationResult ValidateClustersWithin(
    const SampleNet& net, const std::vector<Vote>& votes,
    const std::vector<ClusterCandidate>& clusters, const Vec3& reference,
    const Box3& box, const ValidationOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_VALIDATION_H_
