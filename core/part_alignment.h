// Whole-part alignment of two sampled parts without votes (ours, issue 14;
// method.md section 9): the rigid maps of one part's inertia frame onto
// the other's, ranked by how much of the first they put on the second.
//
// Pairing needs points of distinct principal curvatures, and many real
// parts have none: an electronic package of planes, or B-spline faces that
// are flat. Their copies are still one map of inertia frames away, up to
// the ambiguity of the frames:
//   - each axis has two signs (8 maps: 4 direct, 4 indirect);
//   - when two principal moments are equal (a square package, a round
//     part), the axes in their plane are any pair: the maps are also
//     rotated about the third axis, in steps of angle_step_deg;
//   - when all three are equal (a cube, a sphere-like part), the maps are
//     a fixed near-uniform set of rotations.
// Each map is scored on an even subset of the first part's points (the
// fraction whose image has a point of the second within score_radius h,
// normals agreeing), the best few refined by point-to-plane ICP and scored
// again. Pure computation over SampleNet.
#ifndef ISODEX_CORE_PART_ALIGNMENT_H_
#define ISODEX_CORE_PART_ALIGNMENT_H_

#include <cstdint>
#include <vector>

#include "core/isometry.h"
#include "core/point_grid.h"
#include "core/sample_net.h"

namespace isodex {

// Area-weighted centroid, principal axes (columns, by increasing moment)
// and moments (eigenvalues of the area-weighted covariance) of a net.
struct InertiaFrame {
  Vec3 centroid = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
  Vec3 moments = Vec3::Zero();
};
InertiaFrame InertiaOf(const SampleNet& net);

struct AlignmentOptions {
  // Two moments are equal when they differ by at most this fraction of
  // the largest (second moments of sampled copies agree to ~1e-3; a
  // 1.6 x 1.6 mm package with an index mark differs by ~1e-2).
  double degenerate_gap = 0.05;
  // Rotation step about the distinct axis of a degenerate frame. 5 degrees
  // put every point of a part within 0.022 diagonals of its image, about
  // one spacing of a verification net: the ICP below starts in range.
  double angle_step_deg = 5.0;
  // Points of the first part scored per map, and the match test: a point
  // of the second within score_radius * h of the image, normals within
  // normal_tolerance_deg.
  int32_t score_points = 200;
  double score_radius = 2.0;
  double normal_tolerance_deg = 20.0;
  // Maps refined by ICP per handedness (the best scored), and returned per
  // handedness (the best refined, none within 2 h of another).
  int32_t refine_per_hand = 6;
  int32_t keep_per_hand = 2;
};

struct ScoredAlignment {
  RigidTransform transform;  // first part -> second
  double score = 0.0;        // fraction of scored points matched, [0, 1]
};

// The inertia-frame maps of `a` onto `b` (see the file comment), before
// scoring: direct ones first, then indirect ones.
std::vector<RigidTransform> AlignmentCandidates(const SampleNet& a, const SampleNet& b,
                                                const AlignmentOptions& options = {});

// The fraction of an even subset of a's points (at most options.score_points)
// that `t` maps within options.score_radius * h of a point of b (indexed by
// b_grid over b's positions) whose normal agrees.
double AlignmentScore(const SampleNet& a, const SampleNet& b, const PointGrid& b_grid,
                      const RigidTransform& t, double h, const AlignmentOptions& options = {});

// Point-to-plane ICP of `t` (a -> b) over an even subset of a's points (at
// most 2,000), each paired with b's nearest point within 2 h (then 1 h)
// whose normal agrees within 30 degrees; the update is composed after t,
// so its handedness stays. A few Gauss-Newton steps; t itself when fewer
// than 6 points pair.
RigidTransform RefineByIcp(const SampleNet& a, const SampleNet& b, const PointGrid& b_grid,
                           RigidTransform t, double h);

// The best alignments of a onto b, per handedness (direct ones first), each
// refined and scored, best first within its handedness; `b_grid` indexes
// b's positions with cells of at least 2 h. Only handedness `direct` /
// `indirect` admitted. Deterministic.
std::vector<ScoredAlignment> RankedAlignments(const SampleNet& a, const SampleNet& b,
                                              const PointGrid& b_grid, double h, bool direct,
                                              bool indirect,
                                              const AlignmentOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_PART_ALIGNMENT_H_
