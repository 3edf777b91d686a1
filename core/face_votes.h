// Isometry votes between two nets from pairs of planar faces of equal shape
// (OUR extension, not the paper's: docs/method.md "Face votes"). A plane
// gives the paper's pairing no point (every point is umbilic), and a
// stored net keeps no boundary samples, so a part made of planes (a pin
// header, a chip package, a bracket) gives inter-model matching no vote at
// all, and a feature query of its faces finds nothing. A planar face's
// points do fix a frame: the centroid, the normal and the in-plane
// principal axes of the area-weighted points. Two faces with equal area and
// equal in-plane moments give the isometries mapping one frame onto the
// other (the axes' signs left free by the face's own symmetry: four maps,
// two of each handedness, for a rectangle). Pure computation over
// SampleNet.
#ifndef ISODEX_CORE_FACE_VOTES_H_
#define ISODEX_CORE_FACE_VOTES_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/sample_net.h"
#include "core/votes.h"

namespace isodex {

struct FaceVoteOptions {
  // Faces of fewer net points do not vote (their moments are noise).
  int32_t min_points = 8;
  // A face is planar when the area-weighted mean of its unit normals has
  // at least this length (all normals within ~2.5 degrees of one another).
  double planar_mean_normal = 0.999;
  // Two faces pair when their areas differ by at most area_tolerance of
  // the larger, and each in-plane RMS radius (square root of a principal
  // second moment) by at most moment_tolerance of the larger plus
  // moment_spacing * h (sampling moves a face's points by up to ~h/2 at
  // its boundary).
  double area_tolerance = 0.03;
  double moment_tolerance = 0.03;
  double moment_spacing = 0.5;
  // A face whose two in-plane RMS radii differ by less than this fraction
  // of the larger (a square, a disc, a regular polygon) leaves its axes
  // undefined, so it does not vote.
  double degenerate_gap = 0.05;
  // An axis's sign is fixed by the face's third moment along it (its
  // skewness) when the skewness exceeds this; otherwise both signs vote.
  double skew_threshold = 0.1;
  // Partners per face of the first net: the closest signatures, ties in a
  // seeded order.
  int32_t max_partners = 8;
  uint64_t seed = 1;
  ClassifyOptions classify = {0.05, 0.01};
};

// The frame of one planar face of a net.
struct PlanarFaceFrame {
  int32_t face = -1;
  int32_t anchor = -1;      // the face's net point nearest the centroid
  double area = 0.0;        // sum of the point areas
  Vec3 centroid = Vec3::Zero();
  Mat3 axes = Mat3::Identity();  // columns: major axis, minor axis, normal
  double radius[2] = {0.0, 0.0};  // in-plane RMS radii, major >= minor
  // Sign of the skewness along each in-plane axis when it is fixed (the
  // axis is then turned to make it positive), 0 when it is not.
  int skew_sign[2] = {0, 0};
  bool oriented = true;  // the normal is outward (every point oriented)
};

// The planar faces of `net` with at least min_points points and distinct
// in-plane moments; with `umbilic_only`, only faces all of whose points
// are umbilic (faces with a non-umbilic point vote through pairing).
std::vector<PlanarFaceFrame> PlanarFaceFrames(const SampleNet& net, bool umbilic_only,
                                              const FaceVoteOptions& options = {});

// Votes a -> b: for each face frame of `fa` (faces of a), its up to
// max_partners matching frames of `fb`, each with every map of frames the
// two faces' free signs allow (an unoriented face also maps its normal
// onto the partner's reversed). Vote::a is the anchor of a's face, Vote::b
// the point of b nearest T(anchor) among b's face points (the partner's
// anchor when none is closer); h the larger spacing of the two nets.
// `reference` and `diagonal` (> 0) as for ClassifyIsometry.
std::vector<Vote> FaceVotesBetween(const SampleNet& a, const std::vector<PlanarFaceFrame>& fa,
                                   const SampleNet& b, const std::vector<PlanarFaceFrame>& fb,
                                   const Vec3& reference, double diagonal,
                                   const FaceVoteOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_FACE_VOTES_H_
