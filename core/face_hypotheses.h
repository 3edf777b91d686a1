// Discrete whole-part symmetry hypotheses from face features (OUR
// extension, not the paper's: method.md "Whole-part hypotheses"). Every
// isometry of the whole part fixes its centroid and permutes faces of equal
// signature (surface type, area, perimeter, second moments, mean
// curvatures). Two anchor faces f1, f2 of rare signature, whose centroid
// offsets from the part's centroid are not parallel, fix such an isometry
// once their images g1, g2 are chosen: enumerating the faces of equal
// signature as images gives every candidate, direct and indirect. A
// candidate must map the centroid of (nearly) every face onto the centroid
// of a face of equal signature; the survivors go to validation as seeded
// clusters, ahead of the clustered votes. Validation (region growing)
// decides: nothing is accepted unvalidated. Pure computation.
#ifndef ISODEX_CORE_FACE_HYPOTHESES_H_
#define ISODEX_CORE_FACE_HYPOTHESES_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/model_info.h"
#include "core/sample_net.h"
#include "core/validation.h"
#include "core/votes.h"

namespace isodex {

struct FaceHypothesisOptions {
  bool enabled = true;
  // Face signatures agree when: surface types are equal; areas within
  // relative_area_tolerance; perimeters (from the boundary samples) within
  // relative_length_tolerance; the square roots of the second-moment
  // eigenvalues (lengths) within moment_tolerance * h plus
  // relative_moment_tolerance of the largest; area-weighted mean principal
  // curvatures within 5% plus curvature_tolerance / h (see FaceFeatures).
  double relative_area_tolerance = 2e-3;
  double relative_length_tolerance = 1e-2;
  double moment_tolerance = 0.5;
  double relative_moment_tolerance = 0.03;
  double curvature_tolerance = 0.02;
  // A face's centroid must map within centroid_tolerance * h of the
  // centroid of a face of equal signature, for faces holding at least
  // min_mapped_area_fraction of the part's area.
  double centroid_tolerance = 1.5;
  double min_mapped_area_fraction = 0.9;
  // Anchors: faces whose centroid is at least min_offset * h from the
  // part's centroid; a second anchor's offset at least min_anchor_angle_deg
  // from the first's.
  double min_offset = 3.0;
  double min_anchor_angle_deg = 15.0;
  // At most this many candidates are enumerated and this many validated.
  int32_t max_candidates = 2048;
  int32_t max_hypotheses = 96;
  // Seed votes per hypothesis: net points spread over the largest faces
  // whose image under the hypothesis has a net point within
  // seed_tolerance * h with a normal within 30 degrees.
  int32_t seeds_per_hypothesis = 24;
  double seed_tolerance = 1.0;
  // Validation priority of the hypotheses' candidates (ClusterCandidate).
  int32_t priority = 1;
  ClassifyOptions classify = {0.05, 0.01};
};

// Per-face features (index = face id). Faces without net points have
// area 0 and never match.
struct FaceFeatures {
  SurfaceType surface = SurfaceType::kOther;
  double area = 0.0;       // FaceInfo::area
  double perimeter = 0.0;  // sum of the face's distinct edges' lengths
  Vec3 centroid = Vec3::Zero();  // area-weighted, of the net points
  // Eigenvalues (ascending) and eigenvectors (columns) of the
  // area-weighted second-moment tensor of the net points about the
  // centroid, divided by the area.
  Vec3 moments = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
  double mean_k1 = 0.0, mean_k2 = 0.0;  // area-weighted
};
std::vector<FaceFeatures> ComputeFaceFeatures(const SampleNet& net, const ModelInfo& info);

// The face-permutation test: the fraction of the part's face area (faces
// with net points) whose centroid T maps within centroid_tolerance * h of
// the centroid of a face of equal signature. 1 (up to the centroids'
// sampling noise) for a symmetry of the whole part; less for a partial one
// that leaves a feature unmatched, however large its patches (a box's
// mirror on a box with one filleted edge or an off-centre hole validates
// with coverage 0.94-0.96; its fraction is below 1 by the odd faces' area).
// 0 for a net without points.
double FaceMappedFraction(const SampleNet& net, const ModelInfo& info,
                          const RigidTransform& t,
                          const FaceHypothesisOptions& options = {});

// One whole-part hypothesis: the isometry and the seed votes (pairs of net
// points it maps onto each other).
struct FaceHypothesis {
  RigidTransform transform;
  IsometryParams params;
  std::vector<Vote> seeds;
};

// The hypotheses, deduplicated (two within merge tolerance 0.01 of the
// diagonal on the bounding box are one), identity excluded, at most
// max_hypotheses (those mapping most face area first).
std::vector<FaceHypothesis> FaceHypotheses(const SampleNet& net, const ModelInfo& info,
                                           const FaceHypothesisOptions& options = {});

// Appends each hypothesis's seeds to `votes` and one ClusterCandidate per
// hypothesis (priority options.priority) to `candidates`. Returns the number
// of hypotheses added.
int32_t AppendFaceHypotheses(const SampleNet& net, const ModelInfo& info,
                             const FaceHypothesisOptions& options,
                             std::vector<Vote>* votes,
                             std::vector<ClusterCandidate>* candidates);

}  // namespace isodex

#endif  // ISODEX_CORE_FACE_HYPOTHESES_H_
